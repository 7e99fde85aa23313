// vsgrasp-sim as a process: the --duration summary line, scenario validation with
// clear errors, the --sync timeout, clean exit on SIGTERM. LCM runs on memq:// (in
// process), so the tests need no multicast route, except the one that checks the
// simulator's kernel-side receive filter over udpm.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "tests/tools/run_command.h"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"
#include "vsgrasp_lcm/sim_clock_t.hpp"

namespace vsgrasp::sim {
namespace {

using test::LastLine;
using test::RunTool;

std::string WriteFile(const std::string& text) {
  char path[] = "/tmp/vsgrasp_sim_scenario_XXXXXX";
  const int fd = mkstemp(path);
  close(fd);
  std::ofstream(path) << text;
  return path;
}

class SimCliTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv("LCM_DEFAULT_URL", "memq://", 1); }
};

TEST_F(SimCliTest, FastRunPrintsTheSummaryAsItsLastLine) {
  const auto r = RunTool("vsgrasp-sim", "--fast --duration 1 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(LastLine(r.out));
  EXPECT_NEAR(j.at("sim_s").get<double>(), 1.0, 1e-6);
  EXPECT_EQ(j.at("frames").get<int>(), 30);  // 30 Hz camera
  EXPECT_GT(j.at("wall_s").get<double>(), 0.0);
  EXPECT_GT(j.at("real_time_factor").get<double>(), 0.0);
}

TEST_F(SimCliTest, ScenarioIsValidatedWithClearErrors) {
  struct Case {
    const char* json;
    const char* message;
  };
  const Case cases[] = {
      {R"({"robot_start": {"x_m": 0.5, "yawrad": 1}})", "unknown key 'yawrad'"},
      {R"({"objects": {"teapot": {"p_m": [1, 0, 0.5]}}})", "no movable object 'teapot'"},
      {R"({"objects": {"cup": {"p_m": [1, 0]}}})", "p_m must be [x, y, z]"},
      {R"({"arm_start": [0, 3.0, 0, 0]})", "arm_start[1]"},
      {R"({"faults": {"module_error": {"module_id": 9, "time_s": 1}}})", "module_id"},
      {R"({"lighting": {"scale": "bright"}})", "lighting.scale"},
      {R"({"robot_start": )", "not valid JSON"},
  };
  for (const Case& c : cases) {
    const std::string path = WriteFile(c.json);
    const auto r = RunTool("vsgrasp-sim", "--fast --duration 0.1 --scenario " + path);
    EXPECT_EQ(r.exit_code, 2) << c.json;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.json << " gave: " << r.err;
    std::remove(path.c_str());
  }
  // Hardware in the loop needs the wall clock (the drivers run on it), and two paths.
  const auto hil_fast = RunTool("vsgrasp-sim", "--fast --duration 0.1 --hil-arm /tmp/never.pty");
  EXPECT_EQ(hil_fast.exit_code, 2);
  EXPECT_NE(hil_fast.err.find("--hil-arm / --hil-base need --realtime"), std::string::npos)
      << hil_fast.err;
  const auto hil_same =
      RunTool("vsgrasp-sim", "--duration 0.1 --hil-arm /tmp/same.pty --hil-base /tmp/same.pty");
  EXPECT_EQ(hil_same.exit_code, 2);
  EXPECT_NE(hil_same.err.find("must be different paths"), std::string::npos) << hil_same.err;
  const auto missing = RunTool("vsgrasp-sim", "--fast --duration 0.1 --scenario /nonexistent.json");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/nonexistent.json"), std::string::npos);
}

TEST_F(SimCliTest, ValidScenarioRuns) {
  const std::string path = WriteFile(R"({
    "robot_start": {"x_m": 0.2, "y_m": 0.1, "yaw_rad": 0.3},
    "arm_start": [0, 0.3, 0, -1.5],
    "lighting": {"scale": 0.6},
    "track_slip": {"longitudinal": 0.05, "yaw": 0.1},
    "objects": {"cup": {"p_m": [1.2, -0.1, 0.41], "yaw_rad": 0.5}},
    "faults": {"image_noise_std": 3, "drop_every_nth_frame": 10, "added_latency_s": 0.02,
               "module_error": {"module_id": 3, "time_s": 0.2}}})");
  const auto r = RunTool("vsgrasp-sim", "--fast --duration 0.5 --scenario " + path);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::remove(path.c_str());
}

// Same seed and scenario, same trajectory and images, bit for bit (the digest covers
// qpos, qvel and the last rendered frame, noise included); another seed differs.
TEST_F(SimCliTest, FastRunsAreDeterministic) {
  const std::string path =
      WriteFile(R"({"robot_start": {"x_m": 0.3}, "arm_start": [0, 0.25, 0, -1.5],
                                         "faults": {"image_noise_std": 4}})");
  auto digest = [&](int seed) {
    const auto r = RunTool("vsgrasp-sim", "--fast --duration 0.6 --seed " + std::to_string(seed) +
                                              " --scenario " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const size_t at = r.err.find("final state digest ");
    EXPECT_NE(at, std::string::npos) << r.err;
    return at == std::string::npos ? std::string() : r.err.substr(at + 19, 16);
  };
  const std::string a = digest(7), b = digest(7), c = digest(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::remove(path.c_str());
}

TEST_F(SimCliTest, BadArgumentsAreErrors) {
  EXPECT_EQ(RunTool("vsgrasp-sim", "--bogus").exit_code, 2);
  EXPECT_EQ(RunTool("vsgrasp-sim", "--duration -1").exit_code, 2);
  EXPECT_EQ(RunTool("vsgrasp-sim", "--seed 1.5").exit_code, 2);
  const auto r = RunTool("vsgrasp-sim", "--sync CONTROLLER --duration 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--fast"), std::string::npos);
  // --rt-priority: [0, 99], and not with --fast (which never sleeps).
  const auto fast = RunTool("vsgrasp-sim", "--fast --rt-priority 10 --duration 1");
  EXPECT_EQ(fast.exit_code, 2);
  EXPECT_NE(fast.err.find("--rt-priority needs --realtime"), std::string::npos) << fast.err;
  EXPECT_EQ(RunTool("vsgrasp-sim", "--rt-priority 100").exit_code, 2);
  EXPECT_EQ(RunTool("vsgrasp-sim", "--rt-priority 1.5").exit_code, 2);
}

TEST_F(SimCliTest, SilentSyncProcessIsAClearError) {
  // Never started: the start-up timeout applies (not --sync-timeout), and says so.
  const auto r = RunTool(
      "vsgrasp-sim",
      "--fast --sync CONTROLLER --sync-timeout 100 --sync-startup-timeout 0.3 --duration 1");
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_NE(
      r.err.find("'CONTROLLER' did not acknowledge tick 0 within the start-up timeout of 0.3 s"),
      std::string::npos)
      << r.err;
  EXPECT_EQ(RunTool("vsgrasp-sim", "--fast --sync A --sync-startup-timeout 0").exit_code, 2);
}

TEST_F(SimCliTest, ViewWithoutADisplayIsAClearError) {
  const char* display = std::getenv("DISPLAY");
  const std::string saved = display != nullptr ? display : "";
  unsetenv("DISPLAY");
  unsetenv("WAYLAND_DISPLAY");
  const auto r = RunTool("vsgrasp-sim", "--view --fast --duration 0.1");
  if (display != nullptr) setenv("DISPLAY", saved.c_str(), 1);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--view needs a display, and DISPLAY is not set"), std::string::npos)
      << r.err;
}

// A smoke run of the window under a virtual X server, when xvfb-run is installed.
TEST_F(SimCliTest, ViewOpensAWindowUnderXvfb) {
  if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "xvfb-run is not installed";
  const std::string cmd =
      std::string("xvfb-run -a -s '-screen 0 1280x1024x24' ") + VSGRASP_BIN_DIR +
      "/vsgrasp-sim --view --fast --duration 0.5 2>/tmp/vsgrasp_sim_view_err.txt";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int status = pclose(pipe);
  std::ifstream err_file("/tmp/vsgrasp_sim_view_err.txt");
  const std::string err((std::istreambuf_iterator<char>(err_file)),
                        std::istreambuf_iterator<char>());
  std::remove("/tmp/vsgrasp_sim_view_err.txt");
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << err;
  const nlohmann::json j = nlohmann::json::parse(LastLine(out));
  EXPECT_EQ(j.at("frames").get<int>(), 15);
}

TEST_F(SimCliTest, RandomizedScenarioReportsWhatItDrew) {
  const std::string path = std::string(VSGRASP_SIM_SCENARIOS_DIR) + "/randomized.json";
  const auto a = RunTool("vsgrasp-sim", "--fast --duration 0.1 --seed 5 --scenario " + path);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const size_t at = a.err.find("vsgrasp-sim: randomized (seed 5): {");
  ASSERT_NE(at, std::string::npos) << a.err;
  const std::string line = a.err.substr(at, a.err.find('\n', at) - at);
  const nlohmann::json j = nlohmann::json::parse(line.substr(line.find('{')));
  for (const char* key : {"target", "distance_m", "bearing_deg", "heading_deg", "robot_start",
                          "lighting_scale", "track_slip"}) {
    EXPECT_TRUE(j.contains(key)) << key << " missing in " << line;
  }
  const auto b = RunTool("vsgrasp-sim", "--fast --duration 0.1 --seed 5 --scenario " + path);
  EXPECT_NE(b.err.find(line), std::string::npos) << "the same seed drew differently";
}

TEST_F(SimCliTest, ExampleScenariosRun) {
  for (const char* name : {"default.json", "faults.json", "randomized.json"}) {
    const auto r = RunTool("vsgrasp-sim", std::string("--fast --duration 0.2 --scenario ") +
                                              VSGRASP_SIM_SCENARIOS_DIR + "/" + name);
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
  }
}

TEST_F(SimCliTest, RealtimeSummaryCountsLateFrames) {
  // No timing assertion: only that the figures are there and consistent.
  const auto r = RunTool("vsgrasp-sim", "--realtime --duration 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(LastLine(r.out));
  EXPECT_EQ(j.at("frames").get<int>(), 15);
  // Frames are published or, on an overloaded machine, skipped; never lost silently.
  EXPECT_EQ(j.at("frames_published").get<int>() + j.at("frames_skipped").get<int>(), 15);
  EXPECT_LE(j.at("late_frames").get<int>(), j.at("frames_published").get<int>());
  EXPECT_GE(j.at("frame_delay_ms").at("max").get<double>(),
            j.at("frame_delay_ms").at("p50").get<double>());
  EXPECT_NE(r.err.find(std::to_string(j.at("frames_published").get<int>()) + " frames published"),
            std::string::npos)
      << r.err;
}

// Over udpm the simulator asks the kernel to pass it only its own inputs
// (runtime::FilterUdpmReceive): a synced process's acknowledgements and base
// commands still reach it, while it publishes its images and clock on the same bus.
TEST_F(SimCliTest, OverUdpmTheReceiveFilterPassesCommandsAndAcknowledgements) {
  const std::string url = "udpm://239.255.76.67:" + std::to_string(7500 + getpid() % 90) +
                          "?ttl=0&recv_buf_size=4194304";
  setenv("LCM_DEFAULT_URL", url.c_str(), 1);
  lcm::LCM lcm(url);
  if (!lcm.good()) GTEST_SKIP() << "LCM cannot open " << url;
  struct Tester {
    lcm::LCM* lcm;
    int64_t last_tick = -1;
    int64_t commands = 0;
    vsgrasp_lcm::base_status_t base{};
    void OnClock(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::sim_clock_t* c) {
      if (c->tick <= last_tick) return;
      last_tick = c->tick;
      vsgrasp_lcm::base_command_t cmd{};
      cmd.utime = c->utime;
      cmd.seq = commands++;
      cmd.mode = c->tick < 5 ? vsgrasp_lcm::base_command_t::MODE_ENABLE
                             : vsgrasp_lcm::base_command_t::MODE_VELOCITY;
      cmd.v_m_s = 0.2;
      cmd.source_image_utime = -1;
      lcm->publish(channels::kBaseCommand, &cmd);
      vsgrasp_lcm::sim_clock_ack_t ack{};
      ack.utime = c->utime;
      ack.tick = c->tick;
      ack.process = "TESTER";
      lcm->publish(channels::kSimClockAck, &ack);
    }
    void OnBase(const lcm::ReceiveBuffer*, const std::string&,
                const vsgrasp_lcm::base_status_t* b) {
      base = *b;
    }
  } tester{&lcm};
  lcm.subscribe(channels::kSimClock, &Tester::OnClock, &tester);
  lcm.subscribe(channels::kBaseStatus, &Tester::OnBase, &tester);
  std::atomic<bool> done{false};
  test::CommandResult r;
  std::thread sim([&] {
    r = RunTool("vsgrasp-sim",
                "--fast --sync TESTER --duration 1 --sync-startup-timeout 30 --sync-timeout 10");
    done = true;
  });
  while (!done) runtime::HandleOne(lcm, 20);
  sim.join();
  ASSERT_EQ(r.exit_code, 0) << r.err;  // every tick's acknowledgement got through
  EXPECT_EQ(r.err.find("receiving every message"), std::string::npos) << r.err;
  EXPECT_EQ(tester.last_tick, 999);
  // The velocity commands were obeyed: the driver names the last one it took.
  EXPECT_GT(tester.base.last_command_utime, 900000);
  EXPECT_GT(tester.base.v_m_s, 0.05);
}

TEST_F(SimCliTest, ExitsCleanlyOnSigterm) {
  const std::string cmd =
      std::string("sh -c '") + VSGRASP_BIN_DIR +
      "/vsgrasp-sim --realtime >/dev/null 2>&1 & p=$!; sleep 3; kill -TERM $p; wait $p'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace vsgrasp::sim
