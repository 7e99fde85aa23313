// The vsgrasp-arm-driver process end to end over a pseudo-terminal: SlcanBus on
// the pty's slave (as on /dev/ttyACM0), and on the master side, in a thread, the
// SLCAN adapter (common/can/slcan_adapter.h) with scripted M5 modules behind it
// (scripted_m5_bus.h) moving in wall time. The process class runs on LCM memq://:
// it starts the modules, publishes ARM_STATUS and the heartbeat, and a VELOCITY
// ARM_COMMAND moves module 2. The program itself answers --probe over a pty too, and
// refuses to run when a configured module is missing.

#include "drivers/arm/arm_driver_process.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "common/can/open_can_bus.h"
#include "common/can/slcan_adapter.h"
#include "common/serial/pseudo_terminal.h"
#include "lcmtypes/channels.h"
#include "tests/common/runtime/run_with_watchdog.h"
#include "tests/drivers/arm/driver_fixture.h"
#include "tests/tools/run_command.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/gripper_status_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"

namespace vsgrasp {
namespace {

using std::chrono::milliseconds;
using Steady = std::chrono::steady_clock;

// The adapter and its bus: host bytes in through SlcanAdapter, transmitted frames to
// the scripted modules, their answers back as received-frame lines.
class AdapterWithModules {
 public:
  explicit AdapterWithModules(PseudoTerminal* pty) : pty_(pty) { test::AddRobot(&modules_); }
  void Start() {
    thread_ = std::thread([this] { Run(); });
  }
  ~AdapterWithModules() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  template <class F>
  void With(F f) {
    std::lock_guard<std::mutex> lock(mutex_);
    f(modules_);
  }
  int64_t transmitted() const { return transmitted_; }

 private:
  void Run() {
    auto last = Steady::now();
    while (!stop_) {
      uint8_t buf[256];
      size_t n = 0;
      try {
        n = pty_->master().Read(buf, sizeof(buf), milliseconds(1));
      } catch (const std::exception&) {
        return;
      }
      std::string out;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto now = Steady::now();
        modules_.Advance(std::chrono::duration<double>(now - last).count());
        last = now;
        for (size_t i = 0; i < n; ++i) {
          SlcanAdapterStep step;
          if (!adapter_.Push(buf[i], &step)) continue;
          out.append(step.reply, step.reply_length);
          if (step.command != SlcanHostCommand::kTransmit || !step.accepted) continue;
          ++transmitted_;
          for (const CanFrame& reply : modules_.Handle(step.frame)) {
            char line[kSlcanMaxFrameChars + 1];
            out.append(line, SlcanAdapter::EncodeReceived(reply, line, sizeof(line)));
          }
        }
      }
      if (!out.empty()) {
        pty_->master().Write(reinterpret_cast<const uint8_t*>(out.data()), out.size());
      }
    }
  }

  PseudoTerminal* pty_;
  std::mutex mutex_;
  SlcanAdapter adapter_;
  test::ScriptedModules modules_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> transmitted_{0};
  std::thread thread_;
};

TEST(ArmDriverProcessTest, EndToEndOverAPseudoTerminal) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterWithModules adapter(&pty);
  adapter.Start();
  std::unique_ptr<CanBus> bus = OpenCanBus("slcan:" + pty.slave_path() + "@1000000");
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());

  arm_driver::ArmDriverProcessOptions opt;
  opt.settings.startup_timeout_s = 3.0;
  // This test is about the path, not comm-loss timing: a loaded test machine may
  // stall the adapter thread for more than the default 50 ms.
  opt.settings.comm_loss_s = 1.0;
  arm_driver::ArmDriverProcess process(opt, &lcm, bus.get());

  struct Seen {
    int statuses = 0;
    int gripper_statuses = 0;
    int64_t last_seq = -1;
    bool seq_ok = true;
    double start_rad = 0, moved_rad = 0;
    bool commanded = false;
    bool running = false;
    bool module_ids_ok = true;
    int64_t heartbeat_errors = 0;
  } seen;
  struct Handler {
    Seen* seen;
    lcm::LCM* lcm;
    arm_driver::ArmDriverProcess* process;
    void OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                  const vsgrasp_lcm::arm_status_t* msg) {
      if (seen->last_seq >= 0 && msg->seq != seen->last_seq + 1) seen->seq_ok = false;
      seen->last_seq = msg->seq;
      ++seen->statuses;
      if (msg->num_modules != 4) {
        seen->module_ids_ok = false;
        return;
      }
      for (int i = 0; i < 4; ++i) seen->module_ids_ok &= msg->modules[i].module_id == i + 1;
      const double q = msg->modules[1].position_rad;
      if (!seen->commanded) {
        seen->start_rad = q;
        seen->commanded = true;
        // One malformed command: ignored whole, counted in the heartbeat.
        vsgrasp_lcm::arm_command_t bad{};
        bad.modules = {test::Velocity(2, std::nan(""))};
        bad.num_modules = 1;
        lcm->publish(channels::kArmCommand, &bad);
      }
      // The controller's 100 Hz: a velocity for module 2 with every status.
      vsgrasp_lcm::arm_command_t cmd{};
      cmd.utime = msg->utime;
      cmd.modules = {test::Velocity(2, 0.5)};
      cmd.num_modules = 1;
      lcm->publish(channels::kArmCommand, &cmd);
      seen->moved_rad = q - seen->start_rad;
      if (seen->moved_rad > 0.05 && seen->gripper_statuses > 0 && seen->running) process->Stop();
    }
    void OnGripper(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::gripper_status_t*) {
      ++seen->gripper_statuses;
    }
    void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                     const vsgrasp_lcm::heartbeat_t* msg) {
      if (msg->state == vsgrasp_lcm::heartbeat_t::STATE_RUNNING) seen->running = true;
      seen->heartbeat_errors = msg->errors;
    }
  } handler{&seen, &lcm, &process};
  lcm.subscribe(channels::kArmStatus, &Handler::OnStatus, &handler);
  lcm.subscribe(channels::kGripperStatus, &Handler::OnGripper, &handler);
  lcm.subscribe("HEARTBEAT_ARM_DRIVER", &Handler::OnHeartbeat, &handler);

  const auto run = test::RunWithWatchdog(&process, &lcm, milliseconds(15000));
  EXPECT_FALSE(run.timed_out) << "module 2 never moved 0.05 rad (moved " << seen.moved_rad << ")";
  EXPECT_EQ(run.summary.exit_code, 0) << run.summary.message;
  EXPECT_GT(seen.statuses, 5);
  EXPECT_TRUE(seen.seq_ok);
  EXPECT_TRUE(seen.module_ids_ok);
  EXPECT_TRUE(seen.running);
  EXPECT_GT(seen.moved_rad, 0.05);
  EXPECT_EQ(run.summary.rejected, 1);
  EXPECT_EQ(seen.heartbeat_errors, 1);  // the final STOPPING heartbeat
  adapter.With([](test::ScriptedModules& m) {
    EXPECT_GT(m[2].position, 0.25);
    EXPECT_NEAR(m[1].position, 0.1, 1e-9);  // never asked to move: never moved
    EXPECT_GT(m[1].watchdog_refreshes, 0);
    // Stopping halted every module, the one moving too.
    for (int id = 1; id <= 5; ++id) EXPECT_TRUE(m[id].halted) << "module " << id;
  });
}

// A module that stops answering while the driver runs: COMM_ERROR in ARM_STATUS
// and a DEGRADED heartbeat naming it, counted in the heartbeat's errors.
TEST(ArmDriverProcessTest, ModuleLostWhileRunningIsCommErrorAndADegradedHeartbeat) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterWithModules adapter(&pty);
  adapter.Start();
  std::unique_ptr<CanBus> bus = OpenCanBus("slcan:" + pty.slave_path());
  lcm::LCM lcm("memq://");
  arm_driver::ArmDriverProcessOptions opt;
  opt.settings.startup_timeout_s = 3.0;
  opt.settings.comm_loss_s = 0.3;  // margin for a loaded machine's stalls (see above)
  arm_driver::ArmDriverProcess process(opt, &lcm, bus.get());
  struct Handler {
    AdapterWithModules* adapter;
    arm_driver::ArmDriverProcess* process;
    bool silenced = false;
    bool comm_error_seen = false;
    std::string degraded_message;
    int64_t errors = 0;
    void OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                  const vsgrasp_lcm::arm_status_t* msg) {
      if (!silenced) {
        adapter->With([](test::ScriptedModules& m) { m[3].silent = true; });
        silenced = true;
      }
      if (msg->modules[2].state & vsgrasp_lcm::arm_module_status_t::STATE_COMM_ERROR)
        comm_error_seen = true;
    }
    void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                     const vsgrasp_lcm::heartbeat_t* msg) {
      errors = msg->errors;
      if (msg->state == vsgrasp_lcm::heartbeat_t::STATE_DEGRADED) {
        degraded_message = msg->message;
        process->Stop();
      }
    }
  } handler{&adapter, &process};
  lcm.subscribe(channels::kArmStatus, &Handler::OnStatus, &handler);
  lcm.subscribe("HEARTBEAT_ARM_DRIVER", &Handler::OnHeartbeat, &handler);
  const auto run = test::RunWithWatchdog(&process, &lcm, milliseconds(10000));
  EXPECT_FALSE(run.timed_out);
  EXPECT_TRUE(handler.comm_error_seen);
  EXPECT_EQ(handler.degraded_message, "no answer from module(s) 3");
  EXPECT_EQ(run.summary.comm_errors, 1);
  EXPECT_EQ(handler.errors, 1);
}

TEST(ArmDriverProcessTest, MissingModuleStopsTheProcessNamingIt) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterWithModules adapter(&pty);
  adapter.With([](test::ScriptedModules& m) { m[3].silent = true; });
  adapter.Start();
  std::unique_ptr<CanBus> bus = OpenCanBus("slcan:" + pty.slave_path());
  lcm::LCM lcm("memq://");
  arm_driver::ArmDriverProcessOptions opt;
  opt.settings.startup_timeout_s = 0.3;
  arm_driver::ArmDriverProcess process(opt, &lcm, bus.get());
  const auto run = test::RunWithWatchdog(&process, &lcm, milliseconds(5000));
  EXPECT_EQ(run.summary.exit_code, 1);
  EXPECT_NE(run.summary.message.find("module 3 did not answer"), std::string::npos)
      << run.summary.message;
}

TEST(ArmDriverProcessTest, ProgramProbesThePseudoTerminalsModules) {
  PseudoTerminal pty = PseudoTerminal::Open();
  AdapterWithModules adapter(&pty);
  adapter.Start();
  auto r = test::RunTool("vsgrasp-arm-driver", "--can slcan:" + pty.slave_path() + " --probe");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out,
            "{\"id\":1,\"version\":17938}\n{\"id\":2,\"version\":17938}\n"
            "{\"id\":3,\"version\":17938}\n{\"id\":4,\"version\":17938}\n"
            "{\"id\":5,\"version\":17938}\n");
  adapter.With([](test::ScriptedModules& m) {
    for (int id = 1; id <= 5; ++id) m[id].silent = true;
  });
  r = test::RunTool("vsgrasp-arm-driver", "--can slcan:" + pty.slave_path() + " --probe");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("no module answered"), std::string::npos) << r.err;
  // Bad arguments: exit 2 with one line.
  r = test::RunTool("vsgrasp-arm-driver", "--can nonsense:x");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace vsgrasp
