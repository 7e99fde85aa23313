#pragma once

// Judges one fetch-and-deliver episode from the simulator's ground truth and
// the controller's status, as vsgrasp-episode reports it:
//
//   success   the object was lifted at least 5 cm, held for 2 s, and released
//             while the base stood at the delivery pose (within tolerance),
//             all seen on SIM_GROUND_TRUTH; the controller's word is not enough
//   grasped   the object was held at some time
//   delivered released at the delivery pose after being held
//   final_cam_error  true camera pose against the controller's goal
//             (servo_status_t.mark_T_cam_goal) when the grasp starts
//
// Pure logic fed with decoded messages, so tests drive it without LCM.

#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "common/task/task_progress.h"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp {

struct EpisodeCriteria {
  double min_lift_m = 0.05;
  double min_hold_s = 2.0;
  double delivery_tolerance_m = 0.15;    // base position at release
  double delivery_tolerance_rad = 0.35;  // base heading at release
  double timeout_s = 240.0;              // simulated seconds after the task
};

struct EpisodeResult {
  bool success = false;
  std::string phase_reached = "IDLE";
  double time_s = 0;
  bool grasped = false;
  bool delivered = false;
  std::optional<double> final_cam_error_cm;
  std::optional<double> final_cam_error_deg;
  std::optional<std::string> reason;  // why it failed; nullopt on success
  /// Sim seconds from the task to the first ground truth with the object held
  /// (an extra key, "time_to_grasp_s"); nullopt when it never was.
  std::optional<double> time_to_grasp_s;
};

class EpisodeJudge {
 public:
  /// `object_id`: payload name + serial ("Cu1"); the delivery pose is in the
  /// odometry frame, which is the base's pose at the first ground truth.
  EpisodeJudge(std::string object_id, double deliver_x_m, double deliver_y_m,
               double deliver_yaw_rad, EpisodeCriteria criteria = {});

  /// The task went out at this simulated time (us).
  void TaskSent(int64_t utime);
  void OnGroundTruth(const vsgrasp_lcm::ground_truth_t& gt);
  void OnServoStatus(const vsgrasp_lcm::servo_status_t& status);

  /// True once the episode is decided: the controller reached DONE or FAILED
  /// (and 0.5 s more of ground truth came in), or the timeout passed.
  bool Finished() const { return finished_; }
  /// The verdict so far (final once Finished()).
  EpisodeResult Result() const;

 private:
  void Finish(const std::string& reason_if_failed);

  std::string object_id_;
  Eigen::Vector3d deliver_odom_;  // x, y, yaw
  EpisodeCriteria criteria_;

  bool have_origin_ = false;
  Eigen::Isometry3d world_T_odom_ = Eigen::Isometry3d::Identity();
  int64_t task_utime_ = -1;
  int64_t now_utime_ = 0;

  TaskProgress progress_;  // the controller's word on the task (common/task)
  int64_t controller_end_utime_ = 0;
  bool have_goal_ = false;
  Eigen::Isometry3d mark_T_cam_goal_ = Eigen::Isometry3d::Identity();
  bool grasp_started_ = false;

  bool object_seen_ = false;
  bool grasped_ = false;
  int64_t first_held_utime_ = -1;
  int64_t hold_start_utime_ = -1;  // start of the current lifted-and-held spell
  bool held_long_enough_ = false;
  bool was_held_ = false;
  bool delivered_ = false;
  bool released_elsewhere_ = false;
  double released_off_m_ = 0, released_off_deg_ = 0;  // first release away: how far
  std::optional<double> cam_error_cm_, cam_error_deg_;

  bool finished_ = false;
  std::string reason_;
};

/// The JSON line vsgrasp-episode prints: the seven keys exactly as documented
/// (tools/episode/episode_main.cc), plus "time_to_grasp_s" (number or null).
std::string EpisodeResultJson(const EpisodeResult& result);

}  // namespace vsgrasp
