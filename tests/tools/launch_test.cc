// vsgrasp-launch end to end, with fake processes that publish heartbeats over
// real LCM: start order, output prefixes, exit_with, respawn, startup
// timeouts, and a stop within 2 s even of a process that ignores SIGTERM.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>

#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

using test::RunTool;

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/vsgrasp_launch_test_XXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    dir_ = dir;
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }

  std::string Write(const std::string& text) {
    const std::string path = dir_ + "/test.launch";
    std::ofstream(path) << "[launch]\nrecord = false\nstatus_interval_s = 0\n" << text;
    return path;
  }
  std::string Fake(const std::string& args) {
    return std::string("command = ") + VSGRASP_TEST_BIN_DIR + "/fake_process " + args + "\n";
  }
  std::string Launch(const std::string& file) { return file + " --run-dir " + dir_ + "/runs"; }

  std::string dir_;
};

size_t Find(const std::string& text, const std::string& what) {
  const size_t at = text.find(what);
  EXPECT_NE(at, std::string::npos) << "missing '" << what << "' in:\n" << text;
  return at;
}

TEST_F(LaunchTest, StartsInOrderPrefixesOutputAndExitsWithTheResult) {
  const auto file =
      Write("[process a]\n" + Fake("--name A --running-after 0.5") + "[process b]\n" +
            Fake("--name B --exit-after 0.5 --exit-code 3") + "after = a\nexit_with = true\n");
  const auto r = RunTool("vsgrasp-launch", Launch(file));
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  // b starts only once a is RUNNING.
  EXPECT_LT(Find(r.out, "a is running"), Find(r.out, "started b"));
  Find(r.out, "[a] fake A up");
  Find(r.err, "[b] fake B stderr line");
  Find(r.out, "b exited with code 3; stopping the launch with its result");
  Find(r.out, "a stopped");
}

TEST_F(LaunchTest, RecordsEveryChannelButTheExcludedOnes) {
  const std::string path = dir_ + "/rec.launch";
  std::ofstream(path) << "[launch]\nrecord = true\nrecord_exclude = HEARTBEAT_B\n"
                         "status_interval_s = 0\n[process a]\n" +
                             Fake("--name A") + "[process b]\n" +
                             Fake("--name B --exit-after 1.0") + "after = a\nexit_with = true\n";
  const auto r = RunTool("vsgrasp-launch", Launch(path));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  Find(r.out, "recording every channel but HEARTBEAT_B to ");
  const size_t at = r.out.find("run folder: ");
  ASSERT_NE(at, std::string::npos);
  const std::string folder = r.out.substr(at + 12, r.out.find('\n', at) - at - 12);
  std::ifstream in(folder + "/lcm.log", std::ios::binary);
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("HEARTBEAT_A"), std::string::npos);
  EXPECT_EQ(log.find("HEARTBEAT_B"), std::string::npos);
}

TEST_F(LaunchTest, RespawnsOnFailureUpToMaxRestarts) {
  const std::string count = dir_ + "/count";
  const auto file =
      Write("[process flaky]\n" +
            Fake("--name FLAKY --exit-after 0.2 --exit-code 1 --count-file " + count) +
            "respawn = on-failure\nmax_restarts = 2\n");
  const auto r = RunTool("vsgrasp-launch", Launch(file));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  Find(r.out, "restarting in 1 s (restart 2 of 2)");
  Find(r.out, "no restarts left; stopping the launch");
  std::ifstream in(count);
  int starts = 0;
  for (std::string line; std::getline(in, line);) ++starts;
  EXPECT_EQ(starts, 3);
}

TEST_F(LaunchTest, NoHeartbeatWithinTheTimeoutStopsTheLaunch) {
  const auto file = Write("[process mute]\n" + Fake("--name MUTE --running-after 100") +
                          "startup_timeout_s = 0.5\n");
  const auto r = RunTool("vsgrasp-launch", Launch(file));
  EXPECT_EQ(r.exit_code, 1);
  Find(r.out, "mute sent no RUNNING heartbeat on HEARTBEAT_MUTE within");
}

TEST_F(LaunchTest, BadFileIsRejectedBeforeAnythingStarts) {
  const auto file = Write("[process a]\n" + Fake("--name A") + "after = ghost\n");
  const auto r = RunTool("vsgrasp-launch", Launch(file));
  EXPECT_EQ(r.exit_code, 2);
  Find(r.err, "test.launch:6: after: unknown process 'ghost'");
  EXPECT_EQ(r.out.find("started"), std::string::npos);
  EXPECT_NE(access((dir_ + "/runs").c_str(), F_OK), 0);  // no run folder made
}

TEST_F(LaunchTest, SigtermStopsEverythingWithinTwoSecondsEvenAStubbornProcess) {
  const auto file = Write("[process polite]\n" + Fake("--name POLITE") + "[process stubborn]\n" +
                          Fake("--name STUBBORN --ignore-sigterm") + "after = polite\n");
  // The shell starts the launcher, lets everything come up, sends SIGTERM and
  // reports how long the launcher took to exit.
  const std::string script = Launch(file) + " > " + dir_ +
                             "/out.txt 2>&1 & p=$!; sleep 2; "
                             "s=$(date +%s%N); kill -TERM $p; wait $p; rc=$?; e=$(date +%s%N); "
                             "echo $rc $(( (e - s) / 1000000 ))";
  const auto r = RunTool("vsgrasp-launch", script);
  int rc = -1, stop_ms = -1;
  ASSERT_EQ(std::sscanf(r.out.c_str(), "%d %d", &rc, &stop_ms), 2) << r.out;
  std::ifstream in(dir_ + "/out.txt");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(rc, 0) << out;
  EXPECT_LT(stop_ms, 2500) << out;  // 2 s grace, plus process start-up slack
  Find(out, "stubborn is running");
  Find(out, "polite stopped");
  Find(out, "stubborn did not stop within the grace period: killing it");
  Find(out, "all processes stopped");
}

TEST_F(LaunchTest, LaunchDirIsTheLaunchFilesOwnFolder) {
  // A launch file names the files beside it (a robot's camera.yaml) as
  // ${LAUNCH_DIR}/..., wherever it is copied to and whatever the working folder.
  const auto file = Write("[process a]\n" +
                          Fake("--name A --exit-after 0.3 --count-file ${LAUNCH_DIR}/beside.txt") +
                          "exit_with = true\n");
  const auto r = RunTool("vsgrasp-launch", "--check " + file);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto run = test::RunTool("vsgrasp-launch", Launch(file));
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  std::ifstream beside(dir_ + "/beside.txt");
  std::string line;
  EXPECT_TRUE(std::getline(beside, line)) << "nothing written beside the launch file";
  EXPECT_EQ(line, "start");
}

TEST(ShippedLaunchFilesTest, SimAndRobotLaunchAreValid) {
  const std::string config = std::string(VSGRASP_SOURCE_DIR) + "/config/";
  auto r = RunTool("vsgrasp-launch", "--check " + config + "sim.launch");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("start order: sim perception controller"), std::string::npos) << r.out;
  // Every program robot.launch names is the project's own.
  r = RunTool("vsgrasp-launch", "--check " + config + "robot.launch");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("start order: camera base_driver arm_driver perception controller"),
            std::string::npos)
      << r.out;
}

TEST(ShippedLaunchFilesTest, SimHilLaunchIsValid) {
  const std::string config = std::string(VSGRASP_SOURCE_DIR) + "/config/";
  const auto r = RunTool("vsgrasp-launch", "--check " + config + "sim-hil.launch");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("start order: sim arm_driver base_driver perception controller"),
            std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace vsgrasp
