#include "controller/controller_context.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "common/math/rotation.h"
#include "controller/safety.h"

namespace vsgrasp {

namespace {

Transform Planar(double x_cm, double y_cm, double yaw_rad) {
  Transform T = Transform::Identity();
  T.linear() = RotZ(yaw_rad);
  T.translation() = Eigen::Vector3d(x_cm, y_cm, 0.0);
  return T;
}

JointLimits IkLimitsFromConfig(const ServoConfig& config) {
  std::array<double, 3> lo{}, hi{};
  for (int i = 0; i < 3; ++i) {
    const ModuleLimits& m = config.arm_limits.modules[i];
    lo[i] = m.min_position_rad + config.arm_limits.position_margin_rad;
    hi[i] = m.max_position_rad - config.arm_limits.position_margin_rad;
  }
  return IkLimitsFromArm(lo, hi);
}

}  // namespace

const char* ArmErrorName(std::int32_t code) {
  switch (code) {
    case 0:
      return "none";
    case 1:
      return "position limit";
    case 2:
      return "velocity limit";
    case 3:
      return "not homed";
    case 4:
      return "tracking";
    case 5:
      return "watchdog";
    case 6:
      return "injected";
    case 7:
      return "communication";
    default:
      return "unknown";
  }
}

Eigen::Vector3d ArmJoints(const ControllerInputs& in) {
  return {in.arm.modules[0].position_rad, in.arm.modules[1].position_rad,
          in.arm.modules[2].position_rad};
}

void CycleCommands::BeginCycle() {
  Base(0.0, 0.0);
  ArmHold();
  gripper.active = false;
  joint_rates.setZero();
  hold_reason = "";
}

void CycleCommands::ArmRamp(const Eigen::Vector3d& target_rad) {
  for (int i = 0; i < 3; ++i) {
    arm[i] = ArmModuleCommandOutput{};
    arm[i].mode = ArmMode::kPositionRamp;
    arm[i].position_rad = target_rad[i];
  }
}

void CycleCommands::ArmVelocity(const Eigen::Vector3d& rates_rad_s) {
  for (int i = 0; i < 3; ++i) {
    arm[i] = ArmModuleCommandOutput{};
    arm[i].mode = ArmMode::kVelocity;
    arm[i].velocity_rad_s = rates_rad_s[i];
  }
}

ControllerContext::ControllerContext(const ServoConfig& config_in, LookAndMoveSolver* solver_in)
    : config(config_in), ik_limits(IkLimitsFromConfig(config_in)), solver(solver_in) {}

void ControllerContext::Fail(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(reason, sizeof(reason), fmt, args);
  va_end(args);
  task.active = false;
  clock.EnterPhase(Phase::kFailed);
}

void ControllerContext::FailWithReason(const char* prefix) {
  char why[kReasonCapacity];
  std::memcpy(why, reason, sizeof(why));
  Fail("%s%s", prefix, why);
}

Transform ControllerContext::OdomTBase() const {
  return Planar(odometry.base_pose.x_cm, odometry.base_pose.y_cm, odometry.base_pose.yaw_rad);
}

Transform ControllerContext::BaseTCam(const Eigen::Vector3d& arm_rad) const {
  return ForwardKinematics(ApproachJointVector(arm_rad)) * config.ee_T_cam;
}

bool ControllerContext::MatchesTask(const PayloadInput& p) const {
  return p.valid && p.name[0] == task.name[0] && p.name[1] == task.name[1] &&
         p.serial == task.serial;
}

bool ControllerContext::BaseAtRest(const ControllerInputs& in) const {
  return std::abs(in.base.v_cm_s) < config.motion.rest_v_cm_s &&
         std::abs(in.base.w_rad_s) < config.motion.rest_w_rad_s;
}

bool ControllerContext::ArmAtRest(const ControllerInputs& in) const {
  for (const ArmModuleInput& m : in.arm.modules)
    if (std::abs(m.velocity_rad_s) > config.arm_rest_rad_s) return false;
  return true;
}

bool ControllerContext::ArmReached(const ControllerInputs& in,
                                   const Eigen::Vector3d& target_rad) const {
  for (int i = 0; i < 3; ++i) {
    const double t = SaturateModuleTarget(target_rad[i], in.arm.modules[i].position_rad,
                                          config.arm_limits.modules[i], config.arm_limits);
    if (std::abs(in.arm.modules[i].position_rad - t) > config.arm_tolerance_rad) return false;
  }
  return ArmAtRest(in);
}

bool ControllerContext::TrackBaseGoal(const ControllerInputs& in) {
  double v_cm_s = 0.0, w_rad_s = 0.0;
  const bool reached =
      base_goal.Track(odometry.base_pose, BaseAtRest(in), config.motion, &v_cm_s, &w_rad_s);
  commands.Base(v_cm_s, w_rad_s);
  return reached;
}

}  // namespace vsgrasp
