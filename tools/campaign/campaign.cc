#include "tools/campaign/campaign.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace vsgrasp::campaign {

using nlohmann::json;

namespace {

uint64_t SplitMix64Mix(uint64_t z) {
  z ^= z >> 30;
  z *= 0xBF58476D1CE4E5B9ULL;
  z ^= z >> 27;
  z *= 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return z;
}

double Uniform01(uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

std::optional<double> NumberAt(const json& j, const std::string& key) {
  if (!j.is_object()) return std::nullopt;
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  const double v = it->get<double>();
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

std::string LastNonEmptyLine(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  return last;
}

std::string Excerpt(const std::string& text, size_t max_chars = 120) {
  std::string s = text;
  for (char& c : s) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  if (s.size() > max_chars) s = s.substr(0, max_chars) + "...";
  return s;
}

json FailedEpisode(const std::string& reason) {
  return {{"success", false},   {"phase_reached", "UNKNOWN"},
          {"time_s", 0.0},      {"grasped", false},
          {"delivered", false}, {"final_cam_error", {{"cm", nullptr}, {"deg", nullptr}}},
          {"reason", reason},   {"time_to_grasp_s", nullptr}};
}

std::string Fixed(std::optional<double> v, int decimals) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, *v);
  return buf;
}

}  // namespace

// ---------------------------------------------------------------------------

uint64_t TrialSeed(uint64_t campaign_seed, int trial_index) {
  const uint64_t z = campaign_seed + static_cast<uint64_t>(trial_index + 1) * 0x9E3779B97F4A7C15ULL;
  return SplitMix64Mix(z) >> 33;
}

const std::vector<SceneObject>& HomeSceneObjects() {
  static const std::vector<SceneObject> objects = {
      {"Rc1", "cup"}, {"Wb1", "bottle"}, {"Cb1", "box"}, {"Sb1", "book"}};
  return objects;
}

std::optional<SceneObject> ObjectOfBody(const std::string& body) {
  for (const SceneObject& o : HomeSceneObjects()) {
    if (o.body == body) return o;
  }
  return std::nullopt;
}

TrialDraw DrawTrial(uint64_t campaign_seed, int trial_index, const DrawSpec& spec) {
  if (spec.objects.empty()) throw std::invalid_argument("no objects to draw from");
  if (!(spec.depth_guess_scale_min <= spec.depth_guess_scale_max)) {
    throw std::invalid_argument("the depth guess scale range is empty");
  }
  TrialDraw d;
  d.trial_index = trial_index;
  d.episode_seed = TrialSeed(campaign_seed, trial_index);
  std::seed_seq seq{static_cast<uint32_t>(d.episode_seed & 0xffffffffu),
                    static_cast<uint32_t>(d.episode_seed >> 32), 0x63616d70u};
  std::mt19937_64 rng(seq);
  const size_t n = spec.objects.size();
  const size_t k = std::min(n - 1, static_cast<size_t>(Uniform01(rng()) * n));
  d.object = spec.objects[k];
  d.depth_guess_scale =
      spec.depth_guess_scale_min +
      Uniform01(rng()) * (spec.depth_guess_scale_max - spec.depth_guess_scale_min);
  return d;
}

std::vector<SceneObject> ObjectsOfScenario(const json& base) {
  if (!base.is_object()) throw std::invalid_argument("the scenario is not a JSON object");
  if (base.contains("robot_start")) {
    throw std::invalid_argument(
        "the scenario fixes robot_start; a campaign randomizes the start (remove it)");
  }
  std::vector<SceneObject> objects;
  const json* target = nullptr;
  if (base.contains("randomize") && base["randomize"].is_object() &&
      base["randomize"].contains("target")) {
    target = &base["randomize"]["target"];
  }
  if (target == nullptr) {
    for (const SceneObject& o : HomeSceneObjects()) {
      if (o.body != "book") objects.push_back(o);
    }
    return objects;
  }
  std::vector<std::string> bodies;
  if (target->is_string()) {
    bodies.push_back(target->get<std::string>());
  } else if (target->is_array() && !target->empty()) {
    for (const json& b : *target) {
      if (!b.is_string()) throw std::invalid_argument("randomize.target must name objects");
      bodies.push_back(b.get<std::string>());
    }
  } else {
    throw std::invalid_argument(
        "randomize.target must be an object name or a non-empty list of them");
  }
  for (const std::string& b : bodies) {
    const auto o = ObjectOfBody(b);
    if (!o)
      throw std::invalid_argument("randomize.target: '" + b +
                                  "' is not a marked object of the home scene");
    objects.push_back(*o);
  }
  return objects;
}

json TrialScenario(const json& base, const SceneObject& object) {
  json s = base.is_object() ? base : json::object();
  if (!s.contains("randomize") || !s["randomize"].is_object()) s["randomize"] = json::object();
  s["randomize"]["target"] = object.body;
  return s;
}

// ---------------------------------------------------------------------------

const std::vector<std::string>& EpisodeModes() {
  static const std::vector<std::string> modes = {"plain", "realtime", "hil"};
  return modes;
}

std::string Variant::Label() const { return mode == "plain" ? config : config + "+" + mode; }

std::vector<std::string> Variant::EpisodeFlags() const {
  if (mode == "realtime") return {"--realtime"};
  if (mode == "hil") return {"--hil"};
  return {};
}

Variant VariantOfLabel(const std::string& label) {
  Variant v;
  const size_t plus = label.find('+');
  v.config = label.substr(0, plus);
  if (plus == std::string::npos) return v;
  v.mode = label.substr(plus + 1);
  const auto& modes = EpisodeModes();
  if (v.mode == "plain" || std::find(modes.begin(), modes.end(), v.mode) == modes.end()) {
    throw std::invalid_argument("'" + label + "': after '+' comes realtime or hil");
  }
  return v;
}

// ---------------------------------------------------------------------------

std::optional<std::string> CheckEpisodeJson(const json& j) {
  if (!j.is_object()) return "not a JSON object";
  auto has = [&](const char* key) { return j.contains(key); };
  for (const char* key : {"success", "grasped", "delivered"}) {
    if (!has(key) || !j[key].is_boolean()) return std::string("\"") + key + "\" is not a boolean";
  }
  if (!has("phase_reached") || !j["phase_reached"].is_string())
    return "\"phase_reached\" is not text";
  if (!NumberAt(j, "time_s")) return "\"time_s\" is not a finite number";
  if (!has("final_cam_error") || !j["final_cam_error"].is_object())
    return "\"final_cam_error\" is not an object";
  for (const char* key : {"cm", "deg"}) {
    const json& e = j["final_cam_error"];
    if (!e.contains(key)) return std::string("\"final_cam_error\" has no \"") + key + "\"";
    if (!e[key].is_null() && !NumberAt(e, key)) {
      return std::string("\"final_cam_error.") + key + "\" is neither a number nor null";
    }
  }
  if (!has("reason") || !(j["reason"].is_null() || j["reason"].is_string())) {
    return "\"reason\" is neither text nor null";
  }
  if (j["success"].get<bool>() != j["reason"].is_null())
    return "\"success\" and \"reason\" disagree";
  return std::nullopt;
}

EpisodeVerdict ReadEpisodeOutput(const ProcessOutcome& o) {
  EpisodeVerdict v;
  auto fail = [&](const std::string& why) {
    v.process_failure = why;
    v.episode = FailedEpisode(why);
    return v;
  };
  if (o.spawn_failed) return fail("the episode could not be started: " + o.spawn_error);
  const std::string line = LastNonEmptyLine(o.stdout_text);
  if (o.wall_timeout) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "wall-clock timeout: the episode was stopped after %.0f s",
                  o.wall_timeout_s);
    return fail(buf);
  }
  if (o.term_signal != 0) {
    return fail("the episode process was killed by signal " + std::to_string(o.term_signal) +
                (line.empty() ? "" : "; last output: " + Excerpt(line)));
  }
  if (line.empty()) {
    return fail("the episode exited with code " + std::to_string(o.exit_code) +
                " and printed nothing");
  }
  const json j = json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    return fail("the episode (exit code " + std::to_string(o.exit_code) +
                ") printed no JSON verdict: " + Excerpt(line));
  }
  if (const auto problem = CheckEpisodeJson(j)) {
    return fail("the episode's verdict is malformed (" + *problem + "): " + Excerpt(line));
  }
  const bool success = j["success"].get<bool>();
  const bool code_agrees = success ? o.exit_code == 0 : (o.exit_code == 1 || o.exit_code == 3);
  if (!code_agrees) {
    return fail("the episode exited with code " + std::to_string(o.exit_code) +
                " but printed success=" + (success ? "true" : "false"));
  }
  v.episode = j;
  return v;
}

// ---------------------------------------------------------------------------

bool TrialRecord::Success() const {
  return episode.is_object() && episode.contains("success") && episode["success"].is_boolean() &&
         episode["success"].get<bool>();
}

std::string TrialRecord::PhaseReached() const {
  if (episode.is_object() && episode.contains("phase_reached") &&
      episode["phase_reached"].is_string()) {
    return episode["phase_reached"].get<std::string>();
  }
  return "UNKNOWN";
}

std::optional<std::string> TrialRecord::Reason() const {
  if (episode.is_object() && episode.contains("reason") && episode["reason"].is_string()) {
    return episode["reason"].get<std::string>();
  }
  if (!Success()) return std::string("no reason given");
  return std::nullopt;
}

std::optional<double> TrialRecord::CamErrorCm() const {
  return episode.is_object() && episode.contains("final_cam_error")
             ? NumberAt(episode["final_cam_error"], "cm")
             : std::nullopt;
}

std::optional<double> TrialRecord::CamErrorDeg() const {
  return episode.is_object() && episode.contains("final_cam_error")
             ? NumberAt(episode["final_cam_error"], "deg")
             : std::nullopt;
}

std::optional<double> TrialRecord::TimeToGraspS() const {
  return NumberAt(episode, "time_to_grasp_s");
}

std::optional<double> TrialRecord::TimeS() const { return NumberAt(episode, "time_s"); }

std::optional<double> TrialRecord::Drawn(const std::string& key) const {
  if (!episode.is_object() || !episode.contains("randomized")) return std::nullopt;
  return NumberAt(episode["randomized"], key);
}

json TrialToJson(const TrialRecord& r) {
  return {{"trial", r.trial},
          {"config", r.config},
          {"campaign_seed", r.campaign_seed},
          {"seed", r.draw.episode_seed},
          {"object", r.draw.object.id},
          {"object_body", r.draw.object.body},
          {"depth_guess_scale", r.draw.depth_guess_scale},
          {"episode", r.episode},
          {"process_failure", r.process_failure ? json(*r.process_failure) : json()},
          {"wall_s", r.wall_s},
          {"trial_dir", r.trial_dir}};
}

TrialRecord TrialFromJson(const json& j) {
  if (!j.is_object()) throw std::invalid_argument("a trial record is not a JSON object");
  TrialRecord r;
  try {
    r.trial = j.at("trial").get<int>();
    r.config = j.at("config").get<std::string>();
    r.campaign_seed = j.at("campaign_seed").get<uint64_t>();
    r.draw.trial_index = r.trial;
    r.draw.episode_seed = j.at("seed").get<uint64_t>();
    r.draw.object.id = j.at("object").get<std::string>();
    r.draw.object.body = j.value("object_body", std::string());
    r.draw.depth_guess_scale = j.at("depth_guess_scale").get<double>();
    r.episode = j.at("episode");
    if (j.contains("process_failure") && j["process_failure"].is_string()) {
      r.process_failure = j["process_failure"].get<std::string>();
    }
    r.wall_s = j.value("wall_s", 0.0);
    r.trial_dir = j.value("trial_dir", std::string());
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("a trial record is incomplete: ") + e.what());
  }
  if (const auto problem = CheckEpisodeJson(r.episode)) {
    throw std::invalid_argument("a trial record's episode is malformed: " + *problem);
  }
  return r;
}

std::vector<TrialRecord> ReadTrialsJsonl(const std::string& path, int* bad_lines) {
  std::vector<TrialRecord> records;
  int bad = 0;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const json j = json::parse(line, nullptr, false);
    try {
      if (j.is_discarded()) throw std::invalid_argument("not JSON");
      records.push_back(TrialFromJson(j));
    } catch (const std::invalid_argument&) {
      ++bad;
    }
  }
  if (bad_lines != nullptr) *bad_lines = bad;
  return records;
}

// ---------------------------------------------------------------------------

std::optional<double> Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  q = std::clamp(q, 0.0, 1.0);
  const double pos = q * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + frac * (values[hi] - values[lo]);
}

Spread SpreadOf(const std::vector<double>& values) {
  Spread s;
  s.n = static_cast<int>(values.size());
  s.p50 = Quantile(values, 0.5);
  s.p90 = Quantile(values, 0.9);
  if (!values.empty()) s.max = *std::max_element(values.begin(), values.end());
  return s;
}

std::string ReasonKind(const std::string& reason) {
  std::string out;
  for (size_t i = 0; i < reason.size();) {
    const bool starts_number =
        std::isdigit(static_cast<unsigned char>(reason[i])) ||
        ((reason[i] == '-' || reason[i] == '.') && i + 1 < reason.size() &&
         std::isdigit(static_cast<unsigned char>(reason[i + 1])) &&
         (i == 0 || !std::isalnum(static_cast<unsigned char>(reason[i - 1]))));
    if (!starts_number) {
      out += reason[i++];
      continue;
    }
    ++i;
    while (i < reason.size() && (std::isdigit(static_cast<unsigned char>(reason[i])) ||
                                 (reason[i] == '.' && i + 1 < reason.size() &&
                                  std::isdigit(static_cast<unsigned char>(reason[i + 1]))))) {
      ++i;
    }
    out += '#';
  }
  return out;
}

ConfigSummary Summarize(const std::vector<TrialRecord>& records, const std::string& config) {
  ConfigSummary s;
  s.config = config;
  std::vector<double> cm, deg, grasp, time, wall;
  for (const TrialRecord& r : records) {
    if (r.config != config) continue;
    ++s.trials;
    if (r.Success()) {
      ++s.successes;
      if (const auto t = r.TimeS()) time.push_back(*t);
    } else {
      const std::string reason = r.Reason().value_or("no reason given");
      ++s.failures[r.PhaseReached()][reason];
      ++s.failure_kinds[r.PhaseReached()][ReasonKind(reason)];
    }
    if (const auto v = r.CamErrorCm()) cm.push_back(*v);
    if (const auto v = r.CamErrorDeg()) deg.push_back(*v);
    if (const auto v = r.TimeToGraspS()) grasp.push_back(*v);
    wall.push_back(r.wall_s);
  }
  s.success_rate = s.trials > 0 ? static_cast<double>(s.successes) / s.trials : 0.0;
  s.cam_error_cm = SpreadOf(cm);
  s.cam_error_deg = SpreadOf(deg);
  s.time_to_grasp_s = SpreadOf(grasp);
  s.success_time_s = SpreadOf(time);
  s.wall_s = SpreadOf(wall);
  return s;
}

PairedSummary Pair(const std::vector<TrialRecord>& records, const std::string& a,
                   const std::string& b) {
  PairedSummary p;
  p.a = a;
  p.b = b;
  std::map<int, const TrialRecord*> in_a, in_b;
  for (const TrialRecord& r : records) {
    if (r.config == a) in_a[r.trial] = &r;
    if (r.config == b) in_b[r.trial] = &r;
  }
  std::vector<double> delta_cm, delta_deg;
  for (const auto& [trial, ra] : in_a) {
    const auto it = in_b.find(trial);
    if (it == in_b.end()) continue;
    const TrialRecord* rb = it->second;
    ++p.trials;
    const std::optional<double> cm_a = ra->CamErrorCm(), cm_b = rb->CamErrorCm();
    const std::optional<double> deg_a = ra->CamErrorDeg(), deg_b = rb->CamErrorDeg();
    if (cm_a && cm_b) delta_cm.push_back(std::abs(*cm_a - *cm_b));
    if (deg_a && deg_b) delta_deg.push_back(std::abs(*deg_a - *deg_b));
    const bool sa = ra->Success(), sb = rb->Success();
    if (sa && sb)
      ++p.both;
    else if (sa)
      ++p.only_a;
    else if (sb)
      ++p.only_b;
    else
      ++p.neither;
  }
  p.cam_error_delta_cm = SpreadOf(delta_cm);
  p.cam_error_delta_deg = SpreadOf(delta_deg);
  return p;
}

json SpreadToJson(const Spread& s) {
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(); };
  return {{"n", s.n}, {"p50", opt(s.p50)}, {"p90", opt(s.p90)}, {"max", opt(s.max)}};
}

json ConfigSummaryToJson(const ConfigSummary& s) {
  json failures = json::object();
  for (const auto& [phase, reasons] : s.failures) {
    int count = 0;
    json by_reason = json::object();
    for (const auto& [reason, n] : reasons) {
      by_reason[reason] = n;
      count += n;
    }
    json by_kind = json::object();
    const auto kinds = s.failure_kinds.find(phase);
    if (kinds != s.failure_kinds.end()) {
      for (const auto& [kind, n] : kinds->second) by_kind[kind] = n;
    }
    failures[phase] = {{"count", count}, {"kinds", by_kind}, {"reasons", by_reason}};
  }
  return {{"trials", s.trials},
          {"successes", s.successes},
          {"success_rate", s.success_rate},
          {"failures", failures},
          {"final_cam_error",
           {{"cm", SpreadToJson(s.cam_error_cm)}, {"deg", SpreadToJson(s.cam_error_deg)}}},
          {"time_to_grasp_s", SpreadToJson(s.time_to_grasp_s)},
          {"success_time_s", SpreadToJson(s.success_time_s)},
          {"wall_s", SpreadToJson(s.wall_s)}};
}

json SummaryJson(uint64_t campaign_seed, int trials_requested,
                 const std::vector<std::string>& configs, const std::vector<TrialRecord>& records) {
  json j;
  j["campaign_seed"] = campaign_seed;
  j["trials_requested"] = trials_requested;
  json per = json::object();
  for (const std::string& c : configs) per[c] = ConfigSummaryToJson(Summarize(records, c));
  j["configs"] = per;
  if (configs.size() == 2) {
    const PairedSummary p = Pair(records, configs[0], configs[1]);
    j["paired"] = {{"configs", {p.a, p.b}},
                   {"trials", p.trials},
                   {"both_succeeded", p.both},
                   {"only_" + p.a, p.only_a},
                   {"only_" + p.b, p.only_b},
                   {"neither", p.neither},
                   {"cam_error_delta",
                    {{"cm", SpreadToJson(p.cam_error_delta_cm)},
                     {"deg", SpreadToJson(p.cam_error_delta_deg)}}}};
  } else {
    j["paired"] = nullptr;
  }
  return j;
}

std::string FormatTable(const std::vector<TrialRecord>& records,
                        const std::vector<std::string>& configs) {
  std::ostringstream out;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%5s %-12s %10s %-4s %5s %5s %6s %6s %5s %-4s %-8s %6s %6s %7s %7s %6s  %s\n",
                "trial", "config", "seed", "obj", "Zscl", "d_m", "bear", "head", "light", "ok",
                "phase", "e_cm", "e_deg", "t_grasp", "t_sim", "wall", "reason");
  out << buf;
  std::vector<TrialRecord> sorted = records;
  std::stable_sort(sorted.begin(), sorted.end(), [&](const TrialRecord& x, const TrialRecord& y) {
    if (x.trial != y.trial) return x.trial < y.trial;
    const auto ix = std::find(configs.begin(), configs.end(), x.config) - configs.begin();
    const auto iy = std::find(configs.begin(), configs.end(), y.config) - configs.begin();
    return ix < iy;
  });
  for (const TrialRecord& r : sorted) {
    std::snprintf(
        buf, sizeof buf,
        "%5d %-12s %10llu %-4s %5.2f %5s %6s %6s %5s %-4s %-8s %6s %6s %7s %7s %6.0f  %s\n",
        r.trial, r.config.c_str(), static_cast<unsigned long long>(r.draw.episode_seed),
        r.draw.object.id.c_str(), r.draw.depth_guess_scale, Fixed(r.Drawn("distance_m"), 2).c_str(),
        Fixed(r.Drawn("bearing_deg"), 1).c_str(), Fixed(r.Drawn("heading_deg"), 1).c_str(),
        Fixed(r.Drawn("lighting_scale"), 2).c_str(), r.Success() ? "yes" : "NO",
        r.PhaseReached().c_str(), Fixed(r.CamErrorCm(), 2).c_str(),
        Fixed(r.CamErrorDeg(), 2).c_str(), Fixed(r.TimeToGraspS(), 1).c_str(),
        Fixed(r.TimeS(), 1).c_str(), r.wall_s, r.Success() ? "" : r.Reason().value_or("").c_str());
    out << buf;
  }
  for (const std::string& c : configs) {
    const ConfigSummary s = Summarize(records, c);
    std::snprintf(buf, sizeof buf,
                  "total %s %d/%d succeeded (%.1f %%); camera error at the grasp p50 %s cm %s "
                  "deg, p90 %s cm "
                  "%s deg (n=%d); time to grasp p50 %s s p90 %s s (n=%d)\n",
                  c.c_str(), s.successes, s.trials, 100.0 * s.success_rate,
                  Fixed(s.cam_error_cm.p50, 2).c_str(), Fixed(s.cam_error_deg.p50, 2).c_str(),
                  Fixed(s.cam_error_cm.p90, 2).c_str(), Fixed(s.cam_error_deg.p90, 2).c_str(),
                  s.cam_error_cm.n, Fixed(s.time_to_grasp_s.p50, 1).c_str(),
                  Fixed(s.time_to_grasp_s.p90, 1).c_str(), s.time_to_grasp_s.n);
    out << buf;
  }
  if (configs.size() == 2) {
    const PairedSummary p = Pair(records, configs[0], configs[1]);
    std::snprintf(buf, sizeof buf,
                  "paired on %d trials: both %d, only %s %d, only %s %d, neither %d; camera "
                  "error |%s - %s| p50 %s cm %s deg, max %s cm %s deg (n=%d)\n",
                  p.trials, p.both, p.a.c_str(), p.only_a, p.b.c_str(), p.only_b, p.neither,
                  p.a.c_str(), p.b.c_str(), Fixed(p.cam_error_delta_cm.p50, 2).c_str(),
                  Fixed(p.cam_error_delta_deg.p50, 2).c_str(),
                  Fixed(p.cam_error_delta_cm.max, 2).c_str(),
                  Fixed(p.cam_error_delta_deg.max, 2).c_str(), p.cam_error_delta_cm.n);
    out << buf;
  }
  return out.str();
}

}  // namespace vsgrasp::campaign
