// vsgrasp-base-driver end to end: BaseDriverProcess (drivers/base/
// base_driver_process.h) in process on LCM memq://, on a SerialPort on a
// pseudo-terminal's slave, the scripted ARCOS robot on its master in a thread
// (wall time); BASE_COMMAND and ESTOP in, BASE_STATUS and the heartbeat out.
// And the program's --probe against the same robot, and against silence.

#include "drivers/base/base_driver_process.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "common/arcos/arcos_protocol.h"
#include "common/runtime/runtime.h"
#include "common/serial/pseudo_terminal.h"
#include "common/serial/serial_port.h"
#include "lcmtypes/channels.h"
#include "tests/common/runtime/run_with_watchdog.h"
#include "tests/drivers/base/scripted_arcos_robot.h"
#include "tests/tools/run_command.h"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/estop_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"

namespace vsgrasp::drivers {
namespace {

using Cmd = vsgrasp_lcm::base_command_t;
using Status = vsgrasp_lcm::base_status_t;
using test::ScriptedArcosRobot;

// The robot on the pseudo-terminal's master, on the wall clock, in a thread.
class RobotOnPty {
 public:
  explicit RobotOnPty(PseudoTerminal* pty) : pty_(pty), thread_([this] { Loop(); }) {}
  ~RobotOnPty() { Halt(); }
  /// Ends the robot's thread (idempotent).
  void Halt() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  template <typename F>
  auto With(F&& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(robot_);
  }

 private:
  void Loop() {
    std::uint8_t buffer[512];
    while (!stop_) {
      const std::size_t n =
          pty_->master().Read(buffer, sizeof buffer, std::chrono::milliseconds(5));
      std::lock_guard<std::mutex> lock(mutex_);
      const std::int64_t now = runtime::WallUtime();
      if (n > 0) robot_.Receive(buffer, n, now);
      robot_.Advance(now);
      const std::size_t m = robot_.Take(buffer, sizeof buffer);
      if (m > 0) pty_->master().Write(buffer, m);
    }
  }
  PseudoTerminal* pty_;
  std::mutex mutex_;
  ScriptedArcosRobot robot_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Listener {
  explicit Listener(lcm::LCM* lcm) {
    lcm->subscribe(channels::kBaseStatus, &Listener::OnStatus, this);
    lcm->subscribe("HEARTBEAT_BASE_DRIVER", &Listener::OnHeartbeat, this);
  }
  void OnStatus(const lcm::ReceiveBuffer*, const std::string&, const Status* m) {
    std::lock_guard<std::mutex> lock(mutex);
    status.push_back(*m);
  }
  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::heartbeat_t* m) {
    std::lock_guard<std::mutex> lock(mutex);
    heartbeats.push_back(*m);
  }
  std::size_t Count() {
    std::lock_guard<std::mutex> lock(mutex);
    return status.size();
  }
  std::mutex mutex;
  std::vector<Status> status;
  std::vector<vsgrasp_lcm::heartbeat_t> heartbeats;
};

void Sleep(double s) { std::this_thread::sleep_for(std::chrono::microseconds(long(s * 1e6))); }

TEST(BaseDriverProcessTest, EndToEndOverAPseudoTerminal) {
  PseudoTerminal pty = PseudoTerminal::Open();
  RobotOnPty robot(&pty);
  SerialPort port = SerialPort::Open(pty.slave_path(), 9600);
  SerialTransport transport(&port);
  arcos::ArcosProtocol protocol;
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Listener listener(&lcm);
  BaseDriverProcessOptions options;
  options.port_name = pty.slave_path();
  BaseDriverProcess process(options, &lcm, &transport, &protocol);

  std::atomic<bool> done{false};
  std::atomic<std::int64_t> drive_us{0};  // from the first VELOCITY to the last
  std::thread user([&] {
    auto publish = [&](std::int8_t mode, double v, double w, std::int64_t source = 0) {
      Cmd c{};
      c.utime = runtime::WallUtime();
      c.mode = mode;
      c.v_m_s = v;
      c.w_rad_s = w;
      c.source_image_utime = source;
      lcm.publish(channels::kBaseCommand, &c);
    };
    // Wait for the connection (the first BASE_STATUS), then drive as the controller: 100 Hz.
    for (int i = 0; i < 300 && listener.Count() == 0; ++i) Sleep(0.01);
    for (int i = 0; i < 30; ++i, Sleep(0.01)) publish(Cmd::MODE_ENABLE, 0, 0);
    const std::int64_t drive_start = runtime::WallUtime();
    for (int i = 0; i < 100; ++i, Sleep(0.01)) publish(Cmd::MODE_VELOCITY, 0.2, 0, 4242);
    drive_us = runtime::WallUtime() - drive_start;
    publish(Cmd::MODE_VELOCITY, std::nan(""), 0);  // refused, counted
    publish(Cmd::MODE_VELOCITY, 0.9, 0);           // beyond 0.6 m/s: refused, counted
    Sleep(0.6);                                    // no commands: the watchdog stops it
    vsgrasp_lcm::estop_t e{};
    e.engaged = true;
    e.source = "test";
    lcm.publish(channels::kEstop, &e);
    Sleep(0.3);
    // The SIPs stop: a comm fault, the heartbeat DEGRADED; then they return.
    robot.With([](ScriptedArcosRobot& r) { return r.send_sips = false; });
    Sleep(0.7);
    robot.With([](ScriptedArcosRobot& r) { return r.send_sips = true; });
    Sleep(0.4);
    done = true;
    process.Stop();
  });
  const auto run = test::RunWithWatchdog(&process, &lcm, std::chrono::seconds(20));
  user.join();
  ASSERT_FALSE(run.timed_out);
  EXPECT_EQ(run.summary.exit_code, 0) << run.summary.error;
  EXPECT_EQ(run.summary.rejected_commands, 2);
  EXPECT_EQ(run.summary.protocol_errors, 0);

  std::lock_guard<std::mutex> lock(listener.mutex);
  ASSERT_GT(listener.status.size(), 50u);
  // seq +1 per message, utime never ahead of the publishing.
  for (std::size_t i = 1; i < listener.status.size(); ++i) {
    EXPECT_EQ(listener.status[i].seq, listener.status[i - 1].seq + 1);
    EXPECT_GE(listener.status[i].utime, listener.status[i - 1].utime);
  }
  // It moved forward about 0.2 m/s for 1 s (plus the watchdog's 250 ms).
  double max_v = 0, max_x = 0;
  bool enabled = false, watchdog_after = false, estopped = false, traced = false;
  for (const Status& s : listener.status) {
    max_v = std::max(max_v, s.v_m_s);
    max_x = std::max(max_x, s.x_m);
    enabled |= (s.flags & Status::FLAG_MOTORS_ENABLED) != 0;
    if (max_x > 0.1 && (s.flags & Status::FLAG_WATCHDOG_STOPPED)) watchdog_after = true;
    estopped |= (s.flags & Status::FLAG_ESTOPPED) != 0;
    traced |= s.last_command_source_image_utime == 4242 && s.last_command_applied_utime > 0;
  }
  EXPECT_TRUE(enabled);
  EXPECT_DOUBLE_EQ(max_v, 0.2);
  // 0.2 m/s from the first VEL2 (the next cycle, <= 20 ms) until the watchdog's
  // STOP 250-270 ms after the last obeyed command, to the robot's millimetre counts.
  EXPECT_NEAR(max_x, 0.2 * (drive_us * 1e-6 + 0.25), 0.02) << drive_us;
  EXPECT_TRUE(watchdog_after);
  EXPECT_TRUE(estopped);
  EXPECT_TRUE(traced);
  bool comm_fault = false;
  for (const Status& s : listener.status) comm_fault |= (s.flags & Status::FLAG_COMM_FAULT) != 0;
  EXPECT_TRUE(comm_fault);
  EXPECT_EQ(listener.status.back().flags & Status::FLAG_COMM_FAULT, 0);
  EXPECT_EQ(listener.status.back().v_m_s, 0.0);
  robot.With([](ScriptedArcosRobot& r) {
    EXPECT_EQ(r.decode_errors, 0);
    EXPECT_GE(r.Count("VEL2"), 40u);
    EXPECT_GE(r.Count("E_STOP"), 1u);
    EXPECT_EQ(r.right_units, 0);
    return 0;
  });
  // Heartbeats: RUNNING once connected, errors = the two refused commands.
  ASSERT_FALSE(listener.heartbeats.empty());
  bool running = false;
  for (const auto& h : listener.heartbeats)
    running |= h.state == vsgrasp_lcm::heartbeat_t::STATE_RUNNING;
  EXPECT_TRUE(running);
  bool degraded = false;
  for (const auto& h : listener.heartbeats) {
    degraded |= h.state == vsgrasp_lcm::heartbeat_t::STATE_DEGRADED &&
                h.message.find("no status packet") != std::string::npos;
  }
  EXPECT_TRUE(degraded);
  EXPECT_EQ(listener.heartbeats.back().state, vsgrasp_lcm::heartbeat_t::STATE_STOPPING);
  EXPECT_EQ(listener.heartbeats.back().errors, 2);
  EXPECT_EQ(listener.heartbeats.back().process, "BASE_DRIVER");
}

TEST(BaseDriverProcessTest, ALostLineEndsTheRunWithAnError) {
  PseudoTerminal pty = PseudoTerminal::Open();
  RobotOnPty robot(&pty);
  SerialPort port = SerialPort::Open(pty.slave_path(), 9600);
  SerialTransport transport(&port);
  arcos::ArcosProtocol protocol;
  lcm::LCM lcm("memq://");
  Listener listener(&lcm);
  BaseDriverProcessOptions options;
  options.port_name = pty.slave_path();
  BaseDriverProcess process(options, &lcm, &transport, &protocol);
  std::thread unplug([&] {
    for (int i = 0; i < 300 && listener.Count() == 0; ++i) Sleep(0.01);
    robot.Halt();
    pty.master().Close();  // the adapter unplugged: the slave hangs up
  });
  const auto run = test::RunWithWatchdog(&process, &lcm, std::chrono::seconds(10));
  unplug.join();
  ASSERT_FALSE(run.timed_out);
  EXPECT_EQ(run.summary.exit_code, 1);
  EXPECT_FALSE(run.summary.error.empty());
  std::lock_guard<std::mutex> lock(listener.mutex);
  ASSERT_FALSE(listener.heartbeats.empty());
  EXPECT_EQ(listener.heartbeats.back().state, vsgrasp_lcm::heartbeat_t::STATE_ERROR);
  EXPECT_EQ(listener.heartbeats.back().message, run.summary.error);
}

TEST(BaseDriverProcessTest, ProbeProgramPrintsTheRobotsIdentity) {
  PseudoTerminal pty = PseudoTerminal::Open();
  RobotOnPty robot(&pty);
  const test::CommandResult r =
      test::RunTool("vsgrasp-base-driver", "--probe --port " + pty.slave_path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["connected"], true);
  EXPECT_EQ(j["protocol"], "ARCOS");
  EXPECT_EQ(j["name"], "Grandar");
  EXPECT_EQ(j["type"], "AS-RF");
  EXPECT_EQ(j["subtype"], "scripted");
  // Closed again (the robot's thread reads the CLOSE within a few ms).
  bool closed = false;
  for (int i = 0; i < 100 && !closed; ++i, Sleep(0.01)) {
    closed = robot.With([](ScriptedArcosRobot& rb) { return !rb.open && rb.Count("CLOSE") == 1; });
  }
  EXPECT_TRUE(closed);
}

TEST(BaseDriverProcessTest, ProbeProgramFailsClearlyWhenNothingAnswers) {
  PseudoTerminal pty = PseudoTerminal::Open();  // nobody on the master
  const std::string config = ::testing::TempDir() + "/base_probe_fast.yaml";
  std::ofstream(config) << "connect:\n  retry_s: 0.05\n  max_attempts: 3\n";
  const test::CommandResult r = test::RunTool(
      "vsgrasp-base-driver", "--probe --port " + pty.slave_path() + " --config " + config);
  EXPECT_EQ(r.exit_code, 1);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["connected"], false);
  EXPECT_NE(r.err.find("no base answered on " + pty.slave_path()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("after 3 attempts"), std::string::npos) << r.err;
}

TEST(BaseDriverProcessTest, ProgramRefusesBadFlags) {
  EXPECT_EQ(test::RunTool("vsgrasp-base-driver", "").exit_code, 2);  // no --port
  EXPECT_EQ(test::RunTool("vsgrasp-base-driver", "--port /dev/null --baud 12345").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-base-driver", "--port /dev/null --rate 0").exit_code, 2);
  const test::CommandResult missing =
      test::RunTool("vsgrasp-base-driver", "--port /dev/vsgrasp-no-such-tty");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/dev/vsgrasp-no-such-tty"), std::string::npos) << missing.err;
  const test::CommandResult printed = test::RunTool("vsgrasp-base-driver", "--print-config");
  EXPECT_EQ(printed.exit_code, 0);
  EXPECT_NE(printed.out.find("max_v_m_s: 0.6"), std::string::npos);
}

}  // namespace
}  // namespace vsgrasp::drivers
