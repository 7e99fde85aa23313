#pragma once

// The vsgrasp-controller process loop: ServoController (servo_controller.h) at
// a fixed rate on the LCM protocol (lcmtypes/README.md), as a class so that tests
// run it in process on LCM's memq://; controller_main.cc only parses the command
// line into ControllerProcessOptions.
//
// Each cycle takes in the newest inputs (MARK_DETECTIONS, BASE_STATUS,
// ARM_STATUS, GRIPPER_STATUS, TASK_REQUEST, ESTOP, CAMERA_INFO), steps the
// controller with the cycle's time, and publishes BASE_COMMAND and ARM_COMMAND
// (every cycle, also when zero: the drivers' watchdogs expect them),
// GRIPPER_COMMAND (when the controller has one), SERVO_STATUS with the loop
// statistics, and HEARTBEAT_CONTROLLER at 5 Hz. Malformed inputs are logged
// (rate-limited), counted in the heartbeat's errors and ignored: the last good
// value stays. At the stop: a final zero command (base stopped, arm modules at
// zero velocity) and a STOPPING heartbeat, then the exit lines on stderr.
//
// The two clocks, each a loop of its own around the same cycle (how each
// waits, in detail: wall_clock_loop.h, sim_clock_loop.h; the cycle:
// process_cycle.h):
//
//  - The wall clock (ClockMode::kWall). The cycles sit on an absolute grid of
//    deadlines D_n = D_0 + n T (T = 1 / rate), and period n is [D_n - T, D_n):
//    at most one cycle per period. With wake_on_detection (the default)
//    messages are handled as they arrive during the wait for D_n (a poll() on
//    LCM's descriptor and a timerfd armed at D_n); a MARK_DETECTIONS fresher
//    than the last one a cycle took in (a later image_utime), handled before
//    D_n, runs period n's cycle at once, and the next wait is for D_{n+1} with
//    no cycle of period n+1 before D_n. Cycles are then 0 to 2 T apart, still
//    one per period, and a 30 Hz camera's detection does not wait up to a
//    period for the next cycle. Without it, every cycle runs at D_n. After a
//    stall the missed deadlines are skipped rather than run as a burst of late
//    cycles. The cycle's messages go through a runtime::PublishQueue to a
//    sender thread (process_publisher.h), one real-time priority below the
//    cycle, that makes the lcm_publish calls (on udpm a sendmsg that delivers
//    to every subscriber inside the call, most of a cycle's time otherwise); a
//    full ring blocks nothing and loses no channel's newest message
//    (publish_queue.h).
//  - The simulated clock (ClockMode::kSim; vsgrasp-sim --fast --sync
//    CONTROLLER). Messages are taken one at a time until a SIM_CLOCK tick, so
//    a cycle sees exactly what arrived before that tick (simulator/README.md,
//    "Reproducibility"); a cycle runs when the tick's time reaches its
//    deadline, and every tick is acknowledged on SIM_CLOCK_ACK as "CONTROLLER"
//    after the cycle's messages, published synchronously on the same
//    lcm::LCM so that they precede the ack: an episode is reproducible bit for
//    bit.
//
// Accounting (SERVO_STATUS, heartbeat, the exit lines, the cycle log). A
// cycle is scheduled for D_n (timer) or for the later of its detection's
// arrival (LCM's receive stamp) and its period's start D_n - T (detection);
// its wake-up lateness is its start minus that. Its compute time runs from its
// start to its last command enqueued (on the simulated clock: published): the
// drain, Step, the encoding and the enqueueing. An overrun is a cycle that
// finishes after the next deadline D_{n+1}; the exit line also counts early
// cycles that finish after their own D_n. With wake-up the messages are
// decoded as they arrive, during the wait: that is reported beside the compute
// time ("between cycles"), not in it. (process_cycle.cc measures;
// cycle_accounting.h keeps the exit lines' figures and the cycle log.)
//
// Allocation: Step allocates nothing and messages are encoded into
// preallocated slots or buffers; decoding received messages (lcm-gen's code)
// allocates, in the drain or, with wake-up, during the wait.

#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/math/kinematics.h"
#include "common/runtime/publish_queue.h"
#include "common/runtime/realtime.h"
#include "controller/desired_grasp.h"
#include "controller/servo_config.h"

namespace vsgrasp {

enum class ClockMode : std::int8_t {
  kWall,  ///< CLOCK_REALTIME, absolute deadlines
  kSim,   ///< SIM_CLOCK, acknowledged on SIM_CLOCK_ACK
};

/// The servo's settings as a whole (the search is the same in both, so the
/// two compare the servo, not the search).
struct ControllerProcessOptions {
  /// Every setting of the servo, the control rate (servo.rate_hz, 1 to 2000 Hz)
  /// included: the built-in defaults, a settings file read over them
  /// (servo_settings.h), then the command line's --camera, --handeye,
  /// --depth-guess-scale and --rate. CAMERA_INFO, when it arrives, replaces
  /// servo.camera.
  ServoConfig servo;
  ClockMode clock = ClockMode::kWall;
  /// Wall clock: a period's cycle runs as soon as a fresh MARK_DETECTIONS
  /// arrives in it (else at its deadline). No effect on the simulated clock.
  bool wake_on_detection = true;
  /// Wall clock: a CSV of the newest 65536 cycles' accounting (period,
  /// trigger, deadline, scheduled / start / end times, the detection taken in),
  /// written when Run returns. "": none. Not for the simulated clock.
  std::string cycle_log;
  /// SCHED_FIFO priority of the thread that constructs the process (and so of
  /// the threads it starts afterwards: LCM's receive thread, the sender at one
  /// less), with memory locked; 0: normal scheduling. vsgrasp-controller's
  /// default is 50.
  int rt_priority = 0;
};

/// What a run did.
struct ControllerRunSummary {
  /// 0; 1 when the cycle log could not be written. (An LCM failure ends the
  /// loop with the final zero command too; lcm_failed tells it.)
  int exit_code = 0;
  bool lcm_failed = false;
  std::int64_t cycles = 0;
  std::int64_t overruns = 0;
  std::int64_t detection_cycles = 0;  ///< wall clock: cycles a fresh detection ran early
  std::int64_t rejected = 0;          ///< malformed inputs ignored (the heartbeat's errors)
  /// Wall clock: the sender thread's figures and scheduling (policy -1: no sender).
  runtime::PublishQueue::Counters sender;
  int sender_policy = -1, sender_priority = -1;
};

class ControllerProcess {
 public:
  /// Takes the real-time scheduling (options.rt_priority) for the calling
  /// thread, printing a one-line warning for what is refused; starts the
  /// sender thread (wall clock) and subscribes to the inputs on `lcm`. Construct
  /// on the thread that will call Run, so that the cycle runs at that priority.
  /// `lcm` and `send_lcm` are borrowed and outlive the process. `send_lcm` is
  /// where the sender thread publishes on the wall clock: vsgrasp-controller
  /// gives it a publish-only lcm::LCM of its own; nullptr publishes on `lcm`
  /// (LCM's publish is thread-safe; tests on memq:// do so, to receive it).
  ControllerProcess(const ControllerProcessOptions& options, lcm::LCM* lcm,
                    lcm::LCM* send_lcm = nullptr);
  ~ControllerProcess();
  ControllerProcess(const ControllerProcess&) = delete;
  ControllerProcess& operator=(const ControllerProcess&) = delete;

  /// Runs the loop until Stop(), runtime::StopRequested() (SIGINT, SIGTERM) or
  /// an LCM failure, then sends the final zero command and prints the exit
  /// lines. Once.
  ControllerRunSummary Run();

  /// Ends Run from any thread (or a signal handler: one atomic store): on the
  /// wall clock within two periods, with no cycle after the one in progress
  /// (a wait it ends runs no cycle off the grid); on the simulated clock
  /// within 20 ms of wall time. The final zero command follows.
  void Stop();

  /// The real-time scheduling the constructor obtained.
  const runtime::RealtimeStatus& realtime() const;

  /// Every channel subscribed to on `lcm`: vsgrasp-controller asks the kernel
  /// to drop every other message (runtime::FilterUdpmReceive).
  static std::vector<std::string> SubscribedChannels();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
