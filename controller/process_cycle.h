#pragma once

// One cycle of the controller process, the same on both clocks (when it runs
// is the loops' business: wall_clock_loop.h, sim_clock_loop.h). It takes in
// the inputs (on the wall clock: drains LCM), steps the ServoController with
// the cycle's time, publishes BASE_COMMAND and ARM_COMMAND (every cycle, also
// when zero), GRIPPER_COMMAND (when the controller has one), SERVO_STATUS with
// the loop statistics and the heartbeat when due, and accounts for the cycle:
// LoopStats, CycleParts and the --cycle-log (controller_process.h,
// "Accounting"). Internal to the process (controller_process.cc).

#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "common/runtime/runtime.h"
#include "controller/controller_io.h"
#include "controller/cycle_accounting.h"
#include "controller/lcm_convert.h"
#include "controller/process_inputs.h"
#include "controller/process_publisher.h"
#include "controller/servo_config.h"
#include "controller/servo_controller.h"

namespace vsgrasp::controller_process {

/// Stop() (`stop`) or runtime::StopRequested() (SIGINT, SIGTERM).
bool StopRequested(const std::atomic<bool>& stop);

/// How a loop ended; the final zero command follows.
struct LoopEnd {
  bool lcm_failed = false;
  bool wake_on_detection = false;  ///< cycles could run on a detection (the exit line's figures)
};

/// When and why a cycle runs: what the loop that runs it knows.
struct CycleTiming {
  Trigger trigger = Trigger::kTimer;
  std::int64_t period = 0;     ///< n, the deadline D_0 + n T (for the cycle log)
  std::int64_t deadline = 0;   ///< D_n
  std::int64_t scheduled = 0;  ///< D_n (timer) or max(arrival, D_n - T) (detection)
  std::int64_t started = 0;    ///< when the wait ended; simulated clock: the tick's time
  double lateness_ms = 0.0;    ///< its wake-up lateness, started - scheduled
  double between_ms = 0.0;     ///< messages handled during the wait
};

/// The deadline after `deadline` on the grid of `period_us` or, when `now` is
/// more than a period past that one (a stall), the grid's first deadline after
/// `now`: the missed ones are skipped rather than run as a burst of late cycles.
std::int64_t NextDeadline(std::int64_t deadline, std::int64_t now, std::int64_t period_us);

class ProcessCycle {
 public:
  /// Steps a ServoController of its own, a copy of `config` (CAMERA_INFO
  /// updates the inputs' camera, not the copy). `cycle_log`: "" for none.
  /// The pointers are borrowed and outlive the cycle.
  ProcessCycle(const ServoConfig& config, std::int64_t period_us, const std::string& cycle_log,
               Inputs* inputs, Publisher* pub, runtime::Clock* clock,
               runtime::HeartbeatPublisher* heartbeat);

  /// Runs one cycle. `drain`: the lcm::LCM whose queued messages it takes in
  /// first (wall clock); nullptr when they are in already (simulated clock).
  /// False, with no cycle run: the drain failed.
  bool Run(const CycleTiming& t, lcm::LCM* drain);

  /// At the stop: a final zero command (base stopped, arm modules at zero
  /// velocity) and a STOPPING heartbeat, stamped `now_utime`.
  void PublishStop(std::int64_t now_utime);

  /// The image behind the detections the last cycle was given (0: none yet).
  std::int64_t traced_image_utime() const { return traced_image_utime_; }
  const controller_lcm::LoopStats& stats() const { return stats_; }
  const CycleParts& parts() const { return parts_; }
  /// Writes the --cycle-log, if any: false when it cannot be written.
  bool WriteLog() const { return log_.Write(period_us_); }

 private:
  // MonoMs() at the cycle's start and at the end of each of its parts.
  struct Times {
    double start, drained, stepped, end;
  };
  void PublishCommands(const ControllerOutputs& out, std::int64_t now_utime);
  void Account(const CycleTiming& t, const Times& ms, std::int64_t end_utime,
               const ControllerOutputs& out, std::int64_t now_utime);

  const std::int64_t period_us_;
  Inputs* inputs_;
  Publisher* pub_;
  runtime::Clock* clock_;
  runtime::HeartbeatPublisher* heartbeat_;
  ServoController controller_;
  controller_lcm::LoopStats stats_;
  CycleParts parts_;
  CycleLog log_;
  std::int64_t seq_ = 0, gripper_seq_ = 0;
  // Tracing (lcmtypes/README.md): the image behind the detections the last
  // cycle was given, and the cycle that first took them in (0: no image yet).
  std::int64_t traced_image_utime_ = 0, traced_consumed_utime_ = 0;
  vsgrasp_lcm::base_command_t base_msg_{};
  vsgrasp_lcm::arm_command_t arm_msg_{};
  vsgrasp_lcm::gripper_command_t gripper_msg_{};
  vsgrasp_lcm::servo_status_t status_msg_{};
};

}  // namespace vsgrasp::controller_process
