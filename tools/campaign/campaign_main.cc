// vsgrasp-campaign: N randomized simulated episodes, a table and a JSON summary.
//
//   vsgrasp-campaign --trials N --seed S [--config default|paper|both] [--scenario FILE]
//                    [--timeout S] [--wall-timeout S] [--out DIR] [--resume]
//   vsgrasp-campaign --summarize DIR
//
// Trial i runs vsgrasp-episode with the seed TrialSeed(S, i) and what
// DrawTrial(S, i) drew (object, depth guess scale; tools/campaign/campaign.h),
// on a scenario whose randomize.target is that object (the simulator draws the
// start pose, lighting and slip from the seed). Each finished trial is appended
// to DIR/trials.jsonl at once, so an interrupted campaign keeps its trials
// (--resume continues it, --summarize summarizes it). At the end: the table
// (stdout), DIR/summary.json, PNG plots in DIR (vsgrasp-campaign-plot) and, as
// the last stdout line, the summary JSON.
//
// Exit status: 0 the campaign ran (whatever its success rate), 2 bad
// arguments, 3 an internal error, 130 interrupted (the summary of the trials
// done is still printed).

#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/campaign/campaign.h"
#include "tools/common/cli.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using vsgrasp::cli::CliError;
namespace campaign = vsgrasp::campaign;

constexpr char kUsage[] =
    "usage: vsgrasp-campaign --trials N --seed S [options]\n"
    "       vsgrasp-campaign --summarize DIR\n"
    "  --config NAME      default | paper | both (both: each trial under both, same seed)\n"
    "  --scenario FILE    base scenario (default simulator/scenarios/randomized.json); its\n"
    "                     randomize.target lists the objects to draw from\n"
    "  --timeout S        simulated seconds per episode before it fails (default 240)\n"
    "  --wall-timeout S   wall seconds per episode before it is stopped (default 120 + 5 x timeout)\n"
    "  --depth-scale LO,HI  range of the depth guess scale (default 0.7,1.3)\n"
    "  --out DIR          where trials.jsonl, summary.json, plots and trial folders go\n"
    "                     (default runs/campaigns/campaign-<time>-seed<S>)\n"
    "  --resume           continue the campaign in --out (same seed), skipping finished trials\n"
    "  --no-plots         do not write the PNG plots\n";

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

struct Options {
  int trials = -1;
  long long seed = -1;
  std::vector<std::string> configs = {"default"};
  std::string scenario = VSGRASP_DEFAULT_SCENARIO;
  double timeout_s = 240;
  double wall_timeout_s = -1;
  double depth_lo = 0.7, depth_hi = 1.3;
  std::string out, summarize;
  bool resume = false, plots = true;
};

long long WholeNumber(const std::string& text, const std::string& what, double lo, double hi) {
  const double v = vsgrasp::cli::ParseFiniteDouble(text, what);
  if (v != static_cast<double>(static_cast<long long>(v)) || v < lo || v > hi) {
    throw CliError(what + ": expected a whole number in [" + std::to_string(static_cast<long long>(lo)) + ", " +
                   std::to_string(static_cast<long long>(hi)) + "]");
  }
  return static_cast<long long>(v);
}

Options Parse(int argc, char** argv) {
  Options o;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--trials") {
      o.trials = static_cast<int>(WholeNumber(args.Value(), "--trials", 1, 100000));
    } else if (a == "--seed") {
      o.seed = WholeNumber(args.Value(), "--seed", 0, 9.0e15);
    } else if (a == "--config") {
      const std::string c = args.Value();
      if (c == "both") o.configs = {"default", "paper"};
      else if (c == "default" || c == "paper") o.configs = {c};
      else throw CliError("--config: default, paper or both");
    } else if (a == "--scenario") {
      o.scenario = args.Value();
    } else if (a == "--timeout") {
      o.timeout_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--timeout");
      if (o.timeout_s <= 0) throw CliError("--timeout must be > 0");
    } else if (a == "--wall-timeout") {
      o.wall_timeout_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--wall-timeout");
      if (o.wall_timeout_s <= 0) throw CliError("--wall-timeout must be > 0");
    } else if (a == "--depth-scale") {
      const std::string v = args.Value();
      const size_t comma = v.find(',');
      if (comma == std::string::npos) throw CliError("--depth-scale: expected LO,HI");
      o.depth_lo = vsgrasp::cli::ParseFiniteDouble(v.substr(0, comma), "--depth-scale");
      o.depth_hi = vsgrasp::cli::ParseFiniteDouble(v.substr(comma + 1), "--depth-scale");
      if (!(o.depth_lo >= 0.5 && o.depth_hi <= 2.0 && o.depth_lo <= o.depth_hi)) {
        throw CliError("--depth-scale: need 0.5 <= LO <= HI <= 2 (the controller's range)");
      }
    } else if (a == "--out") {
      o.out = args.Value();
    } else if (a == "--resume") {
      o.resume = true;
    } else if (a == "--no-plots") {
      o.plots = false;
    } else if (a == "--summarize") {
      o.summarize = args.Value();
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if (!o.summarize.empty()) return o;
  if (o.trials < 0) throw CliError("--trials N is required");
  if (o.seed < 0) throw CliError("--seed S is required");
  if (o.wall_timeout_s < 0) o.wall_timeout_s = 120 + 5 * o.timeout_s;
  return o;
}

std::string BinDir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  buf[n] = '\0';
  return fs::path(buf).parent_path().string();
}

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Runs argv[0] with stdout captured and stderr to `stderr_path`, in its own
// process group, stopped (SIGTERM to the group, SIGKILL 15 s later) at the
// wall deadline or when the campaign is interrupted. Never throws.
campaign::ProcessOutcome RunProcess(const std::vector<std::string>& args, const std::string& stderr_path,
                                    double wall_timeout_s, bool* interrupted) {
  campaign::ProcessOutcome out;
  out.wall_timeout_s = wall_timeout_s;
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) {
    out.spawn_failed = true;
    out.spawn_error = std::string("pipe: ") + std::strerror(errno);
    return out;
  }
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    out.spawn_failed = true;
    out.spawn_error = std::string("fork: ") + std::strerror(errno);
    close(pipe_fd[0]);
    close(pipe_fd[1]);
    return out;
  }
  if (pid == 0) {
    setpgid(0, 0);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    dup2(pipe_fd[1], STDOUT_FILENO);
    close(pipe_fd[0]);
    close(pipe_fd[1]);
    const int err = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err >= 0) dup2(err, STDERR_FILENO);
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) dup2(in, STDIN_FILENO);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "vsgrasp-campaign: cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  setpgid(pid, pid);  // also here: no race with an early kill
  close(pipe_fd[1]);
  fcntl(pipe_fd[0], F_SETFL, fcntl(pipe_fd[0], F_GETFL) | O_NONBLOCK);

  const double start = Now();
  double kill_at = -1;
  bool open_pipe = true, exited = false;
  int status = 0;
  while (!exited) {
    if (kill_at < 0 && (Now() - start > wall_timeout_s || g_stop)) {
      if (g_stop) *interrupted = true;
      else out.wall_timeout = true;
      kill(-pid, SIGTERM);  // the episode and its vsgrasp-launch, which stops its children
      kill_at = Now() + 15;
    }
    if (kill_at >= 0 && Now() > kill_at) {
      kill(-pid, SIGKILL);
      kill_at = Now() + 1e9;
    }
    if (open_pipe) {
      pollfd p{pipe_fd[0], POLLIN, 0};
      poll(&p, 1, 200);
      char buf[4096];
      for (;;) {
        const ssize_t n = read(pipe_fd[0], buf, sizeof buf);
        if (n > 0) {
          if (out.stdout_text.size() < (1u << 20)) out.stdout_text.append(buf, n);
          continue;
        }
        if (n == 0) open_pipe = false;
        break;
      }
    } else {
      usleep(100000);
    }
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) exited = true;
  }
  // A stopped episode's vsgrasp-launch may still be stopping its children:
  // wait (bounded) until the group is gone, so the next trial starts clean.
  if (kill_at >= 0) {
    const double give_up = Now() + 20;
    while (kill(-pid, 0) == 0 && Now() < give_up) usleep(100000);
    kill(-pid, SIGKILL);
  }
  // Whatever is still in the pipe.
  char buf[4096];
  ssize_t n;
  while (open_pipe && (n = read(pipe_fd[0], buf, sizeof buf)) > 0) out.stdout_text.append(buf, n);
  close(pipe_fd[0]);
  if (WIFEXITED(status)) {
    out.exit_code = WEXITSTATUS(status);
    if (out.exit_code == 127 && out.stdout_text.empty()) {
      out.spawn_failed = true;
      out.spawn_error = "exit code 127 (see " + stderr_path + ")";
    }
  } else if (WIFSIGNALED(status)) {
    out.term_signal = WTERMSIG(status);
  }
  return out;
}

// The 1, 5 and 15 minute load averages (the machine is shared: figures are
// quoted beside the load), or null when /proc/loadavg is unreadable.
json LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double l1, l5, l15;
  if (!(in >> l1 >> l5 >> l15)) return nullptr;
  return {l1, l5, l15};
}

std::string Stamp() {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return stamp;
}

std::vector<std::string> ConfigsOf(const std::vector<campaign::TrialRecord>& records) {
  std::vector<std::string> configs;
  for (const char* c : {"default", "paper"}) {
    for (const auto& r : records) {
      if (r.config == c) {
        configs.push_back(c);
        break;
      }
    }
  }
  for (const auto& r : records) {
    if (std::find(configs.begin(), configs.end(), r.config) == configs.end()) configs.push_back(r.config);
  }
  return configs;
}

// Table on stdout, summary.json and plots in `out`, the summary as the last line.
int Finish(const fs::path& out, uint64_t seed, int trials_requested, const std::vector<std::string>& configs,
           const std::vector<campaign::TrialRecord>& records, bool plots, int bad_lines, bool interrupted) {
  std::fputs(campaign::FormatTable(records, configs).c_str(), stdout);
  json summary = campaign::SummaryJson(seed, trials_requested, configs, records);
  summary["trials_recorded"] = records.size();
  summary["unreadable_lines"] = bad_lines;
  summary["interrupted"] = interrupted;
  summary["out"] = out.string();
  summary["load_average_at_end"] = LoadAverage();
  summary["plots"] = json::array();
  if (plots && !records.empty()) {
    const std::string cmd = "'" + BinDir() + "/vsgrasp-campaign-plot' '" + out.string() + "' 2>'" +
                            (out / "plot.stderr").string() + "'";
    std::string text;
    if (FILE* p = popen(cmd.c_str(), "r")) {
      char buf[4096];
      size_t n;
      while ((n = fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
      const int status = pclose(p);
      const json j = json::parse(text, nullptr, false);
      if (status == 0 && j.is_object() && j.contains("plots")) {
        summary["plots"] = j["plots"];
      } else {
        summary["plots_error"] = "vsgrasp-campaign-plot failed; see " + (out / "plot.stderr").string();
      }
    } else {
      summary["plots_error"] = "cannot run vsgrasp-campaign-plot";
    }
  }
  std::ofstream(out / "summary.json") << summary.dump(2) << "\n";
  std::printf("%s\n", summary.dump().c_str());
  std::fflush(stdout);
  return interrupted ? 130 : 0;
}

int Summarize(const Options& o) {
  const fs::path out = o.summarize;
  const fs::path jsonl = out / "trials.jsonl";
  if (!fs::exists(jsonl)) throw CliError("--summarize: no " + jsonl.string());
  int bad = 0;
  const auto records = campaign::ReadTrialsJsonl(jsonl.string(), &bad);
  uint64_t seed = records.empty() ? 0 : records.front().campaign_seed;
  int trials = 0;
  for (const auto& r : records) trials = std::max(trials, r.trial + 1);
  if (fs::exists(out / "campaign.json")) {
    std::ifstream in(out / "campaign.json");
    const json c = json::parse(in, nullptr, false);
    if (c.is_object()) {
      seed = c.value("seed", seed);
      trials = c.value("trials", trials);
    }
  }
  return Finish(out, seed, trials, ConfigsOf(records), records, o.plots, bad, false);
}

int Main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  if (!o.summarize.empty()) return Summarize(o);

  // The base scenario and the objects it lets us draw.
  json base;
  {
    std::ifstream in(o.scenario);
    if (!in) throw CliError("--scenario: cannot read " + o.scenario);
    base = json::parse(in, nullptr, false);
    if (base.is_discarded()) throw CliError("--scenario: " + o.scenario + " is not valid JSON");
  }
  campaign::DrawSpec spec;
  try {
    spec.objects = campaign::ObjectsOfScenario(base);
  } catch (const std::invalid_argument& e) {
    throw CliError("--scenario " + o.scenario + ": " + e.what());
  }
  spec.depth_guess_scale_min = o.depth_lo;
  spec.depth_guess_scale_max = o.depth_hi;

  const uint64_t seed = static_cast<uint64_t>(o.seed);
  const fs::path out = fs::absolute(o.out.empty() ? "runs/campaigns/campaign-" + Stamp() + "-seed" +
                                                        std::to_string(seed)
                                                  : o.out);
  const fs::path jsonl = out / "trials.jsonl";
  std::vector<campaign::TrialRecord> records;
  int bad = 0;
  if (fs::exists(jsonl)) {
    if (!o.resume) throw CliError("--out " + out.string() + " already holds a campaign (use --resume or another --out)");
    records = campaign::ReadTrialsJsonl(jsonl.string(), &bad);
    for (const auto& r : records) {
      if (r.campaign_seed != seed) {
        throw CliError("--resume: " + jsonl.string() + " is campaign seed " + std::to_string(r.campaign_seed) +
                       ", not " + std::to_string(seed));
      }
    }
  }
  std::error_code ec;
  fs::create_directories(out / "trials", ec);
  if (ec) throw CliError("cannot create " + out.string() + ": " + ec.message());
  {
    json c = {{"seed", seed},
              {"trials", o.trials},
              {"configs", o.configs},
              {"scenario", fs::absolute(o.scenario).string()},
              {"objects", json::array()},
              {"depth_guess_scale", {o.depth_lo, o.depth_hi}},
              {"timeout_s", o.timeout_s},
              {"wall_timeout_s", o.wall_timeout_s},
              {"load_average_at_start", LoadAverage()}};
    for (const auto& obj : spec.objects) c["objects"].push_back(obj.id);
    std::ofstream(out / "campaign.json") << c.dump(2) << "\n";
  }
  std::set<std::pair<int, std::string>> done;
  for (const auto& r : records) done.insert({r.trial, r.config});

  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const std::string episode = BinDir() + "/vsgrasp-episode";
  bool interrupted = false;
  std::fprintf(stderr, "vsgrasp-campaign: %d trials x %zu configuration(s), seed %llu, into %s\n", o.trials,
               o.configs.size(), static_cast<unsigned long long>(seed), out.string().c_str());
  for (int i = 0; i < o.trials && !interrupted && !g_stop; ++i) {
    const campaign::TrialDraw draw = campaign::DrawTrial(seed, i, spec);
    for (const std::string& config : o.configs) {
      if (done.count({i, config}) || g_stop) continue;
      char name[64];
      std::snprintf(name, sizeof name, "%04d-%s", i, config.c_str());
      const fs::path dir = out / "trials" / name;
      fs::create_directories(dir, ec);
      const fs::path scenario = dir / "scenario.json";
      std::ofstream(scenario) << campaign::TrialScenario(base, draw.object).dump(2) << "\n";
      char scale[32], timeout[32];
      std::snprintf(scale, sizeof scale, "%.6f", draw.depth_guess_scale);
      std::snprintf(timeout, sizeof timeout, "%.17g", o.timeout_s);
      const std::vector<std::string> args = {episode, "--scenario", scenario.string(), "--seed",
                                             std::to_string(draw.episode_seed), "--object", draw.object.id,
                                             "--depth-guess-scale", scale, "--config", config, "--timeout",
                                             timeout, "--run-dir", dir.string()};
      std::fprintf(stderr, "vsgrasp-campaign: trial %d %s: seed %llu, %s, depth guess x%s ...\n", i,
                   config.c_str(), static_cast<unsigned long long>(draw.episode_seed), draw.object.id.c_str(),
                   scale);
      const double t0 = Now();
      bool stopped = false;
      const campaign::ProcessOutcome outcome =
          RunProcess(args, (dir / "episode.stderr").string(), o.wall_timeout_s, &stopped);
      if (stopped) {  // interrupted: this trial is not recorded, --resume reruns it
        interrupted = true;
        break;
      }
      campaign::TrialRecord r;
      r.trial = i;
      r.config = config;
      r.campaign_seed = seed;
      r.draw = draw;
      // Draw rounded as passed on the command line, so the record says what ran.
      r.draw.depth_guess_scale = std::strtod(scale, nullptr);
      const campaign::EpisodeVerdict v = campaign::ReadEpisodeOutput(outcome);
      r.episode = v.episode;
      r.process_failure = v.process_failure;
      r.wall_s = Now() - t0;
      r.trial_dir = dir.string();
      std::ofstream(jsonl, std::ios::app) << campaign::TrialToJson(r).dump() << "\n";
      std::fprintf(stderr, "vsgrasp-campaign: trial %d %s: %s in %.0f s wall%s%s\n", i, config.c_str(),
                   r.Success() ? "success" : "FAILED", r.wall_s, r.Success() ? "" : ": ",
                   r.Success() ? "" : r.Reason().value_or("").c_str());
      records.push_back(r);
    }
  }
  if (g_stop) interrupted = true;
  return Finish(out, seed, o.trials, o.configs, records, o.plots, bad, interrupted);
}

}  // namespace

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-campaign", Main, argc, argv); }
