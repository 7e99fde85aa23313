#include "tools/episode/episode_judge.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/math/rotation.h"
#include "common/runtime/pose.h"

namespace vsgrasp {

namespace {

double Yaw(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d x = T.linear().col(0);
  return std::atan2(x.y(), x.x());
}

}  // namespace

EpisodeJudge::EpisodeJudge(std::string object_id, double deliver_x_m, double deliver_y_m,
                           double deliver_yaw_rad, EpisodeCriteria criteria)
    : object_id_(std::move(object_id)),
      deliver_odom_(deliver_x_m, deliver_y_m, deliver_yaw_rad),
      criteria_(criteria) {}

void EpisodeJudge::TaskSent(int64_t utime) {
  if (task_utime_ < 0) task_utime_ = utime;
}

void EpisodeJudge::OnServoStatus(const vsgrasp_lcm::servo_status_t& status) {
  if (finished_ || task_utime_ < 0) return;
  const int phase = status.phase;
  if (phase < 0 || phase > 9) return;
  if (progress_.OnServoStatus(status)) controller_end_utime_ = now_utime_;
  if (status.has_goal) {
    have_goal_ = true;
    mark_T_cam_goal_ = runtime::TransformFromPose(status.mark_T_cam_goal, 1.0);
  }
  if (phase >= 5 && phase <= 8) grasp_started_ = true;
}

void EpisodeJudge::OnGroundTruth(const vsgrasp_lcm::ground_truth_t& gt) {
  if (finished_) return;
  now_utime_ = gt.utime;
  const Eigen::Isometry3d world_T_base = runtime::TransformFromPose(gt.world_T_base, 1.0);
  if (!have_origin_) {
    have_origin_ = true;
    world_T_odom_ = world_T_base;
  }
  const vsgrasp_lcm::object_state_t* object = nullptr;
  for (const auto& o : gt.objects) {
    if (o.id == object_id_) object = &o;
  }
  if (object == nullptr && task_utime_ >= 0 && !object_seen_) {
    // Asked for an object the scene does not have: say so now, with what it
    // has, rather than after the timeout.
    std::string ids;
    for (const auto& o : gt.objects) ids += (ids.empty() ? "" : ", ") + o.id;
    Finish("object " + object_id_ + " is not in the scene (it has " +
           (ids.empty() ? std::string("no objects") : ids) + ")");
    return;
  }
  if (object != nullptr && task_utime_ >= 0) {
    object_seen_ = true;
    // The camera error is judged when the grasp starts: where the camera is
    // then, against where the controller meant it to be.
    if (grasp_started_ && !cam_error_cm_ && have_goal_) {
      const Eigen::Isometry3d mark_T_cam =
          runtime::TransformFromPose(object->world_T_mark, 1.0).inverse() *
          runtime::TransformFromPose(gt.world_T_camera, 1.0);
      cam_error_cm_ = 100.0 * (mark_T_cam.translation() - mark_T_cam_goal_.translation()).norm();
      cam_error_deg_ =
          RotationAngleBetween(mark_T_cam.linear(), mark_T_cam_goal_.linear()) * 180.0 / M_PI;
    }
    const bool lifted_and_held = object->held && object->lift_m >= criteria_.min_lift_m;
    if (object->held && !grasped_) {
      grasped_ = true;
      first_held_utime_ = gt.utime;
    }
    if (lifted_and_held) {
      if (hold_start_utime_ < 0) hold_start_utime_ = gt.utime;
      if ((gt.utime - hold_start_utime_) * 1e-6 >= criteria_.min_hold_s) held_long_enough_ = true;
    } else {
      hold_start_utime_ = -1;
    }
    if (was_held_ && !object->held) {
      // Released: where does the base stand, in the odometry frame?
      const Eigen::Isometry3d odom_T_base = world_T_odom_.inverse() * world_T_base;
      const double dx = odom_T_base.translation().x() - deliver_odom_.x();
      const double dy = odom_T_base.translation().y() - deliver_odom_.y();
      const double dyaw = std::abs(WrapAngle(Yaw(odom_T_base) - deliver_odom_.z()));
      if (held_long_enough_ && std::hypot(dx, dy) <= criteria_.delivery_tolerance_m &&
          dyaw <= criteria_.delivery_tolerance_rad) {
        delivered_ = true;
      } else if (!delivered_ && !released_elsewhere_) {
        released_elsewhere_ = true;
        released_off_m_ = std::hypot(dx, dy);
        released_off_deg_ = dyaw * 180.0 / M_PI;
      }
    }
    was_held_ = object->held;
  }

  if (progress_.ended() && gt.utime - controller_end_utime_ >= 500000) {
    Finish(progress_.Reason());
  } else if (task_utime_ >= 0 && (gt.utime - task_utime_) * 1e-6 > criteria_.timeout_s) {
    Finish("timeout after " + std::to_string(static_cast<int>(criteria_.timeout_s)) +
           " s in phase " + ServoPhaseName(progress_.highest_phase()));
  }
}

void EpisodeJudge::Finish(const std::string& reason_if_failed) {
  finished_ = true;
  reason_ = reason_if_failed;
}

EpisodeResult EpisodeJudge::Result() const {
  EpisodeResult r;
  r.phase_reached = ServoPhaseName(progress_.highest_phase());
  r.time_s = task_utime_ >= 0 ? (now_utime_ - task_utime_) * 1e-6 : 0.0;
  r.grasped = grasped_;
  if (first_held_utime_ >= 0) r.time_to_grasp_s = (first_held_utime_ - task_utime_) * 1e-6;
  r.delivered = delivered_;
  r.final_cam_error_cm = cam_error_cm_;
  r.final_cam_error_deg = cam_error_deg_;
  r.success = delivered_ && held_long_enough_;
  if (!r.success) {
    if (!reason_.empty()) {
      r.reason = reason_;
    } else if (!object_seen_) {
      r.reason = "object " + object_id_ + " is not in the simulator's ground truth";
    } else if (!grasped_) {
      r.reason = "the object was never held";
    } else if (!held_long_enough_) {
      r.reason = "the object was not held lifted >= 5 cm for 2 s";
    } else if (released_elsewhere_) {
      char where[96];
      std::snprintf(where, sizeof where, " (base %.2f m and %.1f deg from it)", released_off_m_,
                    released_off_deg_);
      r.reason = "the object was released away from the delivery pose" + std::string(where);
    } else {
      r.reason = finished_ ? "the object was not delivered" : "episode not finished";
    }
  }
  return r;
}

std::string EpisodeResultJson(const EpisodeResult& r) {
  nlohmann::json j;
  j["success"] = r.success;
  j["phase_reached"] = r.phase_reached;
  j["time_s"] = r.time_s;
  j["grasped"] = r.grasped;
  j["delivered"] = r.delivered;
  j["final_cam_error"] = {
      {"cm", r.final_cam_error_cm ? nlohmann::json(*r.final_cam_error_cm) : nlohmann::json()},
      {"deg", r.final_cam_error_deg ? nlohmann::json(*r.final_cam_error_deg) : nlohmann::json()}};
  j["reason"] = r.reason ? nlohmann::json(*r.reason) : nlohmann::json();
  j["time_to_grasp_s"] = r.time_to_grasp_s ? nlohmann::json(*r.time_to_grasp_s) : nlohmann::json();
  return j.dump();
}

}  // namespace vsgrasp
