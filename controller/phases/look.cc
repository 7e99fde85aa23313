#include "controller/phases/look.h"

#include <algorithm>
#include <cstdio>

#include "common/math/homography.h"
#include "controller/grasp_planning.h"
#include "controller/phases/phases.h"
#include "controller/safety.h"

namespace vsgrasp {

void LookPhase::Enter(ControllerContext& ctx) {
  ctx.clock.EnterPhase(Phase::kLook);
  state_ = State{};
  EnterStage(ctx, Stage::kSettleFirst);
}

void LookPhase::EnterStage(ControllerContext& ctx, Stage stage) {
  state_.stage = stage;
  ctx.clock.EnterStage();
  state_.rest_since_utime = -1;
}

void LookPhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  CycleCommands& cmd = ctx.commands;
  cmd.Base(0.0, 0.0);
  if (ctx.clock.PhaseTime() > config.look_timeout_s) {
    ctx.Fail("LOOK timed out after %.0f s", config.look_timeout_s);
    return;
  }
  auto settled = [&]() {
    if (!ctx.BaseAtRest(in) || !ctx.ArmAtRest(in)) {
      state_.rest_since_utime = -1;
      return false;
    }
    if (state_.rest_since_utime < 0) state_.rest_since_utime = ctx.clock.now_utime;
    return ctx.clock.Elapsed(state_.rest_since_utime) >= config.settle_s;
  };
  if (state_.stage == Stage::kArmMove) {
    // The known movement.
    cmd.ArmRamp(ctx.arm_target_rad);
    if (ctx.ArmReached(in, ctx.arm_target_rad)) {
      state_.second_snapshot.frames = 0;
      // Follow the ring where the known movement put it (its code may not
      // decode from the new view).
      ctx.mark.last_center = state_.predicted_center;
      EnterStage(ctx, Stage::kSettleSecond);
    }
    return;
  }
  const bool first = state_.stage == Stage::kSettleFirst;
  if (first)
    cmd.ArmHold();
  else
    cmd.ArmRamp(ctx.arm_target_rad);
  if (!settled()) return;
  // Only a frame captured after the robot came to rest describes this pose.
  const std::int64_t not_before = state_.rest_since_utime;
  Snapshot& snap = first ? state_.first_snapshot : state_.second_snapshot;
  if (!TakeSnapshot(ctx, in, not_before, &snap)) return;
  if (snap.count < config.min_points) {
    snap.frames = 0;
    if (++state_.snapshot_failures >= config.snapshot_attempts) {
      ctx.Fail("LOOK: only %d identified mark points (need %d)", snap.count, config.min_points);
      return;
    }
    state_.rest_since_utime = ctx.clock.now_utime;  // wait for a newer frame
    return;
  }
  if (first) {
    if (!PlanLookMove(ctx)) {
      ctx.Fail("LOOK: no known movement keeps the mark in view");
      return;
    }
    EnterStage(ctx, Stage::kArmMove);
    cmd.ArmRamp(ctx.arm_target_rad);
    return;
  }
  if (!PlanPregraspFromViews(ctx, in)) {
    ctx.FailWithReason("");
    return;
  }
  phases.move.Enter(ctx);
}

// Of +delta and -delta, scaled by 1, 1/2 or 1/4 (largest first: the baseline
// is what makes docs/method.md §4.2 step 1 well conditioned), the one that keeps the
// whole ring in the image, predicted at the depth estimate; between the signs,
// the one that leaves the ring nearer the image centre; moves that lower the
// gripper only when no other keeps the ring in view.
bool LookPhase::PlanLookMove(ControllerContext& ctx) {
  const ServoConfig& config = ctx.config;
  const TrackedMark& tracked = ctx.mark;
  const DesiredGrasp& desired = ctx.grasp.desired;
  const Eigen::Vector3d arm = state_.first_snapshot.arm_rad;
  const Transform base_T_ee = ForwardKinematics(ApproachJointVector(arm));
  // The depth from the decoded ring's printed size, area and axis ratio
  // (m00 = ring area f^2 cos(tilt) / Z^2), not the law's Z_hat: that one
  // carries the Z* guess (depth_guess_scale may put it 30 % off), and a move
  // predicted at the wrong depth can put the ring over the image border.
  double z = tracked.last_law.depth_estimate_cm;
  if (desired.diameter_mm > 0.0 && tracked.last_m00_px > 0.0)
    z = RingDepthFromAreaCm(desired.diameter_mm, tracked.last_m00_px, config.camera,
                            tracked.last_axis_ratio);
  z = std::max(5.0, z);
  const Eigen::Vector3d p_cam(tracked.last_center.x() * z, tracked.last_center.y() * z, z);
  const double radius_cm = desired.diameter_mm / 20.0;
  const CameraIntrinsics& K = config.camera;
  // Passes 0 and 1 (look_delta_rad, then look_delta_alt_rad) keep the gripper
  // from going down: the mark's object stands on a surface just below it,
  // which a lowered finger can touch (the arm then never reaches its
  // target). Passes 2 and 3 allow it.
  for (int pass = 0; pass < 4; ++pass) {
    const Eigen::Vector3d& delta =
        pass % 2 == 0 ? config.look_delta_rad : config.look_delta_alt_rad;
    for (double scale : {1.0, 0.5, 0.25}) {
      double best = 1e300;
      for (double sign : {1.0, -1.0}) {
        Eigen::Vector3d target = arm + sign * scale * delta;
        for (int i = 0; i < 3; ++i)
          target[i] = SaturateModuleTarget(target[i], arm[i], config.arm_limits.modules[i],
                                           config.arm_limits);
        const Transform base_T_ee2 = ForwardKinematics(ApproachJointVector(target));
        if (pass < 2 && base_T_ee2.translation().z() < base_T_ee.translation().z() - 0.5) continue;
        const Transform c2_T_c1 = CamPrimeTCamFromArmMotion(base_T_ee, base_T_ee2, config.ee_T_cam);
        const Eigen::Vector3d p2 = c2_T_c1 * p_cam;
        if (!(p2.z() > 1.0)) continue;
        const Eigen::Vector2d px = K.PixelFromNormalized({p2.x() / p2.z(), p2.y() / p2.z()});
        const double r_px = 1.2 * std::max(K.fx, K.fy) * radius_cm / p2.z();  // 20% spare
        if (px.x() - r_px < 0 || px.y() - r_px < 0 || px.x() + r_px > K.width - 1 ||
            px.y() + r_px > K.height - 1)
          continue;
        const double off = (px - Eigen::Vector2d(K.cx, K.cy)).norm();
        if (off < best) {
          best = off;
          ctx.arm_target_rad = target;
          state_.predicted_center = Eigen::Vector2d(p2.x() / p2.z(), p2.y() / p2.z());
        }
      }
      if (best < 1e300) return true;
    }
  }
  return false;
}

// With the printed size known (and ServoConfig::look_plane_from_view), the
// second view alone gives the plane, as the verification takes it
// (PlaneFromMetricHomography): from two views a few cm apart a small mark's
// plane comes out cm off in height and tens of degrees off in its normal at
// sub-pixel noise (the plant test shows it at 0.3 px).
bool LookPhase::PlanPregraspFromViews(ControllerContext& ctx, const ControllerInputs& in) {
  const Transform& ee_T_cam = ctx.config.ee_T_cam;
  const Snapshot& first = state_.first_snapshot;
  const Snapshot& second = state_.second_snapshot;
  GraspPlan& plan = ctx.grasp;
  const Transform odom_T_L = first.odom_T_base;
  const Transform L_T_ee2 = odom_T_L.inverse() * second.odom_T_base *
                            ForwardKinematics(ApproachJointVector(second.arm_rad));
  plan.odom_T_cam_prime = odom_T_L * L_T_ee2 * ee_T_cam;
  if (ctx.config.look_plane_from_view && PlaneFromSnapshot(ctx, second, &plan.plane_in_cam_prime))
    return PlanFromView(ctx, in, second, plan.plane_in_cam_prime);
  const Transform L_T_ee1 = ForwardKinematics(ApproachJointVector(first.arm_rad));
  const Transform c2_T_c1 = CamPrimeTCamFromArmMotion(L_T_ee1, L_T_ee2, ee_T_cam);
  Correspondences& c = ctx.scratch.correspondences;
  c.Clear();
  for (int a = 0; a < first.count; ++a)
    for (int b = 0; b < second.count; ++b)
      if (first.ids[a] == second.ids[b]) {
        c.Add(first.normalized[a], second.normalized[b]);
        break;
      }
  const LookStatus s1 = ctx.solver->EstimatePlane(c, c2_T_c1, &plan.plane_in_cam_prime);
  if (s1 != LookStatus::kOk) {
    std::snprintf(ctx.reason, sizeof(ctx.reason), "look-and-move step 1: %s (%d correspondences)",
                  ToString(s1), c.count);
    return false;
  }
  return PlanFromView(ctx, in, second, plan.plane_in_cam_prime);
}

}  // namespace vsgrasp
