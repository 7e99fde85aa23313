#include "controller/phases/lift.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "controller/phases/phases.h"
#include "controller/safety.h"

namespace vsgrasp {

namespace {
double Clamp(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }
}  // namespace

// The shoulder (theta4) alone, a 1-D Newton on the height (finite-difference
// derivative; FK is cheap). The grasp centre then rises on an arc about the
// shoulder and comes a few cm back toward the robot (4.6 cm for 8 cm at the
// 30 deg-up grasp of the bottle), and the jaws pitch with it (~8 deg), which a
// lifted object does not mind. Not the three joints for a straight-up move:
// after the straight insertion the arm is stretched (theta6 ~ 0, the forearm
// in line with the upper arm) and its roll theta5 = -+90 deg, where a vertical
// move is singular (Newton diverges, damped least squares rolls theta5 to its
// limit).
bool PlanLift(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  Eigen::Vector3d q = ArmJoints(in);
  const Eigen::Vector3d start = ForwardKinematics(ApproachJointVector(q)).translation();
  const double goal_z = start.z() + config.lift_cm;
  for (int it = 0; it < 30; ++it) {
    const double z = ForwardKinematics(ApproachJointVector(q)).translation().z();
    const double e = goal_z - z;
    if (std::abs(e) < 1e-4) break;
    Eigen::Vector3d dq = q;
    dq[0] += 1e-6;
    const double dz = (ForwardKinematics(ApproachJointVector(dq)).translation().z() - z) / 1e-6;
    if (!(std::abs(dz) > 1e-3)) break;  // the shoulder no longer lifts
    q[0] += Clamp(e / dz, -0.1, 0.1);
  }
  const Eigen::Vector3d end = ForwardKinematics(ApproachJointVector(q)).translation();
  for (int i = 0; i < 3; ++i) {
    const double t =
        SaturateModuleTarget(q[i], q[i], config.arm_limits.modules[i], config.arm_limits);
    if (std::abs(t - q[i]) > 1e-9 || !std::isfinite(q[i])) {
      std::snprintf(ctx.reason, sizeof(ctx.reason),
                    "lift needs theta%d = %.2f rad, beyond its limit", 4 + i, q[i]);
      return false;
    }
  }
  const double rise = end.z() - start.z();
  const double drift = (end - start).head<2>().norm();
  if (std::abs(rise - config.lift_cm) > 0.2 || drift > 10.0) {
    std::snprintf(ctx.reason, sizeof(ctx.reason),
                  "lift of %.1f cm unreachable (%.1f cm up, %.1f cm sideways)", config.lift_cm,
                  rise, drift);
    return false;
  }
  ctx.arm_target_rad = q;
  return true;
}

void LiftPhase::Enter(ControllerContext& ctx) {
  ctx.clock.EnterPhase(Phase::kLift);
  stage_ = Stage::kRaise;
}

void LiftPhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  CycleCommands& cmd = ctx.commands;
  cmd.Base(0.0, 0.0);
  cmd.ArmRamp(ctx.arm_target_rad);
  cmd.gripper = GripperCommandOutput{true, GripperMode::kGrip, 0.0, config.gripper_speed_cm_s,
                                     ctx.grasp.desired.force_n};
  if (!in.gripper.object_detected) {
    ctx.Fail("object lost from the gripper during LIFT");
    return;
  }
  if (stage_ == Stage::kRaise) {
    if (ctx.ArmReached(in, ctx.arm_target_rad)) {
      stage_ = Stage::kHold;
      ctx.clock.EnterStage();
    } else if (ctx.clock.StageTime() > config.move_timeout_s) {
      ctx.Fail("LIFT timed out");
    }
    return;
  }
  if (ctx.clock.StageTime() >= config.hold_s) phases.deliver.Enter(ctx);
}

}  // namespace vsgrasp
