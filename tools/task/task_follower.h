#pragma once

// vsgrasp-task's logic, in a class the tests run in process: send one FETCH on
// TASK_REQUEST, follow the controller's SERVO_STATUS until the task ends, and
// say how it ended as one JSON line.
//
//   - The FETCH goes out again every 0.5 s until a SERVO_STATUS carries its
//     task_id (the controller echoes it); never after, because each FETCH the
//     controller takes restarts the task.
//   - How the task ended is common/task's TaskProgress (the same as
//     vsgrasp-episode's judge): DONE is success, FAILED failure with the
//     controller's reason.
//   - Timeout (`timeout_s` of wall time since the FETCH) and a cancel request
//     (Ctrl-C) both send CANCEL for the task, so the robot never goes on with a
//     task nobody follows.
//
// Ownership: borrows the lcm::LCM (which outlives the follower) and subscribes
// to SERVO_STATUS on it for its lifetime.

#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "common/task/task_progress.h"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp::task {

/// What to fetch and where to deliver it (odometry frame, m and rad).
struct FetchRequest {
  std::string object_name;  // the payload's two letters, e.g. "Cu"
  char object_serial = '1';
  double deliver_x_m = 0, deliver_y_m = 0, deliver_yaw_rad = 0;
  double timeout_s = 600;
};

/// Parses NAME+SERIAL ("Cu1": two letters, then one of 1-9, A-Z, a-z, as the
/// mark's payload has them). Throws cli::CliError naming the problem.
void ParseObjectId(const std::string& text, FetchRequest* request);
/// Parses X,Y,YAW (three finite numbers, m, m, rad). Throws cli::CliError.
void ParseDeliverPose(const std::string& text, FetchRequest* request);

/// How a task ended, and the exit status vsgrasp-task returns for it.
struct TaskOutcome {
  enum class Kind { kSuccess, kFailure, kTimeout, kCancelled };
  Kind kind = Kind::kTimeout;
  std::int64_t task_id = 0;
  std::string object;          // "Cu"
  char serial = '1';           // '1'
  std::string failure_reason;  // "" on success
  double elapsed_s = 0;        // wall seconds from the first FETCH
  bool acknowledged = false;   // the controller echoed the task
  std::string final_phase;     // phase name of the last status ("" if none)

  /// 0 success, 1 failure, 4 timeout, 130 cancelled (as after Ctrl-C).
  int ExitCode() const;
  /// {"outcome": "success"|"failure"|"timeout"|"cancelled", "object": "Cu",
  ///  "serial": "1", "failure_reason": TEXT or null, "elapsed_s": s,
  ///  "final_phase": NAME or null, "task_id": N, "acknowledged": bool}
  std::string Json() const;
};
const char* ToString(TaskOutcome::Kind kind);

class TaskFollower {
 public:
  /// `task_id` > 0, unique among the controller's recent tasks.
  TaskFollower(lcm::LCM* lcm, FetchRequest request, std::int64_t task_id);
  ~TaskFollower();
  TaskFollower(const TaskFollower&) = delete;
  TaskFollower& operator=(const TaskFollower&) = delete;

  /// Sends the FETCH, then handles LCM (20 ms waits) until the task ends, the
  /// timeout passes or `cancel_requested()` turns true; returns the outcome.
  TaskOutcome Run(const std::function<bool()>& cancel_requested);

 private:
  void OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                const vsgrasp_lcm::servo_status_t* status);
  void PublishTask(std::int8_t action);

  lcm::LCM* lcm_;
  FetchRequest request_;
  std::int64_t task_id_;
  lcm::Subscription* subscription_ = nullptr;
  TaskProgress progress_;
  bool acknowledged_ = false;
};

/// A unique task id: milliseconds since the epoch (> 0).
std::int64_t NewTaskId();

}  // namespace vsgrasp::task
