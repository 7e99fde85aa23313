#include "controller/grasp_planning.h"

#include <cstdio>
#include <cstring>

#include "common/math/homography.h"
#include "common/math/rotation.h"

namespace vsgrasp {

void SetBaseGoalFromIk(ControllerContext& ctx, double theta1_rad, double d2_cm, double theta3_rad,
                       RouteChoice route) {
  const ServoConfig& config = ctx.config;
  ctx.base_goal.SetFromIk(ctx.base_pose(), BaseMove{theta1_rad, d2_cm, theta3_rad},
                          config.move_may_reverse,
                          route == RouteChoice::kDirect ? 0.0 : config.move_via_back_cm,
                          route == RouteChoice::kPreferred ? -config.move_via_recovery_extra_rad
                                                           : config.move_via_min_saving_rad);
}

bool PlanMotionTo(ControllerContext& ctx, const ControllerInputs& in,
                  const Transform& odom_T_ee_goal, const char* what, RouteChoice route) {
  const Transform base_T_ee = ctx.OdomTBase().inverse() * odom_T_ee_goal;
  const JointVector q_from = ApproachJointVector(ArmJoints(in));
  const IkSolutions ik = InverseKinematics(base_T_ee, ctx.ik_limits, q_from);
  const int best = SelectSolution(ik, q_from);
  if (best < 0) {
    std::snprintf(ctx.reason, sizeof(ctx.reason),
                  "%s unreachable: IK %s, %d of %d solutions in limits", what, ToString(ik.status),
                  ik.NumWithinLimits(), ik.count);
    return false;
  }
  const JointVector& q = ik.solutions[best].q;
  SetBaseGoalFromIk(ctx, q[0], q[1], q[2], route);
  ctx.arm_target_rad = q.tail<3>();
  return true;
}

// After the base has moved, a plane measured earlier has to be carried into
// the camera frame on odometry, and each turn's slip tilts it; the plane from
// the view itself has no odometry in it.
bool PlaneFromSnapshot(ControllerContext& ctx, const Snapshot& snap, Plane* plane_in_cam) {
  std::array<Eigen::Vector2d, kMaxMarkPoints>& mark_cm = ctx.scratch.mark_cm;
  std::array<Eigen::Vector2d, kMaxMarkPoints>& image_normalized = ctx.scratch.image_normalized;
  int n = 0;
  for (int k = 0; k < snap.count; ++k) {
    if (snap.mark_mm[k].squaredNorm() == 0.0) continue;  // no place on the print
    mark_cm[n] = snap.mark_mm[k] / 10.0;
    image_normalized[n] = snap.normalized[k];
    ++n;
  }
  if (n < ctx.config.min_points) return false;
  const Eigen::Map<const Eigen::Matrix2Xd> from(mark_cm[0].data(), 2, n);
  const Eigen::Map<const Eigen::Matrix2Xd> to(image_normalized[0].data(), 2, n);
  const HomographyEstimate h = HomographyDlt(from, to);
  if (h.status != HomographyStatus::kOk) return false;
  const PlaneFromViewEstimate p = PlaneFromMetricHomography(h.H);
  if (p.status != HomographyStatus::kOk) return false;
  *plane_in_cam = p.plane_in_cam;
  return true;
}

bool ComputeDesiredPose(ControllerContext& ctx, const Snapshot& snap, const Plane& plane_in_cam,
                        const DesiredGrasp& grasp, Transform* cam_star_T_cam) {
  const TaughtImage& taught = ctx.config.taught;
  Correspondences& c = ctx.scratch.correspondences;
  c.Clear();
  for (int k = 0; k < snap.count; ++k) {
    if (taught.enabled) {
      for (int t = 0; t < taught.count; ++t) {
        if (taught.ids[t] == snap.ids[k]) {
          c.Add(snap.normalized[k], taught.normalized[t]);
          break;
        }
      }
    } else if (snap.mark_mm[k].squaredNorm() > 0.0) {
      c.Add(snap.normalized[k], grasp.DesiredPoint(snap.mark_mm[k]));
    }
  }
  const LookStatus s = ctx.solver->EstimatePose(c, plane_in_cam, cam_star_T_cam);
  if (s != LookStatus::kOk) {
    std::snprintf(ctx.reason, sizeof(ctx.reason), "look-and-move step 2: %s (%d points)",
                  ToString(s), c.count);
    return false;
  }
  return true;
}

bool PlanFromView(ControllerContext& ctx, const ControllerInputs& in, const Snapshot& view,
                  const Plane& plane_in_view) {
  const Transform& ee_T_cam = ctx.config.ee_T_cam;
  GraspPlan& plan = ctx.grasp;
  const Transform odom_T_ee_view =
      view.odom_T_base * ForwardKinematics(ApproachJointVector(view.arm_rad));
  Transform cam_star_T_view;
  if (!ComputeDesiredPose(ctx, view, plane_in_view, plan.desired, &cam_star_T_view)) return false;
  plan.cam_error_cm = cam_star_T_view.translation().norm();
  plan.cam_error_rad = RotationAngleBetween(Eigen::Matrix3d::Identity(), cam_star_T_view.linear());
  // 0T_E* = 0T_E' ET_c (c*T_c')^-1 (ET_c)^-1 (docs/method.md §4.2), in the odometry frame;
  // the mark's pose follows from the pre-grasp's place in the mark frame.
  const Transform odom_T_mark_measured =
      BaseTEeStarFromCameraPose(odom_T_ee_view, ee_T_cam, cam_star_T_view) *
      plan.desired.mark_T_ee_pregrasp.inverse();
  // The object model's face is vertical (desired_grasp.h): keep the measured
  // centre and facing, drop the measured tilt and roll, which are noise of a
  // few cm-wide mark seen from 20-30 cm (~1-2 deg) and would each cost the
  // straight insertion ~0.17 rad of base heading per degree.
  Transform odom_T_mark = odom_T_mark_measured;
  {
    Eigen::Vector3d z_m = odom_T_mark_measured.linear().col(2);
    z_m.z() = 0.0;
    if (z_m.norm() > 0.5) {
      z_m.normalize();
      const Eigen::Vector3d y_m(0.0, 0.0, -1.0);
      odom_T_mark.linear().col(0) = y_m.cross(z_m);
      odom_T_mark.linear().col(1) = y_m;
      odom_T_mark.linear().col(2) = z_m;
    }
  }
  return PlanForMark(ctx, in, odom_T_mark, odom_T_ee_view * ee_T_cam);
}

// The first style choice, in IdentifyTarget, rested on a rough one-image
// estimate of the mark's pose; this one on the measured pose.
bool PlanForMark(ControllerContext& ctx, const ControllerInputs& in, const Transform& odom_T_mark,
                 const Transform& odom_T_cam_now) {
  const ServoConfig& config = ctx.config;
  GraspPlan& plan = ctx.grasp;
  DesiredGrasp reselected = plan.desired;
  JointVector q_reselected = JointVector::Zero();
  bool have_reselected = false;
  if (!config.taught.enabled) {  // a taught image fixes c*
    have_reselected = SelectGraspStyle(ctx.mark.payload, ctx.OdomTBase().inverse() * odom_T_mark,
                                       config.ee_T_cam, config.camera, config.grasp, ctx.ik_limits,
                                       ApproachJointVector(ArmJoints(in)), &reselected, nullptr,
                                       &q_reselected) == DesiredGraspStatus::kOk;
  }
  const GraspStyle chosen = have_reselected ? reselected.style : plan.desired.style;
  char first_reason[kReasonCapacity] = {};
  for (int k = -1; k < static_cast<int>(config.grasp.candidate_styles.size()); ++k) {
    const GraspStyle style = k < 0 ? chosen : config.grasp.candidate_styles[k];
    if (k >= 0 && style.pitch_rad == chosen.pitch_rad &&
        style.x_e_along_mark_x == chosen.x_e_along_mark_x && style.roll_rad == chosen.roll_rad)
      continue;
    DesiredGrasp g = k < 0 ? (have_reselected ? reselected : plan.desired) : plan.desired;
    if (k >= 0) {
      if (config.taught.enabled) break;
      if (MakeDesiredGrasp(ctx.mark.payload, style, config.ee_T_cam, config.camera, config.grasp,
                           &g) != DesiredGraspStatus::kOk)
        continue;
    }
    const Transform odom_T_ee_pre = odom_T_mark * g.mark_T_ee_pregrasp;
    const Transform odom_T_ee_grasp = odom_T_mark * g.mark_T_ee_grasp;
    bool planned = false;
    if (k < 0 && have_reselected) {
      // The pre-grasp branch SelectGraspStyle kept (base facing along z_m),
      // not merely the nearest: the insertion is then a straight drive.
      SetBaseGoalFromIk(ctx, q_reselected[0], q_reselected[1], q_reselected[2],
                        RouteChoice::kWhenShorter);
      ctx.arm_target_rad = q_reselected.tail<3>();
      planned = true;
    } else {
      planned = PlanMotionTo(ctx, in, odom_T_ee_pre, "pre-grasp", RouteChoice::kWhenShorter);
    }
    if (planned) {
      // The insertion must be reachable too. The arm joints of a pose depend
      // only on its height and attitude, so the current base frame will do.
      const JointVector q_pre = ApproachJointVector(ctx.arm_target_rad);
      const IkSolutions ik =
          InverseKinematics(ctx.OdomTBase().inverse() * odom_T_ee_grasp, ctx.ik_limits, q_pre);
      if (SelectSolution(ik, q_pre) >= 0) {
        if (k >= 0 || have_reselected) {
          // The error is to the c* of the style now planned.
          const Transform cam_star_T_cam =
              g.cam_star_T_mark * odom_T_mark.inverse() * odom_T_cam_now;
          plan.cam_error_cm = cam_star_T_cam.translation().norm();
          plan.cam_error_rad =
              RotationAngleBetween(Eigen::Matrix3d::Identity(), cam_star_T_cam.linear());
        }
        plan.desired = g;
        plan.odom_T_ee_pregrasp = odom_T_ee_pre;
        plan.odom_T_ee_grasp = odom_T_ee_grasp;
        return true;
      }
      std::snprintf(ctx.reason, sizeof(ctx.reason),
                    "grasp unreachable from the pre-grasp: IK %s, %d of %d solutions in limits",
                    ToString(ik.status), ik.NumWithinLimits(), ik.count);
    }
    if (k < 0) std::memcpy(first_reason, ctx.reason, sizeof(first_reason));
  }
  std::memcpy(ctx.reason, first_reason, sizeof(ctx.reason));
  return false;
}

}  // namespace vsgrasp
