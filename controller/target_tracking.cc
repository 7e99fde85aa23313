#include "controller/target_tracking.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/math/rotation.h"

namespace vsgrasp {

void ViewingRay(const ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark,
                Eigen::Vector3d* origin_cm, Eigen::Vector3d* dir) {
  const Transform odom_T_cam = ctx.OdomTBase() * ctx.BaseTCam(ArmJoints(in));
  *origin_cm = odom_T_cam.translation();
  *dir = (odom_T_cam.linear() *
          Eigen::Vector3d(mark.center_normalized.x(), mark.center_normalized.y(), 1.0))
             .normalized();
}

double ViewingRayMissCm(const ControllerContext& ctx, const ControllerInputs& in,
                        const MarkInput& mark, const Eigen::Vector3d& odom_p_cm) {
  Eigen::Vector3d origin, dir;
  ViewingRay(ctx, in, mark, &origin, &dir);
  return RayMissCm(origin, dir, odom_p_cm);
}

bool IsRejected(const ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark) {
  Eigen::Vector3d origin, dir;
  ViewingRay(ctx, in, mark, &origin, &dir);
  return ctx.search.memory.IsRejected(origin, dir, ctx.config.reject_radius_cm);
}

void Reject(ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark) {
  if (IsRejected(ctx, in, mark)) return;
  const ServoConfig& config = ctx.config;
  // A decoded mark at its printed diameter (the canonical payload's default
  // when it has none); an undecoded ring (blocked on the way) at the assumed
  // one, its depth far less certain.
  const bool decoded = mark.payload.valid;
  const double diameter = !decoded                         ? config.undecoded_diameter_mm
                          : mark.payload.diameter_mm > 0.0 ? mark.payload.diameter_mm
                                                           : config.grasp.default_diameter_mm;
  const Transform odom_T_cam = ctx.OdomTBase() * ctx.BaseTCam(ArmJoints(in));
  const Transform base_T_mark =
      EstimateBaseTMark(mark, ctx.BaseTCam(ArmJoints(in)), diameter, config.camera);
  ctx.search.memory.Reject(ctx.OdomTBase() * base_T_mark.translation(), config.reject_radius_cm,
                           odom_T_cam.translation(),
                           decoded ? kDecodedDepthTolerance : kUndecodedDepthTolerance);
}

void RememberCandidate(ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark) {
  const ServoConfig& config = ctx.config;
  const Transform base_T_cam = ctx.BaseTCam(ArmJoints(in));
  const Transform base_T_mark =
      EstimateBaseTMark(mark, base_T_cam, config.undecoded_diameter_mm, config.camera);
  const Transform odom_T_base = ctx.OdomTBase();
  ctx.search.memory.Remember(odom_T_base * base_T_mark.translation(),
                             (odom_T_base * base_T_cam.translation()).head<2>(), mark.m00_px,
                             mark.axis_ratio < std::cos(config.oblique_candidate_rad));
}

void SetSearchTurn(ControllerContext& ctx, bool after_rejection) {
  SearchContext& search = ctx.search;
  const PlanarPose& pose = ctx.base_pose();
  // After a rejection, turn the shorter way toward the aim, else the nearest
  // remembered candidate ring; after a loss, toward the side of the image
  // where the mark was last seen (image x is the base's right in the search
  // posture: a ring left of centre is to the left).
  const Eigen::Vector2d here(pose.x_cm, pose.y_cm);
  auto relative_bearing = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d v = p.head<2>() - here;
    return WrapAngle(std::atan2(v.y(), v.x()) - pose.yaw_rad);
  };
  if (!after_rejection) {
    search.turn_sign = ctx.mark.last_center.x() <= 0.0 ? 1.0 : -1.0;
    return;
  }
  double nearest = 1e300;
  for (int i = -1; i < search.memory.num_candidates(); ++i) {
    if (i < 0 && !search.have_aim) continue;
    const double rel =
        relative_bearing(i < 0 ? search.aim_odom_cm : search.memory.candidate(i).odom_p_cm);
    if (std::abs(rel) < nearest) {
      nearest = std::abs(rel);
      search.turn_sign = rel >= 0.0 ? 1.0 : -1.0;
    }
    if (i < 0) return;  // the aim decides
  }
}

void AimNext(ControllerContext& ctx) {
  SearchContext& search = ctx.search;
  search.have_aim = false;
  search.aim_index = -1;
  if (ctx.mark.have_target_position && !search.target_aim_tried) {
    search.have_aim = true;
    search.aim_odom_cm = ctx.mark.target_odom_cm;
    return;
  }
  if (ctx.mark.identified) return;  // only the target counts now
  const int i = search.memory.Best();
  if (i >= 0) {
    search.have_aim = true;
    search.aim_index = i;
    search.aim_odom_cm = search.memory.candidate(i).odom_p_cm;
  }
}

bool MatchesAim(const ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark) {
  Eigen::Vector3d origin, dir;
  ViewingRay(ctx, in, mark, &origin, &dir);
  const Eigen::Vector3d& aim = ctx.search.aim_odom_cm;
  // The aim's depth is known to ~25 % (SearchMemory::Remember), so seen from
  // elsewhere its ray misses by up to that much of the range times the angle
  // between the views; from its vantage point the rays coincide.
  const double range_cm = (aim - origin).head<2>().norm();
  return RayMissCm(origin, dir, aim) < std::max(ctx.config.reject_radius_cm, 0.2 * range_cm);
}

int FindTarget(ControllerContext& ctx, const ControllerInputs& in, bool* identified_now) {
  const ServoConfig& config = ctx.config;
  TrackedMark& tracked = ctx.mark;
  *identified_now = false;
  tracked.tracked_rejected = false;
  const DetectionsInput& d = in.detections;
  int best = -1;
  double best_score = 1e300;
  // The nearest decoded mark of another object to the tracked position: if
  // it is nearer than every undecoded ring, the tracked ring just decoded.
  double nearest_other = 1e300;
  for (int i = 0; i < d.num_marks && i < kMaxMarks; ++i) {
    const MarkInput& m = d.marks[i];
    if (!(m.m00_px > 0.0) || !m.center_normalized.allFinite()) continue;
    if (ctx.MatchesTask(m.payload)) {
      *identified_now = true;
      // Where the target is (from its decoded size): SEARCH takes it up again
      // there after a loss even if its code no longer decodes from afar.
      const double diameter =
          m.payload.diameter_mm > 0.0 ? m.payload.diameter_mm : config.grasp.default_diameter_mm;
      tracked.target_odom_cm =
          ctx.OdomTBase() *
          EstimateBaseTMark(m, ctx.BaseTCam(ArmJoints(in)), diameter, config.camera).translation();
      tracked.have_target_position = true;
      ctx.search.target_aim_tried = ctx.search.target_aim_returned = false;
      return i;
    }
    if (m.payload.valid) {  // someone else's mark
      Reject(ctx, in, m);
      if (tracked.tracking)
        nearest_other = std::min(nearest_other, (m.center_normalized - tracked.last_center).norm());
      continue;
    }
    if (tracked.identified) {
      // Once identified, only the decoded mark counts, or (lost, not
      // tracking) an undecoded ring on a ray through where it was seen.
      if (!tracked.tracking && tracked.have_target_position) {
        const double miss = ViewingRayMissCm(ctx, in, m, tracked.target_odom_cm);
        if (miss < config.reject_radius_cm && miss < best_score) {
          best_score = miss;
          best = i;
        }
      }
      continue;
    }
    if (IsRejected(ctx, in, m)) continue;
    // Looking for a remembered ring (AimNext): only that one.
    if (!tracked.tracking && ctx.search.have_aim && !MatchesAim(ctx, in, m)) continue;
    // Not tracking: the largest ring, oblique ones (see oblique_candidate_rad)
    // only when there is nothing else.
    const bool oblique = m.axis_ratio < std::cos(config.oblique_candidate_rad);
    const double score = tracked.tracking ? (m.center_normalized - tracked.last_center).norm()
                                          : (oblique ? -1e-6 * m.m00_px : -m.m00_px);
    if (tracked.tracking && score > 0.15) continue;  // a different ring
    if (score < best_score) {
      best_score = score;
      best = i;
    }
  }
  if (!tracked.identified && tracked.tracking && nearest_other < 0.15 &&
      nearest_other < best_score) {
    tracked.tracked_rejected = true;
    best = -1;
  }
  if (!tracked.identified) {
    // Remember the other candidates, where SEARCH turns after a rejection.
    for (int i = 0; i < d.num_marks && i < kMaxMarks; ++i) {
      const MarkInput& m = d.marks[i];
      if (i == best || m.payload.valid || !(m.m00_px > 0.0) || !m.center_normalized.allFinite() ||
          IsRejected(ctx, in, m))
        continue;
      if (tracked.tracked_rejected && (m.center_normalized - tracked.last_center).norm() < 0.15)
        continue;
      RememberCandidate(ctx, in, m);
    }
  }
  // Once identified, keep following the undecoded ring at the tracked position:
  // codes drop out of single frames (blur, angle) while the ring stays.
  if (best < 0 && tracked.identified && tracked.tracking) {
    for (int i = 0; i < d.num_marks && i < kMaxMarks; ++i) {
      const MarkInput& m = d.marks[i];
      if (m.payload.valid || !(m.m00_px > 0.0)) continue;
      const double dist = (m.center_normalized - tracked.last_center).norm();
      if (dist < 0.08 && dist < best_score) {
        best_score = dist;
        best = i;
      }
    }
  }
  return best;
}

bool IdentifyTarget(ControllerContext& ctx, const ControllerInputs& in, const MarkInput& mark) {
  const ServoConfig& config = ctx.config;
  DesiredGrasp& desired = ctx.grasp.desired;
  const DesiredGraspStatus s0 = MakeDesiredGrasp(mark.payload, GraspStyle{}, config.ee_T_cam,
                                                 config.camera, config.grasp, &desired, ctx.reason);
  if (s0 != DesiredGraspStatus::kOk && s0 != DesiredGraspStatus::kNotViewable) {
    char why[kReasonCapacity];
    std::memcpy(why, ctx.reason, sizeof(why));
    ctx.Fail("object %c%c%c: %s", ctx.task.name[0], ctx.task.name[1], ctx.task.serial, why);
    return false;
  }
  const double diameter =
      mark.payload.diameter_mm > 0.0 ? mark.payload.diameter_mm : config.grasp.default_diameter_mm;
  const Eigen::Vector3d arm = ArmJoints(in);
  const Transform base_T_mark = EstimateBaseTMark(mark, ctx.BaseTCam(arm), diameter, config.camera);
  JointVector q_ref = ApproachJointVector(arm);
  const DesiredGraspStatus s =
      SelectGraspStyle(mark.payload, base_T_mark, config.ee_T_cam, config.camera, config.grasp,
                       ctx.ik_limits, q_ref, &desired, ctx.reason);
  if (s != DesiredGraspStatus::kOk) {
    char why[kReasonCapacity];
    std::memcpy(why, ctx.reason, sizeof(why));
    ctx.Fail("object %c%c%c: %s", ctx.task.name[0], ctx.task.name[1], ctx.task.serial, why);
    return false;
  }
  ctx.mark.identified = true;
  ctx.mark.payload = mark.payload;
  if (config.taught.enabled) {
    ctx.mark.desired_features = config.taught.features;
    ctx.mark.desired_depth_cm = config.taught.depth_cm;
  } else {
    ctx.mark.desired_features = desired.features;
    ctx.mark.desired_depth_cm = desired.depth_cm;
  }
  return true;
}

bool RingWhollyInView(const ServoConfig& config, const MarkInput& mark) {
  if (mark.flags & kMarkFlagBorderCut) return false;
  // The ring's outer radius from its area: m00 = pi (R^2 - (0.8 R)^2).
  const double r_px = std::sqrt(std::max(0.0, mark.m00_px) / (0.36 * M_PI));
  const double margin = config.look_border_margin * r_px;
  const CameraIntrinsics& K = config.camera;
  return mark.center_px.x() - margin >= 0.0 && mark.center_px.y() - margin >= 0.0 &&
         mark.center_px.x() + margin <= K.width - 1 && mark.center_px.y() + margin <= K.height - 1;
}

}  // namespace vsgrasp
