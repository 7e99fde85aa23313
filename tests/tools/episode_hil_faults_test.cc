// Faults at the wire, end to end: vsgrasp-episode --hil runs the simulator
// as the robot's hardware with the real drivers between it and the controller,
// and the scenario's hil_faults damage the lines (simulator/hil_faults.h). The
// drivers must report what they see, the controller must stop safely with the
// reason, and every process must end cleanly (no crash, no hang).
//
// On the wall clock: each test costs its episode's length in seconds.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "tests/tools/find_file_text.h"
#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class EpisodeHilFaultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path("/tmp") / ("vsgrasp_episode_hil_faults_" + std::to_string(getpid()) + "_" +
                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs the episode on the home scene with `hil_faults`; returns its verdict
  // and fills *launch_log with the launcher's log.
  json Run(const json& hil_faults, double timeout_s, std::string* launch_log,
           int expected_exit = 1) {
    json scenario = {{"robot_start", {{"x_m", 0.0}, {"y_m", 0.0}, {"yaw_rad", 0.0}}},
                     {"arm_start", {0, 0.25, 0, -1.75}},
                     {"modules_homed", true},
                     {"hil_faults", hil_faults}};
    const fs::path file = dir_ / "scenario.json";
    std::ofstream(file) << scenario.dump(2);
    const test::CommandResult r = test::RunTool(
        "vsgrasp-episode", "--hil --seed 2 --object Wb1 --timeout " + std::to_string(timeout_s) +
                               " --scenario " + file.string() + " --run-dir " + dir_.string());
    // 1: the episode failed; 3: the system did not run to a verdict.
    EXPECT_EQ(r.exit_code, expected_exit) << r.out << r.err;
    *launch_log = test::FindFileText(dir_, "launch.log");
    return json::parse(test::LastLine(r.out), nullptr, false);
  }

  // Every process of the episode exited with code 0 (none crashed or was killed).
  static void ExpectCleanStops(const std::string& log) {
    for (const char* p : {"sim", "arm_driver", "base_driver", "perception", "controller"}) {
      EXPECT_NE(log.find(std::string("[launch] ") + p + " stopped (exited with code 0)"),
                std::string::npos)
          << p << "\n"
          << log;
    }
    EXPECT_EQ(log.find("signal"), std::string::npos) << log;
  }

  fs::path dir_;
};

// A noisy line that keeps working (1 % of frames lost each way, 5 % of the
// base's packets with a broken checksum, 16 garbage bytes a second) and then
// module 4 (theta6) going silent at 12 s: the arm driver marks it COMM_ERROR
// after its missed cycles, and the controller fails naming the module and the
// communication error, while everything else keeps running to a clean stop.
TEST_F(EpisodeHilFaultsTest, ASilentModuleOnANoisyLineStopsTheTaskWithItsReason) {
  std::string log;
  const json v = Run({{"drop_request_fraction", 0.01},
                      {"drop_reply_fraction", 0.01},
                      {"silent_modules", {{{"module_id", 4}, {"time_s", 12.0}}}},
                      {"arcos_bad_checksum_fraction", 0.05},
                      {"arcos_garbage", {{"period_s", 1.0}, {"bytes", 16}}}},
                     40, &log);
  ASSERT_TRUE(v.is_object()) << v.dump();
  EXPECT_FALSE(v["success"].get<bool>());
  const std::string reason = v["reason"].is_string() ? v["reason"].get<std::string>() : "";
  EXPECT_TRUE(std::regex_search(reason, std::regex("arm module 4 \\(theta6\\) error 7")))
      << v.dump();
  // The time is the controller's reaction, not the episode's timeout.
  EXPECT_LT(v["time_s"].get<double>(), 20.0) << v.dump();
  ExpectCleanStops(log);
}

// A base whose packets nearly all arrive with a broken checksum (99 %, the most a
// scenario allows) never connects: the base driver retries and says so, never
// reports RUNNING, and the launch stops everything cleanly before the
// controller starts (exit 3: the system did not run, nothing moved).
TEST_F(EpisodeHilFaultsTest, ABaseThatNeverConnectsStopsTheLaunchBeforeTheController) {
  std::string log;
  const json v = Run({{"arcos_bad_checksum_fraction", 0.99}}, 15, &log, 3);
  ASSERT_TRUE(v.is_object()) << v.dump();
  EXPECT_FALSE(v["success"].get<bool>());
  EXPECT_EQ(v["phase_reached"], "IDLE") << v.dump();
  EXPECT_NE(log.find("vsgrasp-base-driver: no connection after"), std::string::npos) << log;
  EXPECT_NE(log.find("base_driver sent no RUNNING heartbeat"), std::string::npos) << log;
  EXPECT_EQ(log.find("started controller"), std::string::npos) << log;
  for (const char* p : {"sim", "arm_driver", "base_driver", "perception"}) {
    EXPECT_NE(log.find(std::string("[launch] ") + p + " stopped (exited with code 0)"),
              std::string::npos)
        << p << "\n"
        << log;
  }
}

}  // namespace
}  // namespace vsgrasp
