#pragma once

// `vsgrasp-task cancel`: cancel whatever task the controller is running. The
// controller takes a CANCEL only for its current task_id (or when it has no
// task), so the canceller first listens to SERVO_STATUS for the running
// task's id, sends CANCEL for it (three copies: one lost datagram must not
// leave the robot working), and waits for the controller to report IDLE.
//
// Ownership: borrows the lcm::LCM and subscribes to SERVO_STATUS for its
// lifetime.

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp::task {

struct CancelOutcome {
  enum class Kind {
    kCancelled,        // CANCEL sent and the controller reported IDLE
    kUnconfirmed,      // CANCEL sent, no IDLE seen within the wait
    kNothingToCancel,  // the controller reported no running task
    kNoController,     // no SERVO_STATUS within the wait
  };
  Kind kind = Kind::kNoController;
  std::int64_t task_id = 0;  // the task cancelled (0 if none)
  std::string final_phase;   // phase name of the last status ("" if none)

  /// 0 cancelled or nothing to cancel, 1 otherwise.
  int ExitCode() const;
  /// {"outcome": "cancelled"|"unconfirmed"|"nothing_to_cancel"|"no_controller",
  ///  "task_id": N, "final_phase": NAME or null}
  std::string Json() const;
};

class TaskCanceller {
 public:
  explicit TaskCanceller(lcm::LCM* lcm);
  ~TaskCanceller();
  TaskCanceller(const TaskCanceller&) = delete;
  TaskCanceller& operator=(const TaskCanceller&) = delete;

  /// Listens up to `wait_s` for a status, cancels, then waits up to `wait_s`
  /// more for IDLE.
  CancelOutcome Run(double wait_s);

 private:
  void OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                const vsgrasp_lcm::servo_status_t* status);

  lcm::LCM* lcm_;
  lcm::Subscription* subscription_ = nullptr;
  bool seen_ = false;
  vsgrasp_lcm::servo_status_t last_{};
};

}  // namespace vsgrasp::task
