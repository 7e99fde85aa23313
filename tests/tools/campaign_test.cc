// The campaign: reproducible per-trial seeds and draws, the per-trial scenario,
// episode output read into a failed trial (never a crash) when it is garbage,
// the summary statistics; and the CLI on real (short) episodes: a timed-out
// episode is a clean failed-trial record with valid JSON, a wall-clock
// timeout stops the episode, --summarize and --resume read what was written.

#include "tools/campaign/campaign.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "tests/tools/find_file_text.h"
#include "tests/tools/run_command.h"

namespace vsgrasp::campaign {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

TEST(CampaignSeedTest, TrialSeedsAreFixedDistinctAndFitEveryParser) {
  // Pinned values: the documented formula, so a campaign is reproducible
  // across builds (a changed formula must change this test).
  const uint64_t z = 1 + 1 * 0x9E3779B97F4A7C15ULL;
  uint64_t m = z;
  m ^= m >> 30;
  m *= 0xBF58476D1CE4E5B9ULL;
  m ^= m >> 27;
  m *= 0x94D049BB133111EBULL;
  m ^= m >> 31;
  EXPECT_EQ(TrialSeed(1, 0), m >> 33);

  std::set<uint64_t> seen;
  for (uint64_t s : {0ULL, 1ULL, 42ULL, 9000000000000000ULL}) {
    for (int i = 0; i < 500; ++i) {
      const uint64_t t = TrialSeed(s, i);
      EXPECT_LT(t, 1ULL << 31);
      EXPECT_EQ(t, TrialSeed(s, i));  // a function of (S, i) alone
      seen.insert(t);
    }
  }
  EXPECT_GE(seen.size(), 1999u);  // distinct (a 31-bit collision is possible, not likely)
  // Neighbouring campaign seeds do not share trials shifted by one.
  EXPECT_NE(TrialSeed(1, 1), TrialSeed(2, 0));
}

DrawSpec ThreeObjects() {
  DrawSpec spec;
  spec.objects =
      ObjectsOfScenario(json::parse(R"({"randomize": {"target": ["cup", "bottle", "box"]}})"));
  return spec;
}

TEST(CampaignDrawTest, DrawsAreReproducibleAndCoverTheRanges) {
  const DrawSpec spec = ThreeObjects();
  ASSERT_EQ(spec.objects.size(), 3u);
  std::map<std::string, int> per_object;
  double lo = 10, hi = -10, sum = 0;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    const TrialDraw d = DrawTrial(7, i, spec);
    const TrialDraw again = DrawTrial(7, i, spec);
    EXPECT_EQ(d.episode_seed, TrialSeed(7, i));
    EXPECT_EQ(d.object.id, again.object.id);
    EXPECT_EQ(d.depth_guess_scale, again.depth_guess_scale);
    ++per_object[d.object.id];
    lo = std::min(lo, d.depth_guess_scale);
    hi = std::max(hi, d.depth_guess_scale);
    sum += d.depth_guess_scale;
  }
  // Uniform over the three objects (each 1000 +- 5 sigma, sigma ~ 26).
  for (const char* id : {"Rc1", "Wb1", "Cb1"}) {
    EXPECT_NEAR(per_object[id], n / 3, 130) << id;
  }
  EXPECT_EQ(per_object.count("Sb1"), 0u);
  // Uniform in [0.7, 1.3]: inside, reaching near both ends, mean 1.
  EXPECT_GE(lo, 0.7);
  EXPECT_LE(hi, 1.3);
  EXPECT_LT(lo, 0.71);
  EXPECT_GT(hi, 1.29);
  EXPECT_NEAR(sum / n, 1.0, 0.02);
}

TEST(CampaignDrawTest, RejectsImpossibleSpecs) {
  DrawSpec spec;
  EXPECT_THROW(DrawTrial(1, 0, spec), std::invalid_argument);
  spec = ThreeObjects();
  spec.depth_guess_scale_min = 1.2;
  spec.depth_guess_scale_max = 0.8;
  EXPECT_THROW(DrawTrial(1, 0, spec), std::invalid_argument);
}

TEST(CampaignScenarioTest, ObjectsAndTrialScenario) {
  // No target: the home scene's objects without the book.
  const auto all = ObjectsOfScenario(json::parse(R"({"arm_start": [0, 0.25, 0, -1.75]})"));
  std::set<std::string> ids;
  for (const auto& o : all) ids.insert(o.id);
  EXPECT_EQ(ids, (std::set<std::string>{"Rc1", "Wb1", "Cb1"}));
  // One name.
  const auto one = ObjectsOfScenario(json::parse(R"({"randomize": {"target": "box"}})"));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].id, "Cb1");
  EXPECT_THROW(ObjectsOfScenario(json::parse(R"({"randomize": {"target": ["mug"]}})")),
               std::invalid_argument);
  EXPECT_THROW(ObjectsOfScenario(json::parse(R"({"randomize": {"target": []}})")),
               std::invalid_argument);
  EXPECT_THROW(
      ObjectsOfScenario(json::parse(R"({"robot_start": {"x_m": 0, "y_m": 0, "yaw_rad": 0}})")),
      std::invalid_argument);

  const json base = json::parse(
      R"({"arm_start": [0, 0.25, 0, -1.75], "randomize": {"target": ["cup", "box"], "distance_m": [1, 3]}})");
  const json t = TrialScenario(base, *ObjectOfBody("box"));
  EXPECT_EQ(t["randomize"]["target"], "box");
  EXPECT_EQ(t["randomize"]["distance_m"], base["randomize"]["distance_m"]);
  EXPECT_EQ(t["arm_start"], base["arm_start"]);
  const json bare = TrialScenario(json::object(), *ObjectOfBody("cup"));
  EXPECT_EQ(bare["randomize"]["target"], "cup");
}

TEST(CampaignScenarioTest, ObjectTableMatchesTheHomeScenesMarks) {
  std::ifstream in(std::string(VSGRASP_SOURCE_DIR) + "/simulator/models/home.xml");
  ASSERT_TRUE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string xml = ss.str();
  const std::regex mark(R"re(<text name="mark:(\w+)" data="(\w\w\w))re");
  int found = 0;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), mark); it != std::sregex_iterator();
       ++it) {
    const auto o = ObjectOfBody((*it)[1]);
    ASSERT_TRUE(o.has_value()) << "body " << (*it)[1] << " is missing from HomeSceneObjects()";
    EXPECT_EQ(o->id, (*it)[2]) << (*it)[1];
    ++found;
  }
  EXPECT_EQ(found, static_cast<int>(HomeSceneObjects().size()));
}

TEST(CampaignScenarioTest, TheShippedScenarioDrawsTheIssuesObjects) {
  std::ifstream in(std::string(VSGRASP_SOURCE_DIR) + "/simulator/scenarios/randomized.json");
  const json base = json::parse(in);
  std::set<std::string> ids;
  for (const auto& o : ObjectsOfScenario(base)) ids.insert(o.id);
  EXPECT_EQ(ids, (std::set<std::string>{"Rc1", "Wb1", "Cb1"}));
  EXPECT_EQ(base["randomize"]["distance_m"], json::parse("[1, 3]"));
  EXPECT_EQ(base["randomize"]["bearing_deg"], json::parse("[-30, 30]"));
  EXPECT_EQ(base["randomize"]["heading_deg"], json::parse("[-45, 45]"));
}

constexpr char kGood[] =
    R"({"success": false, "phase_reached": "APPROACH", "time_s": 12.5, "grasped": false, "delivered": false,)"
    R"( "final_cam_error": {"cm": null, "deg": null}, "reason": "controller FAILED: mark lost",)"
    R"( "time_to_grasp_s": null, "randomized": {"distance_m": 2.1}})";

ProcessOutcome Exited(int code, const std::string& out) {
  ProcessOutcome o;
  o.exit_code = code;
  o.stdout_text = out;
  return o;
}

TEST(CampaignEpisodeOutputTest, AcceptsAVerdictKeepingItsExtras) {
  const EpisodeVerdict v =
      ReadEpisodeOutput(Exited(1, std::string("some chatter\n") + kGood + "\n\n"));
  EXPECT_FALSE(v.process_failure.has_value());
  EXPECT_EQ(v.episode["reason"], "controller FAILED: mark lost");
  EXPECT_EQ(v.episode["randomized"]["distance_m"], 2.1);
}

TEST(CampaignEpisodeOutputTest, GarbageCrashesAndTimeoutsAreFailedTrials) {
  auto expect_failure = [](const ProcessOutcome& o, const std::string& reason_part) {
    const EpisodeVerdict v = ReadEpisodeOutput(o);
    ASSERT_TRUE(v.process_failure.has_value()) << reason_part;
    EXPECT_NE(v.process_failure->find(reason_part), std::string::npos) << *v.process_failure;
    EXPECT_FALSE(CheckEpisodeJson(v.episode).has_value())
        << v.episode.dump();  // still the verdict's format
    EXPECT_FALSE(v.episode["success"].get<bool>());
    EXPECT_EQ(v.episode["phase_reached"], "UNKNOWN");
    EXPECT_EQ(v.episode["reason"], *v.process_failure);
  };
  expect_failure(Exited(1, ""), "printed nothing");
  expect_failure(Exited(0, "Segmentation fault\n"), "printed no JSON verdict: Segmentation fault");
  expect_failure(Exited(1, "{\"success\": true, \"phase_reached\""), "no JSON verdict");
  expect_failure(Exited(1, "[1, 2]"), "no JSON verdict");
  std::string bad = kGood;
  bad.replace(bad.find("12.5"), 4, "\"12.5\"");
  expect_failure(Exited(1, bad), "\"time_s\" is not a finite number");
  std::string no_reason = kGood;
  const std::string quoted_reason = "\"controller FAILED: mark lost\"";
  no_reason.replace(no_reason.find(quoted_reason), quoted_reason.size(), "null");
  expect_failure(Exited(1, no_reason), "disagree");
  // success=false with exit 0, or a verdict from a process that then crashed.
  expect_failure(Exited(0, kGood), "exited with code 0 but printed success=false");
  ProcessOutcome killed = Exited(-1, kGood);
  killed.term_signal = 9;
  expect_failure(killed, "killed by signal 9");
  ProcessOutcome slow = Exited(-1, "");
  slow.wall_timeout = true;
  slow.wall_timeout_s = 300;
  expect_failure(slow, "wall-clock timeout: the episode was stopped after 300 s");
  ProcessOutcome none;
  none.spawn_failed = true;
  none.spawn_error = "no such file";
  expect_failure(none, "could not be started: no such file");
}

TrialRecord Record(int trial, const std::string& config, bool success, std::optional<double> cm,
                   std::optional<double> grasp_s, const std::string& phase = "DONE",
                   const std::string& reason = "") {
  TrialRecord r;
  r.trial = trial;
  r.config = config;
  r.campaign_seed = 5;
  r.draw.episode_seed = TrialSeed(5, trial);
  r.draw.object = *ObjectOfBody("bottle");
  r.draw.depth_guess_scale = 1.1;
  r.episode = {
      {"success", success},
      {"phase_reached", phase},
      {"time_s", 70.0 + trial},
      {"grasped", grasp_s.has_value()},
      {"delivered", success},
      {"final_cam_error", {{"cm", cm ? json(*cm) : json()}, {"deg", cm ? json(*cm * 2) : json()}}},
      {"reason", success ? json() : json(reason)},
      {"time_to_grasp_s", grasp_s ? json(*grasp_s) : json()},
      {"randomized", {{"distance_m", 1.0 + 0.1 * trial}}}};
  r.wall_s = 60;
  return r;
}

TEST(CampaignSummaryTest, QuantilesInterpolateLinearly) {
  EXPECT_FALSE(Quantile({}, 0.5).has_value());
  EXPECT_DOUBLE_EQ(*Quantile({3}, 0.9), 3);
  EXPECT_DOUBLE_EQ(*Quantile({4, 1, 3, 2}, 0.5), 2.5);                     // unsorted input
  EXPECT_DOUBLE_EQ(*Quantile({1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, 0.9), 9.1);  // numpy: 9.1
  EXPECT_DOUBLE_EQ(*Quantile({1, 2, 3}, 0), 1);
  EXPECT_DOUBLE_EQ(*Quantile({1, 2, 3}, 1), 3);
}

TEST(CampaignSummaryTest, ReasonKindsMaskNumbers) {
  EXPECT_EQ(ReasonKind("controller FAILED: gripper closed to 0.3 cm without an object"),
            "controller FAILED: gripper closed to # cm without an object");
  EXPECT_EQ(
      ReasonKind(
          "the object was released away from the delivery pose (base 0.25 m and 20.4 deg from it)"),
      "the object was released away from the delivery pose (base # m and # deg from it)");
  EXPECT_EQ(ReasonKind("arm module 4 (theta6) error 4 (tracking) in APPROACH"),
            "arm module # (theta#) error # (tracking) in APPROACH");
  EXPECT_EQ(ReasonKind("offset -12.5 cm, object Rc1"), "offset # cm, object Rc#");
  EXPECT_EQ(ReasonKind("no numbers"), "no numbers");
}

TEST(CampaignSummaryTest, SuccessRateFailuresAndSpreads) {
  std::vector<TrialRecord> rs;
  for (int i = 0; i < 7; ++i) rs.push_back(Record(i, "default", true, 0.2 * (i + 1), 40.0 + i));
  rs.push_back(Record(7, "default", false, std::nullopt, std::nullopt, "SEARCH",
                      "timeout after 240 s in phase SEARCH"));
  rs.push_back(Record(8, "default", false, std::nullopt, std::nullopt, "SEARCH",
                      "timeout after 240 s in phase SEARCH"));
  rs.push_back(Record(9, "default", false, 3.0, 50.0, "LIFT",
                      "the object was not held lifted >= 5 cm for 2 s"));
  rs.push_back(
      Record(0, "paper", false, std::nullopt, std::nullopt, "APPROACH", "controller FAILED: x"));

  const ConfigSummary s = Summarize(rs, "default");
  EXPECT_EQ(s.trials, 10);
  EXPECT_EQ(s.successes, 7);
  EXPECT_DOUBLE_EQ(s.success_rate, 0.7);
  ASSERT_EQ(s.failures.size(), 2u);
  EXPECT_EQ(s.failures.at("SEARCH").at("timeout after 240 s in phase SEARCH"), 2);
  EXPECT_EQ(s.failures.at("LIFT").size(), 1u);
  // Camera error over the 8 trials that measured it: 0.2..1.4 and 3.0.
  EXPECT_EQ(s.cam_error_cm.n, 8);
  EXPECT_NEAR(*s.cam_error_cm.p50, (0.8 + 1.0) / 2, 1e-12);
  EXPECT_NEAR(*s.cam_error_cm.p90, 1.4 + 0.3 * (3.0 - 1.4), 1e-12);
  EXPECT_NEAR(*s.cam_error_deg.p50, 1.8, 1e-12);
  EXPECT_NEAR(*s.cam_error_cm.max, 3.0, 1e-12);
  EXPECT_EQ(s.time_to_grasp_s.n, 8);
  EXPECT_EQ(s.success_time_s.n, 7);
  EXPECT_NEAR(*s.success_time_s.p50, 73.0, 1e-12);

  const json j = SummaryJson(5, 10, {"default", "paper"}, rs);
  EXPECT_EQ(j["configs"]["default"]["success_rate"], 0.7);
  EXPECT_EQ(j["configs"]["default"]["failures"]["SEARCH"]["count"], 2);
  EXPECT_EQ(
      j["configs"]["default"]["failures"]["SEARCH"]["kinds"]["timeout after # s in phase SEARCH"],
      2);
  EXPECT_EQ(j["configs"]["paper"]["trials"], 1);
  EXPECT_TRUE(j["configs"]["paper"]["final_cam_error"]["cm"]["p50"].is_null());  // none measured
  EXPECT_EQ(j["paired"]["trials"], 1);  // only trial 0 ran under both
  EXPECT_EQ(j["paired"]["only_default"], 1);

  const std::string table = FormatTable(rs, {"default", "paper"});
  EXPECT_NE(table.find("total default 7/10 succeeded (70.0 %)"), std::string::npos) << table;
  EXPECT_NE(table.find("timeout after 240 s in phase SEARCH"), std::string::npos);
  EXPECT_NE(table.find("paired on 1 trials"), std::string::npos);
}

TEST(CampaignVariantTest, LabelsNameTheConfigurationAndTheMode) {
  EXPECT_EQ((Variant{"default", "plain"}.Label()), "default");
  EXPECT_EQ((Variant{"paper", "hil"}.Label()), "paper+hil");
  EXPECT_EQ((Variant{"default", "realtime"}.Label()), "default+realtime");
  EXPECT_TRUE((Variant{"default", "plain"}.EpisodeFlags().empty()));
  EXPECT_EQ((Variant{"default", "hil"}.EpisodeFlags()), std::vector<std::string>{"--hil"});
  EXPECT_EQ((Variant{"paper", "realtime"}.EpisodeFlags()), std::vector<std::string>{"--realtime"});
  for (const std::string& mode : EpisodeModes()) {
    const Variant v = VariantOfLabel(Variant{"paper", mode}.Label());
    EXPECT_EQ(v.config, "paper");
    EXPECT_EQ(v.mode, mode);
  }
  EXPECT_THROW(VariantOfLabel("default+fast"), std::invalid_argument);
  EXPECT_THROW(VariantOfLabel("default+plain"), std::invalid_argument);  // one label per variant
}

// Two modes on the same trials: the pairing counts the outcomes and how far
// apart the camera errors at the grasp are, over the trials where both grasped.
TEST(CampaignSummaryTest, PairedVariantsCompareTheGraspErrorsTrialByTrial) {
  std::vector<TrialRecord> rs = {
      Record(0, "default", true, 0.5, 40.0),
      Record(0, "default+hil", true, 0.6, 41.0),
      Record(1, "default", true, 1.0, 40.0),
      Record(1, "default+hil", false, 0.7, 42.0, "LIFT", "dropped"),
      Record(2, "default", false, std::nullopt, std::nullopt, "SEARCH", "not found"),
      Record(2, "default+hil", true, 0.3, 45.0),
      Record(3, "default", true, 0.4, 40.0),  // not run through the drivers: not paired
  };
  const PairedSummary p = Pair(rs, "default", "default+hil");
  EXPECT_EQ(p.trials, 3);
  EXPECT_EQ(p.both, 1);
  EXPECT_EQ(p.only_a, 1);
  EXPECT_EQ(p.only_b, 1);
  EXPECT_EQ(p.neither, 0);
  ASSERT_EQ(p.cam_error_delta_cm.n, 2);  // trials 0 and 1
  EXPECT_NEAR(*p.cam_error_delta_cm.p50, (0.1 + 0.3) / 2, 1e-12);
  EXPECT_NEAR(*p.cam_error_delta_cm.max, 0.3, 1e-12);
  EXPECT_NEAR(*p.cam_error_delta_deg.max, 0.6, 1e-12);  // Record's deg is twice its cm
  const json j = SummaryJson(5, 4, {"default", "default+hil"}, rs);
  EXPECT_EQ(j["paired"]["only_default+hil"], 1);
  EXPECT_NEAR(j["paired"]["cam_error_delta"]["cm"]["max"].get<double>(), 0.3, 1e-12);
  EXPECT_EQ(j["paired"]["cam_error_delta"]["deg"]["n"], 2);
  const std::string table = FormatTable(rs, {"default", "default+hil"});
  EXPECT_NE(table.find("|default - default+hil| p50 0.20 cm 0.40 deg, max 0.30 cm 0.60 deg (n=2)"),
            std::string::npos)
      << table;
}

TEST(CampaignRecordTest, JsonlRoundTripSkipsATornLine) {
  const std::string path = "/tmp/vsgrasp_campaign_test_" + std::to_string(getpid()) + ".jsonl";
  {
    std::ofstream out(path);
    out << TrialToJson(Record(0, "default", true, 0.5, 30.0)).dump() << "\n";
    out << TrialToJson(Record(1, "paper", false, std::nullopt, std::nullopt, "SEARCH", "r")).dump()
        << "\n";
    const std::string torn = TrialToJson(Record(2, "default", true, 0.5, 30.0)).dump();
    out << torn.substr(0, torn.size() / 2);  // the campaign was killed mid-write
  }
  int bad = -1;
  const auto rs = ReadTrialsJsonl(path, &bad);
  std::remove(path.c_str());
  EXPECT_EQ(bad, 1);
  ASSERT_EQ(rs.size(), 2u);
  EXPECT_TRUE(rs[0].Success());
  EXPECT_EQ(rs[0].draw.episode_seed, TrialSeed(5, 0));
  EXPECT_EQ(rs[0].draw.object.id, "Wb1");
  EXPECT_DOUBLE_EQ(*rs[0].CamErrorCm(), 0.5);
  EXPECT_DOUBLE_EQ(*rs[0].Drawn("distance_m"), 1.0);
  EXPECT_EQ(rs[1].config, "paper");
  EXPECT_EQ(rs[1].Reason().value_or(""), "r");
  EXPECT_FALSE(rs[1].TimeToGraspS().has_value());
}

// --- The CLI, on real episodes (sim + perception + controller), kept short.

json LastJsonLine(const std::string& out) { return json::parse(test::LastLine(out)); }

std::vector<json> ReadJsonl(const fs::path& path) {
  std::vector<json> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) lines.push_back(json::parse(line));
  return lines;
}

class CampaignCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path("/tmp") / ("vsgrasp_campaign_cli_" + std::to_string(getpid()) + "_" +
                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CampaignCliTest, BadArgumentsExit2) {
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--seed 1").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 0 --seed 1").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed -1").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed 1 --config fast").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed 1 --depth-scale 0.2,1").exit_code,
            2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed 1 --scenario /nonexistent.json")
                .exit_code,
            2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--summarize /nonexistent").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed 1 --mode fast").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed 1 --mode hil,hil").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 2 --seed 1 --mode plain,hil --config both")
                .exit_code,
            2);
  const auto r = test::RunTool("vsgrasp-campaign", "--trials 1 --seed 1 --bogus");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown argument '--bogus'"), std::string::npos) << r.err;
}

// An episode that times out after 1 simulated second is a clean failed trial:
// its record and the summary are valid JSON, the plots are written, and
// --summarize / --resume read the campaign back without running it again.
TEST_F(CampaignCliTest, ATimedOutEpisodeIsACleanFailedTrial) {
  // Depth scale 1: the controller gets no --depth-guess-scale (the pass-through
  // has its own test below).
  const auto r =
      test::RunTool("vsgrasp-campaign",
                    "--trials 1 --seed 3 --timeout 1 --depth-scale 1,1 --out " + dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json summary = LastJsonLine(r.out);
  EXPECT_EQ(summary["configs"]["default"]["trials"], 1);
  EXPECT_EQ(summary["configs"]["default"]["successes"], 0);
  EXPECT_EQ(summary["configs"]["default"]["success_rate"], 0.0);
  EXPECT_EQ(summary["trials_recorded"], 1);
  EXPECT_EQ(summary["plots"].size(), 1u)
      << summary.dump();  // success_by_draw (no grasp, no histograms)

  const auto lines = ReadJsonl(dir_ / "trials.jsonl");
  ASSERT_EQ(lines.size(), 1u);
  const json& t = lines[0];
  EXPECT_EQ(t["trial"], 0);
  EXPECT_EQ(t["seed"], TrialSeed(3, 0));
  DrawSpec spec = ThreeObjects();
  spec.depth_guess_scale_min = spec.depth_guess_scale_max = 1.0;
  const TrialDraw d = DrawTrial(3, 0, spec);
  EXPECT_EQ(t["object"], d.object.id);
  EXPECT_EQ(t["object"],
            DrawTrial(3, 0, ThreeObjects()).object.id);  // the scale range does not change it
  EXPECT_EQ(t["depth_guess_scale"].get<double>(), 1.0);
  EXPECT_TRUE(t["process_failure"].is_null()) << t.dump();  // the episode ran and judged
  const json& e = t["episode"];
  EXPECT_FALSE(CheckEpisodeJson(e).has_value()) << e.dump();
  EXPECT_FALSE(e["success"].get<bool>());
  EXPECT_EQ(e["reason"].get<std::string>().rfind("timeout after 1 s in phase ", 0), 0u) << e.dump();
  // What the simulator drew for this object, within the default ranges.
  ASSERT_TRUE(e["randomized"].is_object()) << e.dump();
  EXPECT_EQ(e["randomized"]["target"], d.object.body);
  EXPECT_GE(e["randomized"]["distance_m"].get<double>(), 1.0);
  EXPECT_LE(e["randomized"]["distance_m"].get<double>(), 3.0);
  EXPECT_LE(std::abs(e["randomized"]["bearing_deg"].get<double>()), 30.0);
  EXPECT_LE(std::abs(e["randomized"]["heading_deg"].get<double>()), 45.0);
  EXPECT_TRUE(fs::exists(dir_ / "summary.json"));
  EXPECT_TRUE(fs::exists(dir_ / "success_by_draw.png"));
  EXPECT_NE(r.out.find("total default 0/1 succeeded"), std::string::npos) << r.out;

  const auto again =
      test::RunTool("vsgrasp-campaign", "--summarize " + dir_.string() + " --no-plots");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(LastJsonLine(again.out)["configs"], summary["configs"]);

  // Same --out without --resume is refused; with it nothing is rerun.
  EXPECT_EQ(
      test::RunTool("vsgrasp-campaign", "--trials 1 --seed 3 --out " + dir_.string()).exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 1 --seed 4 --resume --out " + dir_.string())
                .exit_code,
            2);
  const auto resumed = test::RunTool(
      "vsgrasp-campaign",
      "--trials 1 --seed 3 --depth-scale 1,1 --resume --no-plots --out " + dir_.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(ReadJsonl(dir_ / "trials.jsonl").size(), 1u);
  EXPECT_EQ(resumed.err.find("trial 0 default: seed"), std::string::npos) << resumed.err;
}

// An episode over its wall-clock budget is stopped and recorded as failed.
TEST_F(CampaignCliTest, AWallClockTimeoutStopsTheEpisode) {
  const auto r = test::RunTool(
      "vsgrasp-campaign",
      "--trials 1 --seed 3 --timeout 200 --wall-timeout 3 --depth-scale 1,1 --no-plots --out " +
          dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto lines = ReadJsonl(dir_ / "trials.jsonl");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["process_failure"], "wall-clock timeout: the episode was stopped after 3 s");
  EXPECT_EQ(lines[0]["episode"]["phase_reached"], "UNKNOWN");
  EXPECT_LT(lines[0]["wall_s"].get<double>(), 40.0);
  const json summary = LastJsonLine(r.out);
  EXPECT_EQ(summary["configs"]["default"]["failures"]["UNKNOWN"]["count"], 1);
}

// --jobs 2 runs two episodes at once, each on its own LCM bus: the trials are
// the same as one at a time (verdicts and simulator digests equal; a bus shared
// by the two would mix their commands and clocks), recorded in trial order,
// and --resume adds the missing trial after them. 2 simulated seconds a trial.
// (--jobs 2 also renders with one llvmpipe thread per simulator: the same images.)
TEST_F(CampaignCliTest, JobsRunTheSameTrialsAsOneAtATime) {
  const std::string common = "--seed 11 --timeout 2 --no-plots ";
  const fs::path one = dir_ / "one", two = dir_ / "two";
  const auto a =
      test::RunTool("vsgrasp-campaign", common + "--trials 2 --jobs 1 --out " + one.string());
  ASSERT_EQ(a.exit_code, 0) << a.out << a.err;
  const auto b =
      test::RunTool("vsgrasp-campaign", common + "--trials 2 --jobs 2 --out " + two.string());
  ASSERT_EQ(b.exit_code, 0) << b.out << b.err;
  const auto c = test::RunTool("vsgrasp-campaign",
                               common + "--trials 3 --jobs 2 --resume --out " + two.string());
  ASSERT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_EQ(c.err.find("trial 0 default: seed"), std::string::npos) << c.err;  // not rerun
  const auto serial = ReadJsonl(one / "trials.jsonl");
  const auto parallel = ReadJsonl(two / "trials.jsonl");
  ASSERT_EQ(serial.size(), 2u);
  ASSERT_EQ(parallel.size(), 3u);
  // What may differ between runs: where the files went and how long it took.
  auto outcome = [](json t) {
    t.erase("wall_s");
    t.erase("trial_dir");
    t["episode"].erase("run_folder");
    return t;
  };
  std::set<std::string> digests;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(parallel[k]["trial"], k);
    EXPECT_TRUE(parallel[k]["episode"]["sim_digest"].is_string()) << parallel[k].dump();
    EXPECT_TRUE(parallel[k]["process_failure"].is_null()) << parallel[k].dump();
    digests.insert(parallel[k]["episode"]["sim_digest"].dump());
    if (k < 2) {
      EXPECT_EQ(outcome(serial[k]), outcome(parallel[k])) << serial[k].dump() << "\n"
                                                          << parallel[k].dump();
    }
  }
  EXPECT_EQ(digests.size(), 3u);  // three different trials
  EXPECT_EQ(test::RunTool("vsgrasp-campaign", "--trials 1 --seed 1 --jobs 0").exit_code, 2);
}

// --mode plain,hil runs each trial twice on the same seed, the second through
// the drivers, and pairs the two in the summary.
TEST_F(CampaignCliTest, ModesRunEachTrialPlainAndThroughTheDrivers) {
  const auto r = test::RunTool("vsgrasp-campaign",
                               "--trials 1 --seed 3 --timeout 1 --depth-scale 1,1 --mode plain,hil "
                               "--no-plots --out " +
                                   dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto lines = ReadJsonl(dir_ / "trials.jsonl");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["config"], "default");
  EXPECT_EQ(lines[1]["config"], "default+hil");
  EXPECT_EQ(lines[0]["seed"], lines[1]["seed"]);
  for (const json& t : lines) {
    EXPECT_TRUE(t["process_failure"].is_null()) << t.dump();
    EXPECT_EQ(t["episode"]["reason"].get<std::string>().rfind("timeout after 1 s in phase ", 0), 0u)
        << t.dump();
  }
  const json summary = LastJsonLine(r.out);
  EXPECT_EQ(summary["paired"]["trials"], 1);
  EXPECT_EQ(summary["paired"]["neither"], 1);
  const std::string launch =
      test::FindFileText(dir_ / "trials" / "0000-default+hil", "episode.launch");
  EXPECT_NE(launch.find("vsgrasp-arm-driver --can slcan:"), std::string::npos) << launch;
  EXPECT_NE(launch.find("vsgrasp-base-driver --port "), std::string::npos) << launch;
}

// vsgrasp-episode hands its --depth-guess-scale to the controller (and only
// a scale in the controller's [0.5, 2]).
TEST_F(CampaignCliTest, TheEpisodePassesTheDepthGuessScaleOn) {
  EXPECT_EQ(test::RunTool("vsgrasp-episode", "--depth-guess-scale 2.5").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-episode", "--depth-guess-scale x").exit_code, 2);
  const auto r = test::RunTool("vsgrasp-episode",
                               "--seed 3 --object Wb1 --timeout 0.5 --depth-guess-scale 1.25 "
                               "--run-dir " +
                                   dir_.string());
  const json verdict = LastJsonLine(r.out);
  EXPECT_FALSE(CheckEpisodeJson(verdict).has_value()) << r.out;
  const std::string launch = test::FindFileText(dir_, "episode.launch");
  EXPECT_NE(
      launch.find("vsgrasp-controller --sim-clock --config default --depth-guess-scale 1.25 "),
      std::string::npos)
      << launch;
}

}  // namespace
}  // namespace vsgrasp::campaign
