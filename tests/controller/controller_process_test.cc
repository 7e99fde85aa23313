// The vsgrasp-controller loop run in process on LCM memq:// (controller_process.h).
//
// On the simulated clock the test plays vsgrasp-sim --fast --sync CONTROLLER
// from its SIM_CLOCK_ACK handler: each acknowledgement of tick N publishes the
// robot's state for tick N + 1 and then SIM_CLOCK N + 1, all on the thread
// that runs the loop, so every check there is exact: one cycle per period,
// every tick acknowledged once and after the cycle's commands, heartbeats at
// 5 Hz of simulated time, the detections received before a tick taken in at
// that tick, malformed inputs counted and ignored, a stale status holding the
// robot and then failing the task.
//
// On the wall clock the loop runs on a thread of its own while this thread
// publishes statuses and detections; the checks are on counts and on the
// deadline grid (the --cycle-log), never on wall-clock durations.

#include "controller/controller_process.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "lcmtypes/channels.h"
#include "tests/common/runtime/run_with_watchdog.h"
#include "tests/controller/cycle_log_reader.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/gripper_command_t.hpp"
#include "vsgrasp_lcm/gripper_status_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"
#include "vsgrasp_lcm/sim_clock_t.hpp"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp {
namespace {

namespace ch = channels;
using vsgrasp_lcm::arm_module_command_t;
using vsgrasp_lcm::base_command_t;
using vsgrasp_lcm::heartbeat_t;
using vsgrasp_lcm::servo_status_t;

constexpr char kHeartbeat[] = "HEARTBEAT_CONTROLLER";

// Everything the controller publishes, in arrival order.
struct Recorder {
  explicit Recorder(lcm::LCM* lcm) {
    lcm->subscribe(ch::kBaseCommand, &Recorder::OnBase, this);
    lcm->subscribe(ch::kArmCommand, &Recorder::OnArm, this);
    lcm->subscribe(ch::kGripperCommand, &Recorder::OnGripper, this);
    lcm->subscribe(ch::kServoStatus, &Recorder::OnStatus, this);
    lcm->subscribe(kHeartbeat, &Recorder::OnHeartbeat, this);
    lcm->subscribe(ch::kSimClockAck, &Recorder::OnAck, this);
  }
  void OnBase(const lcm::ReceiveBuffer*, const std::string& c, const base_command_t* m) {
    base.push_back(*m);
    order.push_back(c);
  }
  void OnArm(const lcm::ReceiveBuffer*, const std::string& c, const vsgrasp_lcm::arm_command_t* m) {
    arm.push_back(*m);
    order.push_back(c);
  }
  void OnGripper(const lcm::ReceiveBuffer*, const std::string& c,
                 const vsgrasp_lcm::gripper_command_t* m) {
    gripper.push_back(*m);
    order.push_back(c);
  }
  void OnStatus(const lcm::ReceiveBuffer*, const std::string& c, const servo_status_t* m) {
    status.push_back(*m);
    order.push_back(c);
  }
  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string& c, const heartbeat_t* m) {
    heartbeats.push_back(*m);
    order.push_back(c);
    ++heartbeat_count;
  }
  void OnAck(const lcm::ReceiveBuffer*, const std::string& c,
             const vsgrasp_lcm::sim_clock_ack_t* m) {
    if (m->process != "CONTROLLER") return;
    acks.push_back(*m);
    order.push_back(c + " " + std::to_string(m->tick));
  }
  std::vector<base_command_t> base;
  std::vector<vsgrasp_lcm::arm_command_t> arm;
  std::vector<vsgrasp_lcm::gripper_command_t> gripper;
  std::vector<servo_status_t> status;
  std::vector<heartbeat_t> heartbeats;
  std::vector<vsgrasp_lcm::sim_clock_ack_t> acks;
  std::vector<std::string> order;
  std::atomic<int> heartbeat_count{0};
};

// The robot at rest at the origin: motors on, the arm homed at `arm_rad`
// (theta4..6), the gripper homed and open.
struct Robot {
  Eigen::Vector3d arm_rad = Eigen::Vector3d(0.9, 0.0, -0.85);
  double base_x_m = 0.0;
  std::int64_t seq = 0;

  void PublishBase(lcm::LCM* lcm, std::int64_t utime) const {
    vsgrasp_lcm::base_status_t b{};
    b.utime = utime;
    b.seq = seq;
    b.x_m = base_x_m;
    b.flags = vsgrasp_lcm::base_status_t::FLAG_MOTORS_ENABLED;
    b.battery_v = 24.0;
    lcm->publish(ch::kBaseStatus, &b);
  }
  void PublishArm(lcm::LCM* lcm, std::int64_t utime) const {
    vsgrasp_lcm::arm_status_t a{};
    a.utime = utime;
    a.seq = seq;
    a.num_modules = 3;
    a.modules.resize(3);
    for (int i = 0; i < 3; ++i) {
      a.modules[i].module_id = static_cast<int8_t>(2 + i);
      a.modules[i].position_rad = arm_rad[i];
      a.modules[i].state = vsgrasp_lcm::arm_module_status_t::STATE_HOME;
    }
    lcm->publish(ch::kArmStatus, &a);
  }
  void PublishGripper(lcm::LCM* lcm, std::int64_t utime) const {
    vsgrasp_lcm::gripper_status_t g{};
    g.utime = utime;
    g.seq = seq;
    g.width_m = 0.08;
    g.state = vsgrasp_lcm::arm_module_status_t::STATE_HOME;
    lcm->publish(ch::kGripperStatus, &g);
  }
  void PublishAll(lcm::LCM* lcm, std::int64_t utime) {
    PublishBase(lcm, utime);
    PublishArm(lcm, utime);
    PublishGripper(lcm, utime);
    ++seq;
  }
};

// "Nothing seen" in the frame captured at image_utime: a valid detections message.
void PublishDetections(lcm::LCM* lcm, std::int64_t image_utime, std::int64_t seq) {
  vsgrasp_lcm::mark_detections_t d{};
  d.utime = image_utime + 5000;
  d.image_utime = image_utime;
  d.image_seq = seq;
  d.width = 640;
  d.height = 480;
  d.receive_utime = image_utime + 1000;
  d.num_marks = 0;
  lcm->publish(ch::kMarkDetections, &d);
}

void PublishFetch(lcm::LCM* lcm, std::int64_t utime, std::int64_t task_id) {
  vsgrasp_lcm::task_request_t t{};
  t.utime = utime;
  t.task_id = task_id;
  t.action = vsgrasp_lcm::task_request_t::ACTION_FETCH;
  t.object_name = "Bx";
  t.object_serial = '1';
  lcm->publish(ch::kTaskRequest, &t);
}

// Plays vsgrasp-sim --fast --sync CONTROLLER with 1 ms ticks up to last_tick:
// on the controller's acknowledgement of tick N, inputs(N + 1) publishes what
// the simulator would before SIM_CLOCK N + 1 (state stamped at its time), then
// the tick follows. After the last tick's acknowledgement, done().
class SimDriver {
 public:
  SimDriver(lcm::LCM* lcm, std::int64_t last_tick, std::function<void(std::int64_t tick)> inputs,
            std::function<void()> done)
      : lcm_(lcm), last_tick_(last_tick), inputs_(std::move(inputs)), done_(std::move(done)) {
    lcm_->subscribe(ch::kSimClockAck, &SimDriver::OnAck, this);
  }
  void Start() { Tick(0); }

 private:
  void Tick(std::int64_t n) {
    if (inputs_) inputs_(n);
    vsgrasp_lcm::sim_clock_t c{};
    c.utime = n * 1000;
    c.tick = n;
    c.real_time_factor = 1.0;
    lcm_->publish(ch::kSimClock, &c);
  }
  void OnAck(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::sim_clock_ack_t* m) {
    if (m->process != "CONTROLLER") return;
    if (m->tick >= last_tick_) {
      if (!finished_) done_();
      finished_ = true;
      return;
    }
    Tick(m->tick + 1);
  }
  lcm::LCM* lcm_;
  std::int64_t last_tick_;
  std::function<void(std::int64_t)> inputs_;
  std::function<void()> done_;
  bool finished_ = false;
};

// What a lockstep run on the simulated clock published.
struct SimRun {
  std::unique_ptr<lcm::LCM> lcm = std::make_unique<lcm::LCM>("memq://");
  Recorder rec{lcm.get()};
  ControllerRunSummary summary;
};

ControllerProcessOptions SimOptions() {
  ControllerProcessOptions o;
  o.clock = ClockMode::kSim;
  o.servo.rate_hz = 100.0;
  return o;
}

// Runs the loop on this thread up to last_tick, with inputs(tick) published
// before each tick; a watchdog ends a run that stalls (a failure, not a hang).
void RunLockstep(SimRun* run, const ControllerProcessOptions& options, std::int64_t last_tick,
                 std::function<void(std::int64_t)> inputs) {
  ControllerProcess process(options, run->lcm.get());
  SimDriver driver(run->lcm.get(), last_tick, std::move(inputs), [&process] { process.Stop(); });
  driver.Start();
  // The final zero command and heartbeat, published after the loop ended,
  // are handled before this returns.
  const auto watched = test::RunWithWatchdog(&process, run->lcm.get(), std::chrono::seconds(60));
  run->summary = watched.summary;
  EXPECT_FALSE(watched.timed_out) << "the lockstep stalled";
}

TEST(ControllerProcessSimClock, OneCyclePerPeriodEveryTickAcknowledgedAfterItsCommands) {
  SimRun run;
  Robot robot;
  lcm::LCM* lcm = run.lcm.get();
  RunLockstep(&run, SimOptions(), 300, [&](std::int64_t tick) {
    if (tick % 10 == 0) robot.PublishAll(lcm, tick * 1000);
  });
  const Recorder& r = run.rec;
  // Every tick 0..300 acknowledged once, in order.
  ASSERT_EQ(r.acks.size(), 301u);
  for (size_t i = 0; i < r.acks.size(); ++i) {
    EXPECT_EQ(r.acks[i].tick, static_cast<std::int64_t>(i));
    EXPECT_EQ(r.acks[i].utime, static_cast<std::int64_t>(i) * 1000);
  }
  // 100 Hz on 1 ms ticks: a cycle on ticks 0, 10, ..., 300, then the final zero command.
  EXPECT_EQ(run.summary.cycles, 31);
  EXPECT_FALSE(run.summary.lcm_failed);
  EXPECT_EQ(run.summary.exit_code, 0);
  EXPECT_EQ(run.summary.sender_policy, -1) << "no sender thread on the simulated clock";
  ASSERT_EQ(r.base.size(), 32u);
  ASSERT_EQ(r.arm.size(), 32u);
  ASSERT_EQ(r.status.size(), 31u);
  for (int k = 0; k < 31; ++k) {
    EXPECT_EQ(r.base[k].utime, k * 10000);
    EXPECT_EQ(r.base[k].seq, k);
    EXPECT_EQ(r.arm[k].utime, k * 10000);
    EXPECT_EQ(r.status[k].utime, k * 10000);
    EXPECT_EQ(r.status[k].cycles, k + 1);
    EXPECT_EQ(r.status[k].phase, servo_status_t::PHASE_IDLE);
    // Idle: zero velocity, every cycle (the drivers' watchdogs).
    EXPECT_EQ(r.base[k].mode, base_command_t::MODE_VELOCITY);
    EXPECT_EQ(r.base[k].v_m_s, 0.0);
    EXPECT_EQ(r.base[k].w_rad_s, 0.0);
    ASSERT_EQ(r.arm[k].num_modules, 3);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r.arm[k].modules[i].module_id, 2 + i);
      EXPECT_EQ(r.arm[k].modules[i].velocity_rad_s, 0.0);
    }
  }
  // The final zero command: base stopped, the modules at zero velocity.
  EXPECT_EQ(r.base.back().mode, base_command_t::MODE_STOP);
  EXPECT_EQ(r.base.back().seq, 31);
  for (const arm_module_command_t& m : r.arm.back().modules) {
    EXPECT_EQ(m.mode, arm_module_command_t::MODE_VELOCITY);
    EXPECT_EQ(m.velocity_rad_s, 0.0);
  }
  // A cycle's commands and status precede its tick's acknowledgement; ticks
  // without a cycle are acknowledged with nothing before them.
  for (size_t i = 0; i < r.order.size(); ++i) {
    if (r.order[i] != std::string(ch::kSimClockAck) + " 20") continue;
    ASSERT_GE(i, 3u);
    EXPECT_EQ(r.order[i - 3], ch::kBaseCommand);
    EXPECT_EQ(r.order[i - 2], ch::kArmCommand);
    EXPECT_EQ(r.order[i - 1], ch::kServoStatus);
    EXPECT_EQ(r.order[i + 1], std::string(ch::kSimClockAck) + " 21");
  }
  // Heartbeats at 5 Hz of simulated time, RUNNING, then one STOPPING at the end.
  ASSERT_EQ(r.heartbeats.size(), 3u);
  EXPECT_EQ(r.heartbeats[0].utime, 0);
  EXPECT_EQ(r.heartbeats[1].utime, 200000);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(r.heartbeats[i].state, heartbeat_t::STATE_RUNNING);
    EXPECT_EQ(r.heartbeats[i].process, "CONTROLLER");
    EXPECT_EQ(r.heartbeats[i].seq, i);
  }
  EXPECT_EQ(r.heartbeats[2].state, heartbeat_t::STATE_STOPPING);
  EXPECT_EQ(r.heartbeats[2].utime, 300000);
  EXPECT_EQ(r.heartbeats[2].errors, 0);
}

TEST(ControllerProcessSimClock, RunsAtTheRateItIsGiven) {
  SimRun run;
  Robot robot;
  ControllerProcessOptions o = SimOptions();
  o.servo.rate_hz = 50.0;
  RunLockstep(&run, o, 200, [&](std::int64_t tick) {
    if (tick % 10 == 0) robot.PublishAll(run.lcm.get(), tick * 1000);
  });
  EXPECT_EQ(run.summary.cycles, 11);  // ticks 0, 20, ..., 200
  ASSERT_EQ(run.rec.status.size(), 11u);
  for (size_t k = 0; k < run.rec.status.size(); ++k)
    EXPECT_EQ(run.rec.status[k].utime, static_cast<int64_t>(k) * 20000);
  EXPECT_EQ(run.rec.acks.size(), 201u);
}

// The detections a cycle takes in are those received before its tick, and its
// commands name that image (source_image_utime); SERVO_STATUS says when the
// controller first took it in.
TEST(ControllerProcessSimClock, DetectionsReceivedBeforeATickAreTakenInAtThatTick) {
  SimRun run;
  Robot robot;
  lcm::LCM* lcm = run.lcm.get();
  std::vector<std::int64_t>
      sent;  // image_utime of each detection, published before tick (image_utime / 1000 + 7)
  RunLockstep(&run, SimOptions(), 200, [&](std::int64_t tick) {
    if (tick % 10 == 0) robot.PublishAll(lcm, tick * 1000);
    if (tick % 33 == 7) {  // a 30 Hz camera's detections, 7 ms after capture
      const std::int64_t image = (tick - 7) * 1000 + 1;
      PublishDetections(lcm, image, static_cast<std::int64_t>(sent.size()));
      sent.push_back(image);
    }
  });
  const Recorder& r = run.rec;
  ASSERT_EQ(r.status.size(), 21u);
  for (size_t k = 0; k < r.status.size(); ++k) {
    const std::int64_t now = static_cast<std::int64_t>(k) * 10000;
    std::int64_t expected = 0;
    for (std::int64_t image : sent)
      if ((image - 1) / 1000 + 7 <= now / 1000) expected = image;
    EXPECT_EQ(r.base[k].source_image_utime, expected) << "cycle at " << now;
    EXPECT_EQ(r.arm[k].source_image_utime, expected) << "cycle at " << now;
    EXPECT_EQ(r.status[k].detection_image_utime, expected) << "cycle at " << now;
    if (expected > 0) {
      // First taken in by the first cycle at or after its arrival (tick / 10 rounded up).
      const std::int64_t arrival_ms = (expected - 1) / 1000 + 7;
      EXPECT_EQ(r.status[k].detection_consumed_utime, (arrival_ms + 9) / 10 * 10000)
          << "cycle at " << now;
    }
  }
}

// Malformed inputs are logged, counted in the heartbeat and the summary, and
// change nothing: the commands are those of the same run without them.
TEST(ControllerProcessSimClock, MalformedInputsAreCountedAndIgnored) {
  auto run_with = [](bool malformed, SimRun* run) {
    Robot robot;
    robot.arm_rad = SimOptions().servo.search_arm_rad;
    lcm::LCM* lcm = run->lcm.get();
    RunLockstep(run, SimOptions(), 500, [&, malformed](std::int64_t tick) {
      if (tick % 10 == 0) robot.PublishAll(lcm, tick * 1000);
      if (tick % 33 == 0) PublishDetections(lcm, tick * 1000, tick / 33);
      if (tick == 20) PublishFetch(lcm, tick * 1000, 7);
      if (!malformed || tick % 50 != 25) return;
      vsgrasp_lcm::base_status_t b{};  // non-finite odometry
      b.utime = tick * 1000;
      b.x_m = std::nan("");
      lcm->publish(ch::kBaseStatus, &b);
      vsgrasp_lcm::arm_status_t a{};  // a non-finite position
      a.utime = tick * 1000;
      a.num_modules = 1;
      a.modules.resize(1);
      a.modules[0].module_id = 2;
      a.modules[0].position_rad = INFINITY;
      lcm->publish(ch::kArmStatus, &a);
      vsgrasp_lcm::mark_detections_t d{};  // a mark with a non-finite centre
      d.image_utime = tick * 1000;
      d.num_marks = 1;
      d.marks.resize(1);
      d.marks[0].center_px[0] = std::nan("");
      lcm->publish(ch::kMarkDetections, &d);
    });
  };
  SimRun clean, dirty;
  run_with(false, &clean);
  run_with(true, &dirty);
  EXPECT_EQ(clean.summary.rejected, 0);
  EXPECT_EQ(dirty.summary.rejected, 30);  // 3 at ticks 25, 75, ..., 475
  ASSERT_FALSE(dirty.rec.heartbeats.empty());
  EXPECT_EQ(dirty.rec.heartbeats.back().errors, 30);
  // The heartbeat at 400 ms had seen those up to tick 375.
  ASSERT_GE(dirty.rec.heartbeats.size(), 3u);
  EXPECT_EQ(dirty.rec.heartbeats[2].utime, 400000);
  EXPECT_EQ(dirty.rec.heartbeats[2].errors, 24);

  ASSERT_EQ(clean.rec.base.size(), dirty.rec.base.size());
  ASSERT_EQ(clean.rec.arm.size(), dirty.rec.arm.size());
  bool moved = false;
  for (size_t k = 0; k < clean.rec.base.size(); ++k) {
    const base_command_t& a = clean.rec.base[k];
    const base_command_t& b = dirty.rec.base[k];
    EXPECT_EQ(a.mode, b.mode) << k;
    EXPECT_EQ(a.v_m_s, b.v_m_s) << k;
    EXPECT_EQ(a.w_rad_s, b.w_rad_s) << k;
    EXPECT_EQ(a.source_image_utime, b.source_image_utime) << k;
    moved |= a.w_rad_s != 0.0 || a.v_m_s != 0.0;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(clean.rec.arm[k].modules[i].mode, dirty.rec.arm[k].modules[i].mode) << k;
      EXPECT_EQ(clean.rec.arm[k].modules[i].velocity_rad_s,
                dirty.rec.arm[k].modules[i].velocity_rad_s)
          << k;
      EXPECT_EQ(clean.rec.arm[k].modules[i].position_rad, dirty.rec.arm[k].modules[i].position_rad)
          << k;
    }
  }
  EXPECT_TRUE(moved) << "the task never moved the base: the comparison shows nothing";
  for (size_t k = 0; k < clean.rec.status.size(); ++k) {
    EXPECT_EQ(clean.rec.status[k].phase, dirty.rec.status[k].phase) << k;
  }
  EXPECT_EQ(dirty.rec.status.back().phase, servo_status_t::PHASE_SEARCH);
}

// BASE_STATUS stops (the driver is gone): within max_base_status_age_s the robot is
// held (zero velocity everywhere), and stale_status_fail_s later the task
// fails with the reason, the base stopped and the modules halted.
TEST(ControllerProcessSimClock, AStaleStatusHoldsTheRobotThenFailsTheTask) {
  const ServoConfig config = SimOptions().servo;
  SimRun run;
  Robot robot;
  robot.arm_rad = config.search_arm_rad;  // at the search posture: SEARCH's survey turns the base
  lcm::LCM* lcm = run.lcm.get();
  constexpr std::int64_t kLastBaseTick = 1000;
  RunLockstep(&run, SimOptions(), 2500, [&](std::int64_t tick) {
    if (tick % 10 == 0) {
      if (tick <= kLastBaseTick) robot.PublishBase(lcm, tick * 1000);
      robot.PublishArm(lcm, tick * 1000);
      robot.PublishGripper(lcm, tick * 1000);
    }
    if (tick % 33 == 0) PublishDetections(lcm, tick * 1000, tick / 33);
    if (tick == 20) PublishFetch(lcm, tick * 1000, 7);
  });
  const Recorder& r = run.rec;
  ASSERT_EQ(r.status.size(), 251u);
  const std::int64_t last_base_utime = kLastBaseTick * 1000;
  const std::int64_t hold_from =
      last_base_utime + static_cast<std::int64_t>(config.max_base_status_age_s * 1e6);
  const std::int64_t fail_by =
      hold_from + static_cast<std::int64_t>(config.stale_status_fail_s * 1e6) + 20000;
  bool turned = false, held = false;
  std::int64_t failed_at = -1;
  for (size_t k = 0; k < r.status.size(); ++k) {
    const std::int64_t now = r.status[k].utime;
    const base_command_t& b = r.base[k];
    if (now <= last_base_utime) {
      EXPECT_EQ(r.status[k].phase,
                now < 20000 ? servo_status_t::PHASE_IDLE : servo_status_t::PHASE_SEARCH)
          << now;
      turned |= b.mode == base_command_t::MODE_VELOCITY && b.w_rad_s != 0.0;
    } else if (now > hold_from && r.status[k].phase != servo_status_t::PHASE_FAILED) {
      held = true;
      EXPECT_EQ(b.mode, base_command_t::MODE_VELOCITY) << now;
      EXPECT_EQ(b.v_m_s, 0.0) << now;
      EXPECT_EQ(b.w_rad_s, 0.0) << now;
      for (const arm_module_command_t& m : r.arm[k].modules) {
        EXPECT_EQ(m.mode, arm_module_command_t::MODE_VELOCITY) << now;
        EXPECT_EQ(m.velocity_rad_s, 0.0) << now;
      }
    }
    if (r.status[k].phase == servo_status_t::PHASE_FAILED) {
      if (failed_at < 0) failed_at = now;
      EXPECT_EQ(b.mode, base_command_t::MODE_STOP) << now;
      for (const arm_module_command_t& m : r.arm[k].modules)
        EXPECT_EQ(m.mode, arm_module_command_t::MODE_HALT) << now;
      EXPECT_NE(r.status[k].failure_reason.find("base status stale"), std::string::npos)
          << r.status[k].failure_reason;
      EXPECT_EQ(r.status[k].task_id, 7);
    }
  }
  EXPECT_TRUE(turned) << "SEARCH never turned the base while the status was fresh";
  EXPECT_TRUE(held);
  ASSERT_GT(failed_at, 0) << "never failed";
  EXPECT_GT(failed_at,
            hold_from + static_cast<std::int64_t>(config.stale_status_fail_s * 1e6) - 20000);
  EXPECT_LE(failed_at, fail_by);
}

// --- The wall clock ---------------------------------------------------------

using Row = test::CycleLogRow;

// The loop on a thread of its own: Stop() from this one ends it, the final
// zero command follows, every message enqueued reaches the bus through the
// sender thread, and the cycles keep the deadline grid, one per period, a
// fresh detection running its period's cycle early.
TEST(ControllerProcessWallClock, RunsOnTheGridUntilStoppedFromAnotherThread) {
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  Recorder rec(lcm.get());
  const std::string log_path =
      "/tmp/vsgrasp_controller_process_test_" + std::to_string(getpid()) + ".csv";
  std::remove(log_path.c_str());
  ControllerProcessOptions o;
  o.clock = ClockMode::kWall;
  o.cycle_log = log_path;
  ControllerProcess process(o, lcm.get());
  ControllerRunSummary summary;
  std::atomic<bool> done{false};
  std::thread loop([&] {
    summary = process.Run();
    done = true;
  });
  Robot robot;
  std::int64_t sent_detections = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(1200)) {
    const std::int64_t now = std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
    robot.PublishAll(lcm.get(), now);
    PublishDetections(lcm.get(), now - 8000, sent_detections++);
    std::this_thread::sleep_for(std::chrono::milliseconds(33));
  }
  process.Stop();
  for (int i = 0; i < 200 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(done) << "Stop() did not end the loop within 10 s";
  loop.join();
  while (lcm->handleTimeout(0) > 0) {
  }

  EXPECT_EQ(summary.exit_code, 0);
  EXPECT_FALSE(summary.lcm_failed);
  EXPECT_EQ(summary.rejected, 0);
  ASSERT_GE(summary.cycles, 10) << "a loaded machine still runs ten 10 ms cycles in 1.2 s";
  // The sender published everything enqueued; memq delivers every message.
  const std::int64_t received =
      static_cast<std::int64_t>(rec.base.size() + rec.arm.size() + rec.gripper.size() +
                                rec.status.size() + rec.heartbeats.size());
  EXPECT_EQ(summary.sender.published, received);
  EXPECT_EQ(summary.sender.failed, 0);
  EXPECT_EQ(summary.sender.published + summary.sender.superseded, summary.sender.enqueued);
  EXPECT_EQ(summary.sender_policy, SCHED_OTHER);  // rt_priority 0: like the caller
  // One command per cycle plus the final zero command (unless a starved sender
  // let newer ones supersede older: then fewer, never more).
  EXPECT_LE(static_cast<std::int64_t>(rec.base.size()), summary.cycles + 1);
  if (summary.sender.superseded == 0) {
    EXPECT_EQ(static_cast<std::int64_t>(rec.base.size()), summary.cycles + 1);
    EXPECT_EQ(static_cast<std::int64_t>(rec.status.size()), summary.cycles);
  }
  for (size_t k = 1; k < rec.base.size(); ++k) EXPECT_GT(rec.base[k].seq, rec.base[k - 1].seq);
  for (size_t k = 1; k < rec.status.size(); ++k)
    EXPECT_GT(rec.status[k].cycles, rec.status[k - 1].cycles);
  ASSERT_FALSE(rec.base.empty());
  EXPECT_EQ(rec.base.back().mode, base_command_t::MODE_STOP);
  ASSERT_FALSE(rec.heartbeats.empty());
  EXPECT_EQ(rec.heartbeats.back().state, heartbeat_t::STATE_STOPPING);
  EXPECT_TRUE(rec.acks.empty()) << "the wall clock acknowledges nothing";
  // Detections were taken in: the newest status names one of them.
  EXPECT_GT(rec.status.back().detection_image_utime, 0);

  const test::CycleLogFile log = test::ReadCycleLog(log_path);
  const std::int64_t T = log.period_us;
  const std::vector<Row>& rows = log.rows;
  std::remove(log_path.c_str());
  EXPECT_EQ(T, 10000);
  ASSERT_EQ(static_cast<std::int64_t>(rows.size()), summary.cycles);
  const std::int64_t d0 = rows.front().deadline - rows.front().period * T;
  int detection_cycles = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    EXPECT_EQ(r.deadline, d0 + r.period * T) << "cycle " << i << " off the grid";
    if (i > 0) {
      EXPECT_GT(r.period, rows[i - 1].period) << "two cycles in period " << r.period;
    }
    if (r.detection) {
      ++detection_cycles;
      EXPECT_GE(r.scheduled, r.deadline - T) << i;
      EXPECT_LT(r.scheduled, r.deadline) << i;
      EXPECT_GE(r.start, r.deadline - T) << "cycle " << i << " ran before its period began";
    } else {
      EXPECT_EQ(r.scheduled, r.deadline) << i;
      EXPECT_GE(r.start, r.deadline) << "cycle " << i << " ran before its deadline";
    }
    EXPECT_GE(r.end, r.start);
  }
  EXPECT_EQ(detection_cycles, summary.detection_cycles);
  EXPECT_GE(detection_cycles, 1) << "no detection ran its period's cycle";
  EXPECT_LE(detection_cycles, sent_detections);
}

TEST(ControllerProcessWallClock, WithoutWakeOnDetectionEveryCycleRunsAtItsDeadline) {
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  Recorder rec(lcm.get());
  const std::string log_path =
      "/tmp/vsgrasp_controller_process_nowake_" + std::to_string(getpid()) + ".csv";
  ControllerProcessOptions o;
  o.wake_on_detection = false;
  o.cycle_log = log_path;
  ControllerProcess process(o, lcm.get());
  ControllerRunSummary summary;
  std::thread loop([&] { summary = process.Run(); });
  for (int k = 0; k < 20; ++k) {
    const std::int64_t now = std::chrono::duration_cast<std::chrono::microseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
    PublishDetections(lcm.get(), now, k);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  process.Stop();
  loop.join();
  const std::vector<Row> rows = test::ReadCycleLog(log_path).rows;
  std::remove(log_path.c_str());
  ASSERT_GE(rows.size(), 5u);
  for (const Row& r : rows) {
    EXPECT_FALSE(r.detection);
    EXPECT_GE(r.start, r.deadline);
  }
  EXPECT_EQ(summary.detection_cycles, 0);
}

// An unwritable --cycle-log is the exit code's 1 (the run itself completes).
TEST(ControllerProcessWallClock, AnUnwritableCycleLogGivesExitCodeOne) {
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  ControllerProcessOptions o;
  o.cycle_log = "/nonexistent-folder/cycles.csv";
  ControllerProcess process(o, lcm.get());
  process.Stop();  // before Run: no cycle, the final zero command only
  const ControllerRunSummary s = process.Run();
  EXPECT_EQ(s.cycles, 0);
  EXPECT_EQ(s.exit_code, 1);
}

// rt_priority P: the constructing thread at SCHED_FIFO P, the sender thread at
// P - 1 (below the cycle, above normal work). Constructed and run on a thread
// of its own so the test's threads keep their policy.
TEST(ControllerProcessWallClock, TheSenderRunsOnePriorityBelowTheCycle) {
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  ControllerRunSummary summary;
  runtime::RealtimeStatus rt;
  int loop_policy = -1;
  std::thread t([&] {
    ControllerProcessOptions o;
    o.rt_priority = 3;
    ControllerProcess process(o, lcm.get());
    rt = process.realtime();
    sched_param sp{};
    pthread_getschedparam(pthread_self(), &loop_policy, &sp);
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      process.Stop();
    });
    summary = process.Run();
    stopper.join();
  });
  t.join();
  munlockall();
  int policy = -1;
  sched_param sp{};
  pthread_getschedparam(pthread_self(), &policy, &sp);
  EXPECT_EQ(policy, SCHED_OTHER) << "only the constructing thread is raised";
  if (rt.sched_errno != 0) {
    EXPECT_EQ(loop_policy, SCHED_OTHER);
    EXPECT_EQ(summary.sender_policy, SCHED_OTHER);
    ASSERT_FALSE(rt.warnings.empty());
    EXPECT_NE(rt.warnings.back().find("SCHED_FIFO not allowed"), std::string::npos);
    GTEST_SKIP() << "SCHED_FIFO not permitted: checked the refusal only";
  }
  EXPECT_EQ(rt.threads_raised, 1);
  EXPECT_EQ(loop_policy, SCHED_FIFO);
  EXPECT_EQ(summary.sender_policy, SCHED_FIFO);
  EXPECT_EQ(summary.sender_priority, 2);
}

}  // namespace
}  // namespace vsgrasp
