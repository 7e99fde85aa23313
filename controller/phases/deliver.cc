#include "controller/phases/deliver.h"

#include <cmath>
#include <limits>

#include "common/math/rotation.h"
#include "controller/phases/phases.h"

namespace vsgrasp {

void DeliverPhase::Enter(ControllerContext& ctx) {
  const ServoConfig& config = ctx.config;
  ctx.clock.EnterPhase(Phase::kDeliver);
  state_ = State{};
  const Eigen::Vector2d here(ctx.base_pose().x_cm, ctx.base_pose().y_cm);
  const Eigen::Vector2d goal(ctx.task.deliver_x_cm, ctx.task.deliver_y_cm);
  std::array<Eigen::Vector2d, 17>& route = state_.route_cm;
  int& count = state_.route_count;
  count = 0;
  if (config.deliver_retrace) {
    count = ctx.path.PlanRetrace(here, config.retrace_tolerance_cm, route.data(),
                                 static_cast<int>(route.size()) - 1);
  }
  const Eigen::Vector2d last = count > 0 ? route[count - 1] : here;
  if (count == 0 || (goal - last).norm() > 1.0) route[count++] = goal;
  state_.route_next = 0;
  StartLeg(ctx);
}

void DeliverPhase::StartLeg(ControllerContext& ctx) {
  const PlanarPose& pose = ctx.base_pose();
  const Eigen::Vector2d& to = state_.route_cm[state_.route_next];
  const bool last = state_.route_next == state_.route_count - 1;
  if (last) {
    // The delivery pose itself, to its heading, at the controller's full
    // precision: reversed to when it lies behind, so that the way back is one
    // straight leg too (no turn in place beside the table).
    if (ctx.config.deliver_retrace) {
      ctx.base_goal.SetTo(pose, to, ctx.task.deliver_yaw_rad, false);
      return;
    }
    // Without the retrace: turned toward, driven forward.
    const Eigen::Vector2d d = to - Eigen::Vector2d(pose.x_cm, pose.y_cm);
    const double dist = d.norm();
    const double heading = dist > 1.0 ? std::atan2(d.y(), d.x()) : pose.yaw_rad;
    ctx.base_goal.Set(pose, WrapAngle(heading - pose.yaw_rad), dist > 1.0 ? dist : 0.0,
                      WrapAngle(ctx.task.deliver_yaw_rad - heading));
    return;
  }
  ctx.base_goal.SetTo(pose, to, std::numeric_limits<double>::quiet_NaN(), true);
}

void DeliverPhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  (void)phases;
  const ServoConfig& config = ctx.config;
  const DesiredGrasp& desired = ctx.grasp.desired;
  CycleCommands& cmd = ctx.commands;
  if (ctx.clock.PhaseTime() > config.deliver_timeout_s) {
    ctx.Fail("DELIVER timed out after %.0f s", config.deliver_timeout_s);
    return;
  }
  if (state_.stage == Stage::kDrive || state_.stage == Stage::kLower) {
    cmd.gripper = GripperCommandOutput{true, GripperMode::kGrip, 0.0, config.gripper_speed_cm_s,
                                       desired.force_n};
    if (!in.gripper.object_detected) {
      ctx.Fail("object lost from the gripper during DELIVER");
      return;
    }
  }
  if (state_.stage == Stage::kDrive) {
    cmd.ArmRamp(ctx.arm_target_rad);
    if (ctx.TrackBaseGoal(in)) {
      if (++state_.route_next < state_.route_count) {
        StartLeg(ctx);
        return;
      }
      ctx.arm_target_rad = ctx.grasp.arm_at_grasp_rad;
      state_.stage = Stage::kLower;
      ctx.clock.EnterStage();
    }
    return;
  }
  cmd.Base(0.0, 0.0);
  cmd.ArmRamp(ctx.arm_target_rad);
  if (state_.stage == Stage::kLower) {
    if (ctx.ArmReached(in, ctx.arm_target_rad)) {
      state_.stage = Stage::kRelease;
      ctx.clock.EnterStage();
    }
    return;
  }
  cmd.gripper = GripperCommandOutput{true, GripperMode::kMove, desired.open_width_cm,
                                     config.gripper_speed_cm_s, 0.0};
  if (in.gripper.width_cm >= desired.open_width_cm - config.width_tolerance_cm) {
    ctx.task.active = false;
    ctx.clock.EnterPhase(Phase::kDone);
  } else if (ctx.clock.StageTime() > config.gripper_timeout_s) {
    ctx.Fail("gripper did not release in %.0f s", config.gripper_timeout_s);
  }
}

}  // namespace vsgrasp
