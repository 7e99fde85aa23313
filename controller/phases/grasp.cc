#include "controller/phases/grasp.h"

#include <cmath>

#include "controller/grasp_planning.h"
#include "controller/phases/phases.h"

namespace vsgrasp {

void GraspPhase::Enter(ControllerContext& ctx) {
  ctx.clock.EnterPhase(Phase::kGrasp);
  EnterStage(ctx, Stage::kOpen);
}

void GraspPhase::EnterStage(ControllerContext& ctx, Stage stage) {
  stage_ = stage;
  ctx.clock.EnterStage();
}

void GraspPhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  const DesiredGrasp& desired = ctx.grasp.desired;
  CycleCommands& cmd = ctx.commands;
  cmd.Base(0.0, 0.0);
  if (stage_ == Stage::kOpen) {
    cmd.ArmRamp(ctx.arm_target_rad);
    cmd.gripper = GripperCommandOutput{true, GripperMode::kMove, desired.open_width_cm,
                                       config.gripper_speed_cm_s, 0.0};
    if (in.gripper.width_cm >= desired.open_width_cm - config.width_tolerance_cm &&
        std::abs(in.gripper.velocity_cm_s) < 0.2) {
      if (!PlanInsertion(ctx, in) && !PlanMotionTo(ctx, in, ctx.grasp.odom_T_ee_grasp, "grasp")) {
        ctx.FailWithReason("");
        return;
      }
      EnterStage(ctx, Stage::kInsert);
    } else if (ctx.clock.StageTime() > config.gripper_timeout_s) {
      ctx.Fail("gripper did not open to %.1f cm in %.0f s (at %.1f cm)", desired.open_width_cm,
               config.gripper_timeout_s, in.gripper.width_cm);
    }
    return;
  }
  if (stage_ == Stage::kInsert) {
    cmd.gripper = GripperCommandOutput{true, GripperMode::kMove, desired.open_width_cm,
                                       config.gripper_speed_cm_s, 0.0};
    const bool base_done = ctx.TrackBaseGoal(in);
    cmd.ArmRamp(ctx.arm_target_rad);
    if (base_done && ctx.ArmReached(in, ctx.arm_target_rad)) {
      ctx.grasp.arm_at_grasp_rad = ctx.arm_target_rad;
      EnterStage(ctx, Stage::kClose);
    } else if (ctx.clock.StageTime() > config.move_timeout_s) {
      ctx.Fail("grasp insertion timed out after %.0f s", config.move_timeout_s);
    }
    return;
  }
  // kClose.
  cmd.ArmRamp(ctx.arm_target_rad);
  cmd.gripper = GripperCommandOutput{true, GripperMode::kGrip, 0.0, config.gripper_speed_cm_s,
                                     desired.force_n};
  if (in.gripper.object_detected) {
    if (!PlanLift(ctx, in)) {
      ctx.FailWithReason("");
      return;
    }
    phases.lift.Enter(ctx);
  } else if (ctx.clock.StageTime() > 0.5 && in.gripper.width_cm < config.empty_width_cm) {
    ctx.Fail("gripper closed to %.1f cm without an object", in.gripper.width_cm);
  } else if (ctx.clock.StageTime() > config.gripper_timeout_s) {
    ctx.Fail("gripper did not report the object within %.0f s", config.gripper_timeout_s);
  }
}

// Turn in place (at the pre-grasp, the jaws still clear of the object) to the
// heading psi from which driving straight ahead brings the grasp centre onto
// the grasp point, then drive. With the base at B, the TCP at o in the base
// frame and the grasp point G (horizontal components), driving along
// u = (cos psi, sin psi) with n = (-sin psi, cos psi) reaches G iff
// n . (G - B) = o_y, so psi = delta - asin(o_y / |G - B|) with delta the
// bearing of G - B, and the distance is u . (G - B) - o_x. No final turn: that
// would sweep the jaws around the object. The jaws' yaw is then off by the
// pre-grasp's heading error (SelectGraspStyle keeps it small), their height
// and pitch exact. The IK of the grasp (PlanMotionTo) may pick another arm
// branch, or turn the base with the jaws at the object; it stays the fallback
// when this has no answer.
bool GraspPhase::PlanInsertion(ControllerContext& ctx, const ControllerInputs& in) {
  const Eigen::Vector3d arm = ArmJoints(in);
  const Transform base_T_ee = ForwardKinematics(ApproachJointVector(arm));
  const Transform odom_T_base = ctx.OdomTBase();
  // Same arm: the grasp must be at the pre-grasp's height and attitude, up to
  // a yaw (the base can add only that).
  const Transform base_T_grasp = odom_T_base.inverse() * ctx.grasp.odom_T_ee_grasp;
  if (std::abs(base_T_grasp.translation().z() - base_T_ee.translation().z()) > 0.5) return false;
  const Eigen::Vector3d z_now = base_T_ee.linear().col(2), z_goal = base_T_grasp.linear().col(2);
  if (std::abs(z_now.z() - z_goal.z()) > 0.02) return false;  // pitch differs
  const Eigen::Vector2d o = base_T_ee.translation().head<2>();
  const Eigen::Vector2d D = base_T_grasp.translation().head<2>();  // G - B in the base frame
  const double dist = D.norm();
  if (!(dist > std::abs(o.y()) + 1e-6)) return false;
  const double psi = std::atan2(D.y(), D.x()) - std::asin(o.y() / dist);  // relative to now
  const double drive_cm = std::cos(psi) * D.x() + std::sin(psi) * D.y() - o.x();
  if (!(drive_cm > 0.0) || drive_cm > ctx.config.grasp.max_standoff_cm + 5.0 || std::abs(psi) > 0.5)
    return false;
  ctx.base_goal.Set(ctx.base_pose(), psi, drive_cm, 0.0);
  ctx.arm_target_rad = arm;
  return true;
}

}  // namespace vsgrasp
