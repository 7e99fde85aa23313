#include "controller/servo_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace vsgrasp {

namespace {

bool IsLetter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool IsSerial(int c) { return (c >= '1' && c <= '9') || IsLetter(static_cast<char>(c)); }

}  // namespace

bool ValidateTask(const TaskInput& task, char* reason) {
  auto say = [reason](const char* text) {
    std::snprintf(reason, kReasonCapacity, "task rejected: %s", text);
  };
  if (task.action != static_cast<std::int8_t>(TaskAction::kFetch) &&
      task.action != static_cast<std::int8_t>(TaskAction::kCancel)) {
    std::snprintf(reason, kReasonCapacity, "task rejected: unknown action %d", task.action);
    return false;
  }
  if (task.task_id <= 0) {
    say("task_id must be > 0");
    return false;
  }
  if (task.action == static_cast<std::int8_t>(TaskAction::kCancel)) return true;
  if (task.name_length != 2 || !IsLetter(task.name[0]) || !IsLetter(task.name[1])) {
    say("object name must be two letters [A-Za-z] (payload name field)");
    return false;
  }
  if (!IsSerial(task.serial)) {
    std::snprintf(reason, kReasonCapacity,
                  "task rejected: object serial %d is not an ASCII character [1-9A-Za-z]",
                  task.serial);
    return false;
  }
  if (!std::isfinite(task.deliver_x_cm) || !std::isfinite(task.deliver_y_cm) ||
      !std::isfinite(task.deliver_yaw_rad)) {
    say("delivery pose not finite");
    return false;
  }
  return true;
}

ServoController::ServoController(const ServoConfig& config, LookAndMoveSolver* solver)
    : config_(config),
      nominal_dt_s_(config.rate_hz > 0.0 ? 1.0 / config.rate_hz : 0.01),
      dt_s_(nominal_dt_s_),
      default_solver_(config.look_and_move),
      ctx_(config_, solver != nullptr ? solver : &default_solver_),
      phases_(config_) {
  out_.status.phase = static_cast<std::int8_t>(Phase::kIdle);
}

const ControllerOutputs& ServoController::Step(const ControllerInputs& in) {
  PhaseClock& clock = ctx_.clock;
  OdometryState& odometry = ctx_.odometry;
  clock.now_utime = in.now_utime;
  dt_s_ = prev_step_utime_ >= 0 && clock.now_utime > prev_step_utime_
              ? std::min(static_cast<double>(clock.now_utime - prev_step_utime_) / 1e6,
                         2.0 * nominal_dt_s_)
              : nominal_dt_s_;
  prev_step_utime_ = clock.now_utime;
  ctx_.commands.BeginCycle();

  if (in.base.utime >= 0)
    odometry.corrector.Update({in.base.x_cm, in.base.y_cm, in.base.yaw_rad}, in.base.utime);
  if (odometry.corrector.started()) odometry.base_pose = odometry.corrector.corrected();
  HandleTask(in);
  if (ctx_.task.active && odometry.corrector.started() && clock.phase != Phase::kDeliver)
    ctx_.path.Add(Eigen::Vector2d(odometry.base_pose.x_cm, odometry.base_pose.y_cm));
  if (ctx_.task.active && CheckFaults(in) && ctx_.commands.hold_reason[0] == '\0') StepPhase(in);

  OutputGate gate;
  gate.estop = in.estop.engaged;
  gate.stopped = gate.estop || clock.phase == Phase::kFailed;
  gate.hold = ctx_.commands.hold_reason[0] != '\0';
  gate.idle = !ctx_.task.active;
  if (gate.estop) ctx_.commands.hold_reason = "e-stop";
  ApplySafetyLimits(in, ctx_.commands, gate, config_.arm_limits, config_.base_limits, dt_s_,
                    clock.now_utime, &limits_memory_, &out_);
  ReportStatus(in, gate.hold);
  return out_;
}

void ServoController::StepPhase(const ControllerInputs& in) {
  switch (ctx_.clock.phase) {
    case Phase::kSearch:
      phases_.search.Step(ctx_, phases_, in);
      break;
    case Phase::kApproach:
      phases_.approach.Step(ctx_, phases_, in);
      break;
    case Phase::kLook:
      phases_.look.Step(ctx_, phases_, in);
      break;
    case Phase::kMove:
      phases_.move.Step(ctx_, phases_, in);
      break;
    case Phase::kGrasp:
      phases_.grasp.Step(ctx_, phases_, in);
      break;
    case Phase::kLift:
      phases_.lift.Step(ctx_, phases_, in);
      break;
    case Phase::kDeliver:
      phases_.deliver.Step(ctx_, phases_, in);
      break;
    default:
      break;  // IDLE, DONE, FAILED: no logic
  }
}

void ServoController::HandleTask(const ControllerInputs& in) {
  if (!in.task.fresh) return;
  const TaskInput& t = in.task;
  TaskState& task = ctx_.task;
  char why[kReasonCapacity];
  if (!ValidateTask(t, why)) {
    task.id = t.task_id;
    ctx_.Fail("%s", why);
    return;
  }
  if (t.action == static_cast<std::int8_t>(TaskAction::kCancel)) {
    if (t.task_id == task.id || !task.active) {
      task.active = false;
      ctx_.clock.EnterPhase(Phase::kIdle);
    }
    return;
  }
  task.id = t.task_id;
  if (in.estop.engaged) {
    ctx_.Fail("task rejected: e-stop engaged");
    return;
  }
  task.active = true;
  task.name[0] = t.name[0];
  task.name[1] = t.name[1];
  task.serial = static_cast<char>(t.serial);
  task.deliver_x_cm = t.deliver_x_cm;
  task.deliver_y_cm = t.deliver_y_cm;
  task.deliver_yaw_rad = t.deliver_yaw_rad;
  ctx_.reason[0] = '\0';
  // What the task owns starts afresh; the rest of the shared context (the
  // tracked ring's last image, the grasp plan) is overwritten before use.
  TrackedMark& mark = ctx_.mark;
  mark.identified = false;
  mark.tracking = false;
  mark.have_target_position = false;
  mark.tracked_rejected = false;
  mark.last_seen_utime = -1;
  mark.law_failing_since_utime = -1;
  mark.last_law = ApproachCommand{};
  SearchContext& search = ctx_.search;
  search.search_attempts = 0;
  search.memory.Reset();
  search.have_aim = false;
  search.aim_index = -1;
  search.target_aim_tried = false;
  search.target_aim_returned = false;
  search.have_vantage = false;
  search.turn_sign = 1.0;
  ctx_.contact.count = 0;
  ctx_.grasp.cam_error_cm = ctx_.grasp.cam_error_rad = -1.0;
  // Each task starts from the driver's pose, uncalibrated: the task's delivery
  // pose is in the driver's frame, and the slip may differ from the last task's.
  OdometryState& odometry = ctx_.odometry;
  odometry.corrector = OdometryCorrector{};
  // Frames come between the base's reports; a report older than this is stale anyway.
  odometry.corrector.set_max_extrapolation_s(config_.max_base_status_age_s);
  if (in.base.utime >= 0) {
    odometry.corrector.Reset({in.base.x_cm, in.base.y_cm, in.base.yaw_rad}, in.base.utime);
    odometry.base_pose = odometry.corrector.corrected();
    ctx_.path.Reset(Eigen::Vector2d(odometry.base_pose.x_cm, odometry.base_pose.y_cm));
  } else {
    ctx_.path = Breadcrumbs{};
  }
  phases_.search.Enter(ctx_, SearchPhase::Stage::kPrepare);
}

bool ServoController::CheckFaults(const ControllerInputs& in) {
  const Phase phase = ctx_.clock.phase;
  if (in.estop.engaged) {
    ctx_.Fail("e-stop engaged");
    return false;
  }
  const bool preparing = phase == Phase::kSearch && phases_.search.preparing();
  if (!preparing) {
    for (int i = 0; i < 3; ++i) {
      const ArmModuleInput& m = in.arm.modules[i];
      if (m.present && (m.state & kModuleStateError)) {
        ctx_.Fail("arm module %d (theta%d) error %d (%s) in %s", kArmModuleIds[i], 4 + i,
                  m.error_code, ArmErrorName(m.error_code), PhaseName(phase));
        return false;
      }
    }
    if (in.gripper.utime >= 0 && (in.gripper.state & kModuleStateError)) {
      ctx_.Fail("gripper error %d (%s) in %s", in.gripper.error_code,
                ArmErrorName(in.gripper.error_code), PhaseName(phase));
      return false;
    }
    if (in.base.utime >= 0 && in.base.estopped) {
      ctx_.Fail("base driver reports an e-stop");
      return false;
    }
  }
  if (in.base.utime >= 0 && in.base.motor_fault) {
    ctx_.Fail("base motor fault");
    return false;
  }
  if (in.base.utime >= 0 && in.base.bumper && phase != Phase::kGrasp) {
    // Backing off from a contact, that side may still touch for a moment;
    // the other side touching means something is there too.
    const bool backing_off = ((phase == Phase::kSearch && phases_.search.backing_off()) ||
                              (phase == Phase::kMove && phases_.move.backing_off())) &&
                             in.base.bumper_rear == ctx_.contact.rear;
    if (!(backing_off || RecoverFromBumper(in))) {
      ctx_.Fail("bumper contact in %s", PhaseName(phase));
      return false;
    }
  }
  bool arm_missing = false;
  for (const ArmModuleInput& m : in.arm.modules) arm_missing |= !m.present;
  const std::int64_t now = ctx_.clock.now_utime;
  const bool base_stale = IsStale(now, in.base.utime, config_.max_base_status_age_s);
  const bool arm_stale = arm_missing || IsStale(now, in.arm.utime, config_.max_arm_status_age_s);
  if (base_stale || arm_stale) {
    const char* hold_reason = base_stale ? "base status stale" : "arm status stale";
    ctx_.commands.hold_reason = hold_reason;
    if (stale_since_utime_ < 0) stale_since_utime_ = now;
    if (ctx_.clock.Elapsed(stale_since_utime_) > config_.stale_status_fail_s) {
      ctx_.Fail("%s for more than %.2f s%s", hold_reason, config_.stale_status_fail_s,
                arm_missing ? " (a module missing from ARM_STATUS)" : "");
      return false;
    }
    return true;
  }
  stale_since_utime_ = -1;
  return true;
}

bool ServoController::RecoverFromBumper(const ControllerInputs& in) {
  if (ctx_.contact.count >= config_.max_bumper_recoveries) return false;
  switch (ctx_.clock.phase) {
    case Phase::kSearch:
      return phases_.search.RecoverFromBumper(ctx_, in.base.bumper_rear);
    case Phase::kMove:
      return phases_.move.RecoverFromBumper(ctx_, in.base.bumper_rear);
    case Phase::kApproach:
      return phases_.approach.RecoverFromBumper(ctx_, phases_, in);
    default:
      return false;
  }
}

void ServoController::ReportStatus(const ControllerInputs& in, bool hold) {
  const Phase phase = ctx_.clock.phase;
  const TrackedMark& mark = ctx_.mark;
  const GraspPlan& plan = ctx_.grasp;
  const BaseCommandOutput& b = out_.base;
  std::int64_t* sanitized = &limits_memory_.sanitized;
  Eigen::Matrix<double, 6, 1>& joint_rates = ctx_.commands.joint_rates;
  ServoStatusOutput& s = out_.status;
  s.task_id = ctx_.task.id;
  s.phase = static_cast<std::int8_t>(phase);
  const bool law = phase == Phase::kApproach || phase == Phase::kLook;
  s.e1 = law ? mark.last_law.center_error : Eigen::Vector2d::Zero();
  // Before the code is read m00* is a placeholder (search.cc's
  // kUndecodedGoalArea): e2 and the goal are published as 0 then.
  s.e2_px = law && mark.identified ? mark.last_law.area_error : 0.0;
  s.m00_px = mark.last_m00_px;
  s.m00_goal_px = mark.identified ? config_.gains.alpha * mark.desired_features.area : 0.0;
  s.depth_estimate_cm = mark.last_law.depth_estimate_cm;
  s.detection_age_ms =
      in.detections.image_utime >= 0 ? ctx_.clock.Elapsed(in.detections.image_utime) * 1e3 : -1.0;
  if (phase != Phase::kApproach || hold) {
    joint_rates.setZero();
    joint_rates[0] = b.w_rad_s;
    joint_rates[1] = b.v_cm_s;
    for (int i = 0; i < 3; ++i)
      joint_rates[3 + i] = out_.arm[i].mode == ArmMode::kVelocity
                               ? out_.arm[i].velocity_rad_s
                               : in.arm.modules[i].velocity_rad_s;
  } else {
    joint_rates[0] = b.w_rad_s;
    joint_rates[1] = b.v_cm_s;
    for (int i = 0; i < 3; ++i) joint_rates[3 + i] = out_.arm[i].velocity_rad_s;
  }
  for (int i = 0; i < 6; ++i) s.qdot[i] = SanitizeFinite(joint_rates[i], sanitized);
  s.e1 = Eigen::Vector2d(SanitizeFinite(s.e1.x(), sanitized), SanitizeFinite(s.e1.y(), sanitized));
  s.e2_px = SanitizeFinite(s.e2_px, sanitized);
  s.m00_px = SanitizeFinite(s.m00_px, sanitized);
  s.m00_goal_px = SanitizeFinite(s.m00_goal_px, sanitized);
  s.depth_estimate_cm = SanitizeFinite(s.depth_estimate_cm, sanitized);
  s.detection_age_ms = SanitizeFinite(s.detection_age_ms, sanitized);
  s.cam_error_cm = SanitizeFinite(plan.cam_error_cm, sanitized);
  s.cam_error_rad = SanitizeFinite(plan.cam_error_rad, sanitized);
  s.has_goal = mark.identified && !config_.taught.enabled;
  s.mark_T_cam_goal =
      s.has_goal ? plan.desired.cam_star_T_mark.inverse().matrix() : Eigen::Matrix4d::Identity();
  s.search_attempts = ctx_.search.search_attempts;
  s.odom_yaw_scale = ctx_.odometry.corrector.yaw_scale();
  if (phase == Phase::kFailed)
    std::memcpy(s.failure_reason, ctx_.reason, sizeof(ctx_.reason));
  else
    s.failure_reason[0] = '\0';
  s.sanitized = limits_memory_.sanitized;
  s.hold_reason = ctx_.commands.hold_reason;
}

}  // namespace vsgrasp
