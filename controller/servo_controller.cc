#include "controller/servo_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>

#include "common/math/homography.h"

namespace vsgrasp {

namespace {

// M5 state bits (arm_module_status_t.STATE_*), copied so this library needs no
// generated LCM header; tests/controller/lcm_convert_test.cc checks they agree.
constexpr std::int32_t kStateError = 0x1;
constexpr std::int32_t kStateHome = 0x2;
constexpr std::int32_t kStateHalt = 0x4;
constexpr std::int32_t kStateMotion = 0x800;

constexpr std::array<int, 3> kModuleIds = {2, 3, 4};

// mark_detection_t.FLAG_BORDER_CUT, copied likewise (checked by lcm_convert_test).
constexpr std::int32_t kFlagBorderCut = 0x1;

bool IsLetter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool IsSerial(int c) { return (c >= '1' && c <= '9') || IsLetter(static_cast<char>(c)); }

Transform Planar(double x_cm, double y_cm, double yaw_rad) {
  Transform T = Transform::Identity();
  T.linear() = RotZ(yaw_rad);
  T.translation() = Eigen::Vector3d(x_cm, y_cm, 0.0);
  return T;
}

double Clamp(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

// m00* while the ring's code is unread: large enough that e2 < 0 (drive on)
// for any ring the camera can see.
constexpr double kUndecodedGoalArea = 1e12;

}  // namespace

const char* ArmErrorName(std::int32_t code) {
  switch (code) {
    case 0: return "none";
    case 1: return "position limit";
    case 2: return "velocity limit";
    case 3: return "not homed";
    case 4: return "tracking";
    case 5: return "watchdog";
    case 6: return "injected";
    case 7: return "communication";
    default: return "unknown";
  }
}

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

Transform DefaultEeTCam() {
  // simulator/models/robot.xml, camera eye_in_hand: ER_c = R0 RotX(-5 deg) with
  // R0 = [-y_E x_E z_E] (image x = -y_E, image down = the jaw axis x_E), the
  // camera 6 cm along -x_E and 10 cm behind the TCP.
  Eigen::Matrix3d R0;
  R0.col(0) = -Eigen::Vector3d::UnitY();
  R0.col(1) = Eigen::Vector3d::UnitX();
  R0.col(2) = Eigen::Vector3d::UnitZ();
  Transform T = Transform::Identity();
  T.linear() = R0 * RotX(-5.0 * M_PI / 180.0);
  T.translation() = Eigen::Vector3d(-6.0, 0.0, -10.0);
  return T;
}

ServoController::ServoController(const ServoConfig& config, LookAndMoveSolver* solver)
    : config_(config),
      nominal_dt_s_(config.rate_hz > 0.0 ? 1.0 / config.rate_hz : 0.01),
      dt_s_(nominal_dt_s_),
      default_solver_(config.look_and_move),
      solver_(solver != nullptr ? solver : &default_solver_),
      survey_(config.survey, config.camera.cx, config.camera.fx),
      resurvey_(config.survey, config.camera.cx, config.camera.fx) {
  std::array<double, 3> lo{}, hi{};
  for (int i = 0; i < 3; ++i) {
    const ModuleLimits& m = config_.arm_limits.modules[i];
    lo[i] = m.min_position_rad + config_.arm_limits.position_margin_rad;
    hi[i] = m.max_position_rad - config_.arm_limits.position_margin_rad;
  }
  ik_limits_ = IkLimitsFromArm(lo, hi);
  out_.status.phase = static_cast<std::int8_t>(Phase::kIdle);
}

// ---------------------------------------------------------------------------
// Small helpers.

double ServoController::Elapsed(std::int64_t since) const {
  return static_cast<double>(now_utime_ - since) * 1e-6;
}

Eigen::Vector3d ServoController::ArmJoints(const ControllerInputs& in) const {
  return {in.arm.modules[0].position_rad, in.arm.modules[1].position_rad,
          in.arm.modules[2].position_rad};
}

Transform ServoController::OdomTBase() const {
  return Planar(base_pose_.x_cm, base_pose_.y_cm, base_pose_.yaw_rad);
}

Transform ServoController::BaseTCam(const Eigen::Vector3d& arm) const {
  return ForwardKinematics(ApproachJointVector(arm)) * config_.ee_T_cam;
}

void ServoController::Enter(Phase phase, Stage stage) {
  phase_ = phase;
  phase_start_utime_ = now_utime_;
  EnterStage(stage);
}

void ServoController::EnterStage(Stage stage) {
  stage_ = stage;
  stage_start_utime_ = now_utime_;
  rest_since_utime_ = -1;
  turn_accum_rad_ = 0.0;
  turn_prev_yaw_ = base_pose_.yaw_rad;
}

void ServoController::Fail(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(reason_, sizeof(reason_), fmt, args);
  va_end(args);
  task_active_ = false;
  Enter(Phase::kFailed);
}

bool ServoController::MatchesTask(const PayloadInput& p) const {
  return p.valid && p.name[0] == task_name_[0] && p.name[1] == task_name_[1] &&
         p.serial == task_serial_;
}

double ServoController::MarkBearing(const ControllerInputs& in, const MarkInput& mark) const {
  const Eigen::Vector3d ray = BaseTCam(ArmJoints(in)).linear() *
                              Eigen::Vector3d(mark.center_normalized.x(),
                                              mark.center_normalized.y(), 1.0);
  return WrapAngle(base_pose_.yaw_rad + std::atan2(ray.y(), ray.x()));
}

void ServoController::ViewingRay(const ControllerInputs& in, const MarkInput& mark,
                                 Eigen::Vector3d* origin_cm, Eigen::Vector3d* dir) const {
  const Transform odom_T_cam = OdomTBase() * BaseTCam(ArmJoints(in));
  *origin_cm = odom_T_cam.translation();
  *dir = (odom_T_cam.linear() *
          Eigen::Vector3d(mark.center_normalized.x(), mark.center_normalized.y(), 1.0))
             .normalized();
}

double ServoController::RayMissCm(const ControllerInputs& in, const MarkInput& mark,
                                  const Eigen::Vector3d& odom_p_cm) const {
  Eigen::Vector3d origin, dir;
  ViewingRay(in, mark, &origin, &dir);
  return vsgrasp::RayMissCm(origin, dir, odom_p_cm);
}

bool ServoController::IsRejected(const ControllerInputs& in, const MarkInput& mark) const {
  Eigen::Vector3d origin, dir;
  ViewingRay(in, mark, &origin, &dir);
  return memory_.IsRejected(origin, dir, config_.reject_radius_cm);
}

void ServoController::Reject(const ControllerInputs& in, const MarkInput& mark) {
  if (IsRejected(in, mark)) return;
  // A decoded mark at its printed diameter (the canonical payload's default
  // when it has none); an undecoded ring (blocked on the way) at the assumed
  // one, its depth far less certain.
  const bool decoded = mark.payload.valid;
  const double diameter = !decoded ? config_.undecoded_diameter_mm
                          : mark.payload.diameter_mm > 0.0 ? mark.payload.diameter_mm
                                                           : config_.grasp.default_diameter_mm;
  const Transform odom_T_cam = OdomTBase() * BaseTCam(ArmJoints(in));
  const Transform base_T_mark =
      EstimateBaseTMark(mark, BaseTCam(ArmJoints(in)), diameter, config_.camera);
  memory_.Reject(OdomTBase() * base_T_mark.translation(), config_.reject_radius_cm,
                 odom_T_cam.translation(),
                 decoded ? kDecodedDepthTolerance : kUndecodedDepthTolerance);
}

void ServoController::RememberCandidate(const ControllerInputs& in, const MarkInput& mark) {
  const Transform base_T_cam = BaseTCam(ArmJoints(in));
  const Transform base_T_mark =
      EstimateBaseTMark(mark, base_T_cam, config_.undecoded_diameter_mm, config_.camera);
  const Transform odom_T_base = OdomTBase();
  memory_.Remember(odom_T_base * base_T_mark.translation(),
                   (odom_T_base * base_T_cam.translation()).head<2>(), mark.m00_px,
                   mark.axis_ratio < std::cos(config_.oblique_candidate_rad));
}

void ServoController::SetSearchTurn(bool after_rejection) {
  // After a rejection, turn the shorter way toward the aim, else the nearest
  // remembered candidate ring; after a loss, toward the side of the image
  // where the mark was last seen (image x is the base's right in the search
  // posture: a ring left of centre is to the left).
  const Eigen::Vector2d here(base_pose_.x_cm, base_pose_.y_cm);
  auto relative_bearing = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d v = p.head<2>() - here;
    return WrapAngle(std::atan2(v.y(), v.x()) - base_pose_.yaw_rad);
  };
  if (!after_rejection) {
    search_turn_sign_ = last_center_.x() <= 0.0 ? 1.0 : -1.0;
    return;
  }
  double nearest = 1e300;
  for (int i = -1; i < memory_.num_candidates(); ++i) {
    if (i < 0 && !have_aim_) continue;
    const double rel = relative_bearing(i < 0 ? aim_odom_cm_ : memory_.candidate(i).odom_p_cm);
    if (std::abs(rel) < nearest) {
      nearest = std::abs(rel);
      search_turn_sign_ = rel >= 0.0 ? 1.0 : -1.0;
    }
    if (i < 0) return;  // the aim decides
  }
}

void ServoController::AimNext() {
  have_aim_ = false;
  aim_index_ = -1;
  if (have_target_position_ && !target_aim_tried_) {
    have_aim_ = true;
    aim_odom_cm_ = target_odom_cm_;
    return;
  }
  if (identified_) return;  // only the target counts now
  const int i = memory_.Best();
  if (i >= 0) {
    have_aim_ = true;
    aim_index_ = i;
    aim_odom_cm_ = memory_.candidate(i).odom_p_cm;
  }
}

bool ServoController::MatchesAim(const ControllerInputs& in, const MarkInput& mark) const {
  Eigen::Vector3d origin, dir;
  ViewingRay(in, mark, &origin, &dir);
  // The aim's depth is known to ~25 % (SearchMemory::Remember), so seen from
  // elsewhere its ray misses by up to that much of the range times the angle
  // between the views; from its vantage point the rays coincide.
  const double range_cm = (aim_odom_cm_ - origin).head<2>().norm();
  return vsgrasp::RayMissCm(origin, dir, aim_odom_cm_) <
         std::max(config_.reject_radius_cm, 0.2 * range_cm);
}

void ServoController::SearchOn() {
  tracking_ = false;
  AimNext();
  if (have_aim_ && PlanReturnToVantage()) return;
  SetSearchTurn(true);
  Enter(Phase::kSearch, Stage::kTurn);
}

bool ServoController::PlanReturnToVantage() {
  if (!have_vantage_) return false;
  const Eigen::Vector2d to_vantage = vantage_cm_ - Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm);
  const double d_cm = to_vantage.norm();
  if (d_cm < config_.vantage_return_cm) return false;
  // Back straight up the way the approach came when facing away from the
  // vantage point (no turn in place beside the furniture), else drive there.
  double heading3 = std::numeric_limits<double>::quiet_NaN();
  if (have_aim_) {
    const Eigen::Vector2d v = aim_odom_cm_.head<2>() - vantage_cm_;
    heading3 = std::atan2(v.y(), v.x());
  }
  SetBaseGoalTo(vantage_cm_, heading3, false);
  tracking_ = false;
  Enter(Phase::kSearch, Stage::kReturn);
  return true;
}

// The mark to servo on in the newest frame: the task's object when decoded;
// otherwise (not yet identified) an undecoded ring that is not a rejected
// bearing, nearest to the one tracked so far, else the largest. -1 if none.
int ServoController::FindTarget(const ControllerInputs& in, bool* identified_now) {
  *identified_now = false;
  tracked_rejected_ = false;
  const DetectionsInput& d = in.detections;
  int best = -1;
  double best_score = 1e300;
  // The nearest decoded mark of another object to the tracked position: if
  // it is nearer than every undecoded ring, the tracked ring just decoded.
  double nearest_other = 1e300;
  for (int i = 0; i < d.num_marks && i < kMaxMarks; ++i) {
    const MarkInput& m = d.marks[i];
    if (!(m.m00_px > 0.0) || !m.center_normalized.allFinite()) continue;
    if (MatchesTask(m.payload)) {
      *identified_now = true;
      // Where the target is (from its decoded size): SEARCH takes it up again
      // there after a loss even if its code no longer decodes from afar.
      const double diameter = m.payload.diameter_mm > 0.0 ? m.payload.diameter_mm
                                                          : config_.grasp.default_diameter_mm;
      target_odom_cm_ =
          OdomTBase() * EstimateBaseTMark(m, BaseTCam(ArmJoints(in)), diameter, config_.camera).translation();
      have_target_position_ = true;
      target_aim_tried_ = target_aim_returned_ = false;
      return i;
    }
    if (m.payload.valid) {  // someone else's mark
      Reject(in, m);
      if (tracking_) nearest_other = std::min(nearest_other, (m.center_normalized - last_center_).norm());
      continue;
    }
    if (identified_) {
      // Once identified, only the decoded mark counts, or (lost, not
      // tracking) an undecoded ring on a ray through where it was seen.
      if (!tracking_ && have_target_position_) {
        const double miss = RayMissCm(in, m, target_odom_cm_);
        if (miss < config_.reject_radius_cm && miss < best_score) {
          best_score = miss;
          best = i;
        }
      }
      continue;
    }
    if (IsRejected(in, m)) continue;
    // Looking for a remembered ring (AimNext): only that one.
    if (!tracking_ && have_aim_ && !MatchesAim(in, m)) continue;
    // Not tracking: the largest ring, oblique ones (see oblique_candidate_rad)
    // only when there is nothing else.
    const bool oblique = m.axis_ratio < std::cos(config_.oblique_candidate_rad);
    const double score = tracking_ ? (m.center_normalized - last_center_).norm()
                                   : (oblique ? -1e-6 * m.m00_px : -m.m00_px);
    if (tracking_ && score > 0.15) continue;  // a different ring
    if (score < best_score) {
      best_score = score;
      best = i;
    }
  }
  if (!identified_ && tracking_ && nearest_other < 0.15 && nearest_other < best_score) {
    tracked_rejected_ = true;
    best = -1;
  }
  if (!identified_) {
    // Remember the other candidates, where SEARCH turns after a rejection.
    for (int i = 0; i < d.num_marks && i < kMaxMarks; ++i) {
      const MarkInput& m = d.marks[i];
      if (i == best || m.payload.valid || !(m.m00_px > 0.0) ||
          !m.center_normalized.allFinite() || IsRejected(in, m))
        continue;
      if (tracked_rejected_ && (m.center_normalized - last_center_).norm() < 0.15) continue;
      RememberCandidate(in, m);
    }
  }
  // Once identified, keep following the undecoded ring at the tracked position:
  // codes drop out of single frames (blur, angle) while the ring stays.
  if (best < 0 && identified_ && tracking_) {
    for (int i = 0; i < d.num_marks && i < kMaxMarks; ++i) {
      const MarkInput& m = d.marks[i];
      if (m.payload.valid || !(m.m00_px > 0.0)) continue;
      const double dist = (m.center_normalized - last_center_).norm();
      if (dist < 0.08 && dist < best_score) {
        best_score = dist;
        best = i;
      }
    }
  }
  return best;
}

bool ServoController::IdentifyTarget(const ControllerInputs& in, const MarkInput& mark) {
  const DesiredGraspStatus s0 = MakeDesiredGrasp(mark.payload, GraspStyle{}, config_.ee_T_cam,
                                                 config_.camera, config_.grasp, &desired_, reason_);
  if (s0 != DesiredGraspStatus::kOk && s0 != DesiredGraspStatus::kNotViewable) {
    char why[kReasonCapacity];
    std::memcpy(why, reason_, sizeof(why));
    Fail("object %c%c%c: %s", task_name_[0], task_name_[1], task_serial_, why);
    return false;
  }
  const double diameter = mark.payload.diameter_mm > 0.0 ? mark.payload.diameter_mm
                                                          : config_.grasp.default_diameter_mm;
  const Eigen::Vector3d arm = ArmJoints(in);
  const Transform base_T_mark =
      EstimateBaseTMark(mark, BaseTCam(arm), diameter, config_.camera);
  JointVector q_ref = ApproachJointVector(arm);
  const DesiredGraspStatus s = SelectGraspStyle(mark.payload, base_T_mark, config_.ee_T_cam,
                                                config_.camera, config_.grasp, ik_limits_,
                                                q_ref, &desired_, reason_);
  if (s != DesiredGraspStatus::kOk) {
    char why[kReasonCapacity];
    std::memcpy(why, reason_, sizeof(why));
    Fail("object %c%c%c: %s", task_name_[0], task_name_[1], task_serial_, why);
    return false;
  }
  identified_ = true;
  task_payload_ = mark.payload;
  if (config_.taught.enabled) {
    desired_features_ = config_.taught.features;
    desired_depth_cm_ = config_.taught.depth_cm;
  } else {
    desired_features_ = desired_.features;
    desired_depth_cm_ = desired_.depth_cm;
  }
  return true;
}

bool ServoController::BaseAtRest(const ControllerInputs& in) const {
  return std::abs(in.base.v_cm_s) < config_.motion.rest_v_cm_s &&
         std::abs(in.base.w_rad_s) < config_.motion.rest_w_rad_s;
}

bool ServoController::ArmAtRest(const ControllerInputs& in) const {
  for (const ArmModuleInput& m : in.arm.modules)
    if (std::abs(m.velocity_rad_s) > config_.arm_rest_rad_s) return false;
  return true;
}

bool ServoController::ArmReached(const ControllerInputs& in,
                                 const Eigen::Vector3d& target) const {
  for (int i = 0; i < 3; ++i) {
    const double t = SaturateModuleTarget(target[i], in.arm.modules[i].position_rad,
                                          config_.arm_limits.modules[i], config_.arm_limits);
    if (std::abs(in.arm.modules[i].position_rad - t) > config_.arm_tolerance_rad) return false;
  }
  return ArmAtRest(in);
}

void ServoController::CommandArmRamp(const Eigen::Vector3d& target) {
  for (int i = 0; i < 3; ++i) {
    arm_cmd_[i] = ArmModuleCommandOutput{};
    arm_cmd_[i].mode = ArmMode::kPositionRamp;
    arm_cmd_[i].position_rad = target[i];
  }
}

void ServoController::CommandArmVelocity(const Eigen::Vector3d& rates) {
  for (int i = 0; i < 3; ++i) {
    arm_cmd_[i] = ArmModuleCommandOutput{};
    arm_cmd_[i].mode = ArmMode::kVelocity;
    arm_cmd_[i].velocity_rad_s = rates[i];
  }
}

void ServoController::CommandArmHold() { CommandArmVelocity(Eigen::Vector3d::Zero()); }

void ServoController::CommandBase(double v_cm_s, double w_rad_s) {
  base_mode_ = BaseMode::kVelocity;
  cmd_v_cm_s_ = v_cm_s;
  cmd_w_rad_s_ = w_rad_s;
}

void ServoController::SetBaseGoal(double theta1, double d2_cm, double theta3) {
  base_goal_.heading1 = WrapAngle(base_pose_.yaw_rad + theta1);
  base_goal_.x_cm = base_pose_.x_cm + d2_cm * std::cos(base_goal_.heading1);
  base_goal_.y_cm = base_pose_.y_cm + d2_cm * std::sin(base_goal_.heading1);
  base_goal_.heading3 = WrapAngle(base_goal_.heading1 + theta3);
  base_goal_.stage = 0;
  base_goal_.coarse = false;
  base_goal_.has_next = false;
}

BaseMove FewestTurns(const BaseMove& move) {
  BaseMove a{WrapAngle(move.theta1_rad), move.d2_cm, WrapAngle(move.theta3_rad)};
  // u(h -+ pi) = -u(h): -d2 along the flipped heading is +d2 along theta1's.
  const double flip = a.theta1_rad > 0.0 ? -M_PI : M_PI;
  const BaseMove b{WrapAngle(a.theta1_rad + flip), -a.d2_cm, WrapAngle(a.theta3_rad - flip)};
  const double turn_a = std::abs(a.theta1_rad) + std::abs(a.theta3_rad);
  const double turn_b = std::abs(b.theta1_rad) + std::abs(b.theta3_rad);
  return turn_b < turn_a - 1e-9 ? b : a;
}

BaseRoute RouteWithFewestTurns(const BaseMove& move, double back_cm, double min_saving_rad) {
  BaseRoute direct;
  direct.first = FewestTurns(move);
  if (!(back_cm > 0.0)) return direct;
  // In the start frame (base at the origin, heading 0): the end pose G and its
  // heading, and the point W back_cm behind G on that heading.
  const double end_heading = WrapAngle(move.theta1_rad + move.theta3_rad);
  const Eigen::Vector2d g = move.d2_cm * Eigen::Vector2d(std::cos(move.theta1_rad),
                                                         std::sin(move.theta1_rad));
  const Eigen::Vector2d w =
      g - back_cm * Eigen::Vector2d(std::cos(end_heading), std::sin(end_heading));
  BaseRoute via;
  via.then_drive_cm = back_cm;
  const double dist = w.norm();
  double heading1 = 0.0;
  if (dist > 1e-6) {
    const double toward = std::atan2(w.y(), w.x());
    const double away = WrapAngle(toward + M_PI);
    const bool reverse = std::abs(away) < std::abs(toward);
    heading1 = reverse ? away : toward;
    via.first.d2_cm = reverse ? -dist : dist;
  }
  via.first.theta1_rad = heading1;
  via.first.theta3_rad = WrapAngle(end_heading - heading1);
  const double turn_direct = std::abs(direct.first.theta1_rad) + std::abs(direct.first.theta3_rad);
  const double turn_via = std::abs(via.first.theta1_rad) + std::abs(via.first.theta3_rad);
  return turn_via + min_saving_rad <= turn_direct ? via : direct;
}

void ServoController::SetBaseGoalFromIk(double theta1, double d2_cm, double theta3,
                                        Route route) {
  const BaseMove m{theta1, d2_cm, theta3};
  if (!config_.move_may_reverse) {
    SetBaseGoal(m.theta1_rad, m.d2_cm, m.theta3_rad);
    return;
  }
  const BaseRoute r = RouteWithFewestTurns(
      m, route == Route::kDirect ? 0.0 : config_.move_via_back_cm,
      route == Route::kPreferred ? -config_.move_via_recovery_extra_rad
                                 : config_.move_via_min_saving_rad);
  // The end pose, from the move as the IK gave it (before SetBaseGoal moves
  // the goal): the second leg drives to it on odometry, whatever the first
  // leg's stop left.
  const double end_heading = WrapAngle(base_pose_.yaw_rad + theta1 + theta3);
  const double h1 = base_pose_.yaw_rad + theta1;
  const Eigen::Vector2d end_xy_cm(base_pose_.x_cm + d2_cm * std::cos(h1),
                                  base_pose_.y_cm + d2_cm * std::sin(h1));
  SetBaseGoal(r.first.theta1_rad, r.first.d2_cm, r.first.theta3_rad);
  if (r.then_drive_cm > 0.0) {
    base_goal_.has_next = true;
    base_goal_.next_xy_cm = end_xy_cm;
    base_goal_.next_heading = end_heading;
  }
}

void ServoController::SetBaseGoalTo(const Eigen::Vector2d& xy_cm, double final_heading_rad,
                                    bool coarse) {
  const Eigen::Vector2d d = xy_cm - Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm);
  const double dist = d.norm();
  double heading1 = base_pose_.yaw_rad;
  bool reverse = false;
  if (dist > 1.0) {
    const double toward = std::atan2(d.y(), d.x());
    const double away = WrapAngle(toward + M_PI);
    reverse = std::abs(WrapAngle(away - base_pose_.yaw_rad)) < 0.5 * M_PI;
    heading1 = reverse ? away : toward;
  }
  const double heading3 = std::isfinite(final_heading_rad) ? final_heading_rad : heading1;
  SetBaseGoal(WrapAngle(heading1 - base_pose_.yaw_rad),
              dist > 1.0 ? (reverse ? -dist : dist) : 0.0, WrapAngle(heading3 - heading1));
  base_goal_.coarse = coarse;
}

bool ServoController::TrackBaseGoal(const ControllerInputs& in) {
  const BaseMotionConfig& c = config_.motion;
  BaseGoal& g = base_goal_;
  const double yaw_tolerance = g.coarse ? 0.05 : c.yaw_tolerance_rad;
  const double position_tolerance = g.coarse ? 3.0 : c.position_tolerance_cm;
  for (int guard = 0; guard < 3 && g.stage < 3; ++guard) {
    if (g.stage == 0 || g.stage == 2) {
      const double target = g.stage == 0 ? g.heading1 : g.heading3;
      const double e = WrapAngle(target - base_pose_.yaw_rad);
      if (std::abs(e) < yaw_tolerance && (g.coarse || BaseAtRest(in))) {
        ++g.stage;
        continue;
      }
      CommandBase(0.0, Clamp(c.turn_gain_per_s * e, -c.max_w_rad_s, c.max_w_rad_s));
      return false;
    }
    // Drive along the line through the goal with heading heading1.
    const double hx = std::cos(g.heading1), hy = std::sin(g.heading1);
    const double dx = g.x_cm - base_pose_.x_cm, dy = g.y_cm - base_pose_.y_cm;
    const double along = hx * dx + hy * dy;
    const double cross = -hy * dx + hx * dy;  // > 0: goal line to the left
    if (std::abs(along) < position_tolerance && (g.coarse || BaseAtRest(in))) {
      ++g.stage;
      continue;
    }
    const double v = Clamp(c.drive_gain_per_s * along, -c.max_v_cm_s, c.max_v_cm_s);
    const double dir = v >= 0.0 ? 1.0 : -1.0;
    const double w = c.heading_gain_per_s * WrapAngle(g.heading1 - base_pose_.yaw_rad) +
                     dir * c.cross_gain_rad_s_per_cm * cross;
    CommandBase(v, Clamp(w, -c.max_w_rad_s, c.max_w_rad_s));
    return false;
  }
  if (g.stage >= 3 && g.has_next) {
    // The route's second leg: straight on into the end pose.
    const Eigen::Vector2d xy = g.next_xy_cm;
    const double heading = g.next_heading;
    SetBaseGoalTo(xy, heading, false);
    CommandBase(0.0, 0.0);
    return false;
  }
  CommandBase(0.0, 0.0);
  return g.stage >= 3;
}

// Accumulates the target mark's identified points from the newest frame if it
// is new and was captured after not_before_utime.
bool ServoController::TakeSnapshot(const ControllerInputs& in, std::int64_t not_before_utime,
                                   Snapshot* snap) {
  if (in.detections.image_utime <= not_before_utime) return false;
  if (snap->frames > 0 && in.detections.image_utime <= snap->image_utime) return false;
  bool identified_now = false;
  const int i = FindTarget(in, &identified_now);
  if (i < 0) return false;
  const MarkInput& m = in.detections.marks[i];
  if (snap->frames == 0) {
    snap->count = 0;
    snap->odom_T_base = OdomTBase();
    snap->arm = ArmJoints(in);
  }
  snap->image_utime = in.detections.image_utime;
  for (int k = 0; k < m.num_points && k < kMaxMarkPoints; ++k) {
    const MarkPointInput& p = m.points[k];
    if (p.id < 0 || !p.normalized.allFinite()) continue;  // unordered corners: no identity
    int j = 0;
    while (j < snap->count && snap->ids[j] != p.id) ++j;
    if (j == snap->count) {
      if (snap->frames > 0 || snap->count >= kMaxMarkPoints) continue;  // not in frame 1
      snap->ids[j] = p.id;
      snap->normalized[j].setZero();
      snap->hits[j] = 0;
      snap->mark_mm[j] = p.mark_mm;
      ++snap->count;
    }
    snap->normalized[j] += p.normalized;
    ++snap->hits[j];
  }
  last_center_ = m.center_normalized;
  if (++snap->frames < std::max(1, config_.snapshot_frames)) return false;
  // Average, keeping only the ids seen in every frame.
  int n = 0;
  for (int j = 0; j < snap->count; ++j) {
    if (snap->hits[j] != snap->frames) continue;
    snap->ids[n] = snap->ids[j];
    snap->normalized[n] = snap->normalized[j] / snap->hits[j];
    snap->mark_mm[n] = snap->mark_mm[j];
    ++n;
  }
  snap->count = n;
  return true;
}

// The known movement: of +delta and -delta, scaled by 1, 1/2 or 1/4 (largest
// first: the baseline is what makes METHOD §4.2 step 1 well conditioned), the
// one that keeps the whole ring in the image, predicted at the depth estimate;
// between the signs, the one that leaves the ring nearer the image centre;
// moves that lower the gripper only when no other keeps the ring in view.
bool ServoController::PlanLookMove(const ControllerInputs& in) {
  (void)in;
  const Eigen::Vector3d arm = snap1_.arm;
  const Transform base_T_ee = ForwardKinematics(ApproachJointVector(arm));
  // The depth from the decoded ring's printed size, area and axis ratio
  // (m00 = ring area f^2 cos(tilt) / Z^2), not the law's Z_hat: that one
  // carries the Z* guess, off by up to 30 % on purpose in campaigns, and a
  // move predicted at the wrong depth put the ring over the image border.
  double z = last_law_.depth_estimate_cm;
  if (desired_.diameter_mm > 0.0 && last_m00_ > 0.0)
    z = RingDepthFromAreaCm(desired_.diameter_mm, last_m00_, config_.camera, last_axis_ratio_);
  z = std::max(5.0, z);
  const Eigen::Vector3d p_cam(last_center_.x() * z, last_center_.y() * z, z);
  const double radius_cm = desired_.diameter_mm / 20.0;
  const CameraIntrinsics& K = config_.camera;
  // Passes 0 and 1 (look_delta_rad, then look_delta_alt_rad) keep the gripper
  // from going down: the mark's object stands on a surface just below it (the
  // box's LOOK move put a finger on the coffee table, and the arm never
  // reached its target). Passes 2 and 3 allow it.
  for (int pass = 0; pass < 4; ++pass) {
    const Eigen::Vector3d& delta = pass % 2 == 0 ? config_.look_delta_rad : config_.look_delta_alt_rad;
    for (double scale : {1.0, 0.5, 0.25}) {
      double best = 1e300;
      for (double sign : {1.0, -1.0}) {
        Eigen::Vector3d target = arm + sign * scale * delta;
        for (int i = 0; i < 3; ++i)
          target[i] = SaturateModuleTarget(target[i], arm[i], config_.arm_limits.modules[i],
                                           config_.arm_limits);
        const Transform base_T_ee2 = ForwardKinematics(ApproachJointVector(target));
        if (pass < 2 && base_T_ee2.translation().z() < base_T_ee.translation().z() - 0.5) continue;
        const Transform c2_T_c1 =
            CamPrimeTCamFromArmMotion(base_T_ee, base_T_ee2, config_.ee_T_cam);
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
          arm_target_ = target;
          predicted_center_ = Eigen::Vector2d(p2.x() / p2.z(), p2.y() / p2.z());
        }
      }
      if (best < 1e300) return true;
    }
  }
  return false;
}

bool ServoController::ComputeDesiredPose(const Snapshot& snap, const Plane& plane_in_cam,
                                         const DesiredGrasp& grasp, Transform* cam_star_T_cam) {
  Correspondences& c = corr_;
  c.Clear();
  for (int k = 0; k < snap.count; ++k) {
    if (config_.taught.enabled) {
      for (int t = 0; t < config_.taught.count; ++t) {
        if (config_.taught.ids[t] == snap.ids[k]) {
          c.Add(snap.normalized[k], config_.taught.normalized[t]);
          break;
        }
      }
    } else if (snap.mark_mm[k].squaredNorm() > 0.0) {
      c.Add(snap.normalized[k], grasp.DesiredPoint(snap.mark_mm[k]));
    }
  }
  const LookStatus s = solver_->EstimatePose(c, plane_in_cam, cam_star_T_cam);
  if (s != LookStatus::kOk) {
    std::snprintf(reason_, sizeof(reason_), "look-and-move step 2: %s (%d points)",
                  ToString(s), c.count);
    return false;
  }
  return true;
}

// At a pre-grasp where the mark shows only cut by the image border, the ring
// that the detector still fits (its ellipse from the arcs off the border, so
// its centre is the mark's, METHOD §3) tells how far the move missed: its
// centre against c*'s image of the mark's centre, both at c*'s depth, is the
// mark's displacement across the view. The mark pose is shifted by it and the
// style chosen again (PlanForMark): a 4-DOF arm holds a pitch over only 5-10 cm
// of height, so the same style shifted is often out of reach. (Campaign seed
// 2033 at 3c2d6fc: in 8 of its 10 MOVE failures a cut ring showed; LOOK had
// the mark 3-6 cm too high, and with the camera rolled the cut edge was the
// world's bottom, which the sweep's turns cannot bring back.) Rings decoded
// as another object's are not taken; of the rest, the one nearest where c*
// shows the mark.
bool ServoController::RecenterOnCutRing(const ControllerInputs& in) {
  if (recenters_ >= config_.max_recenters || config_.taught.enabled) return false;
  if (in.detections.image_utime <= rest_since_utime_) return false;
  const Eigen::Vector2d want = desired_.features.center_normalized;
  int best = -1;
  double best_dist = 0.0;
  for (int i = 0; i < in.detections.num_marks; ++i) {
    const MarkInput& m = in.detections.marks[i];
    if (!(m.flags & kFlagBorderCut) || !m.center_normalized.allFinite()) continue;
    if (m.payload.valid && !MatchesTask(m.payload)) continue;
    const double dist = (m.center_normalized - want).norm();
    if (best < 0 || dist < best_dist) {
      best = i;
      best_dist = dist;
    }
  }
  if (best < 0) return false;
  const Eigen::Vector2d seen = in.detections.marks[best].center_normalized;
  const double depth_cm = desired_.depth_cm;
  const Eigen::Vector3d miss_in_cam(depth_cm * (seen.x() - want.x()),
                                    depth_cm * (seen.y() - want.y()), 0.0);
  const Transform odom_T_cam = OdomTBase() * BaseTCam(ArmJoints(in));
  const Eigen::Vector3d miss_in_odom = odom_T_cam.linear() * miss_in_cam;
  if (!miss_in_odom.allFinite() || miss_in_odom.norm() > config_.recenter_max_cm) return false;
  // The mark pose the pre-grasp was planned for, shifted.
  Transform odom_T_mark = odom_T_ee_pre_ * desired_.mark_T_ee_pregrasp.inverse();
  odom_T_mark.translation() += miss_in_odom;
  if (!PlanForMark(in, odom_T_mark, odom_T_cam)) return false;
  ++recenters_;
  return true;
}

// The mark's plane in a snapshot's camera frame from that view alone, when its
// points carry their place on the print (a payload with the printed diameter):
// the homography from the print (cm) to the image, PlaneFromMetricHomography.
// After the base has moved, the plane LOOK measured has to be carried into the
// camera frame on odometry, and each turn's slip tilts it: after three lateral
// corrections (campaign seed 2032 trial 0: ~90 deg turns there and back) the
// carried plane put the camera 1.1 cm from c* when it was 2.5 cm off, and the
// gripper closed beside the cup.
bool ServoController::PlaneFromSnapshot(const Snapshot& snap, Plane* plane_in_cam) {
  int n = 0;
  for (int k = 0; k < snap.count; ++k) {
    if (snap.mark_mm[k].squaredNorm() == 0.0) continue;  // no place on the print
    mark_cm_[n] = snap.mark_mm[k] / 10.0;
    image_normalized_[n] = snap.normalized[k];
    ++n;
  }
  if (n < config_.min_points) return false;
  const Eigen::Map<const Eigen::Matrix2Xd> from(mark_cm_[0].data(), 2, n);
  const Eigen::Map<const Eigen::Matrix2Xd> to(image_normalized_[0].data(), 2, n);
  const HomographyEstimate h = HomographyDlt(from, to);
  if (h.status != HomographyStatus::kOk) return false;
  const PlaneFromViewEstimate p = PlaneFromMetricHomography(h.H);
  if (p.status != HomographyStatus::kOk) return false;
  *plane_in_cam = p.plane_in_cam;
  return true;
}

// IK of odom_T_ee_goal from the current base pose; sets the base goal and the
// arm target. Writes reason_ and returns false when unreachable.
bool ServoController::PlanMotionTo(const ControllerInputs& in, const Transform& odom_T_ee_goal,
                                   const char* what, Route route) {
  const Transform base_T_ee = OdomTBase().inverse() * odom_T_ee_goal;
  const JointVector q_from = ApproachJointVector(ArmJoints(in));
  const IkSolutions ik = InverseKinematics(base_T_ee, ik_limits_, q_from);
  const int best = SelectSolution(ik, q_from);
  if (best < 0) {
    std::snprintf(reason_, sizeof(reason_), "%s unreachable: IK %s, %d of %d solutions in limits",
                  what, ToString(ik.status), ik.NumWithinLimits(), ik.count);
    return false;
  }
  const JointVector& q = ik.solutions[best].q;
  SetBaseGoalFromIk(q[0], q[1], q[2], route);
  arm_target_ = q.tail<3>();
  return true;
}

// METHOD §4.2 step 1 from the two LOOK snapshots, then step 2 and the motion
// to the pre-grasp (PlanFromView). With the printed size known (and
// ServoConfig::look_plane_from_view), the second view alone gives the plane
// instead, as the verification takes it (PlaneFromMetricHomography): from two
// views a few cm apart, LOOK put the 3.6 cm mark of the cup 3-6 cm too high,
// its normal 8-36 deg off, in the 10 MOVE failures of campaign seed 2033
// (100 trials at 3c2d6fc); the plant test shows the same at 0.3 px of noise.
bool ServoController::PlanToPregrasp(const ControllerInputs& in) {
  const Transform odom_T_L = snap1_.odom_T_base;
  const Transform L_T_ee2 = odom_T_L.inverse() * snap2_.odom_T_base *
                            ForwardKinematics(ApproachJointVector(snap2_.arm));
  odom_T_cam_prime_ = odom_T_L * L_T_ee2 * config_.ee_T_cam;
  if (config_.look_plane_from_view && PlaneFromSnapshot(snap2_, &plane_in_cam_prime_))
    return PlanFromView(in, snap2_, plane_in_cam_prime_);
  const Transform L_T_ee1 = ForwardKinematics(ApproachJointVector(snap1_.arm));
  const Transform c2_T_c1 = CamPrimeTCamFromArmMotion(L_T_ee1, L_T_ee2, config_.ee_T_cam);
  Correspondences& c = corr_;
  c.Clear();
  for (int a = 0; a < snap1_.count; ++a)
    for (int b = 0; b < snap2_.count; ++b)
      if (snap1_.ids[a] == snap2_.ids[b]) {
        c.Add(snap1_.normalized[a], snap2_.normalized[b]);
        break;
      }
  const LookStatus s1 = solver_->EstimatePlane(c, c2_T_c1, &plane_in_cam_prime_);
  if (s1 != LookStatus::kOk) {
    std::snprintf(reason_, sizeof(reason_), "look-and-move step 1: %s (%d correspondences)",
                  ToString(s1), c.count);
    return false;
  }
  return PlanFromView(in, snap2_, plane_in_cam_prime_);
}

// METHOD §4.2 step 2 from a view (a snapshot and the mark's plane in its camera
// frame), then IK of the pre-grasp and of the grasp from the current base pose
// for the mark pose this measures (PlanForMark).
bool ServoController::PlanFromView(const ControllerInputs& in, const Snapshot& view,
                                   const Plane& plane_in_view) {
  const Transform odom_T_ee_view = view.odom_T_base * ForwardKinematics(ApproachJointVector(view.arm));
  Transform cam_star_T_view;
  if (!ComputeDesiredPose(view, plane_in_view, desired_, &cam_star_T_view)) return false;
  cam_error_cm_ = cam_star_T_view.translation().norm();
  cam_error_rad_ = RotationAngleBetween(Eigen::Matrix3d::Identity(), cam_star_T_view.linear());
  // 0T_E* = 0T_E' ET_c (c*T_c')^-1 (ET_c)^-1 (METHOD §4.2), in the odometry frame;
  // the mark's pose follows from the pre-grasp's place in the mark frame.
  const Transform odom_T_mark_measured =
      BaseTEeStarFromCameraPose(odom_T_ee_view, config_.ee_T_cam, cam_star_T_view) *
      desired_.mark_T_ee_pregrasp.inverse();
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
  return PlanForMark(in, odom_T_mark, odom_T_ee_view * config_.ee_T_cam);
}

// The grasp style chosen again for a mark pose in the odometry frame (the first
// choice, in IdentifyTarget, rested on a rough one-image estimate): the
// straightest reachable insertion (SelectGraspStyle); then the current style
// and the others in order until one plans. odom_T_cam_now is the camera whose
// error to the planned style's c* is reported.
bool ServoController::PlanForMark(const ControllerInputs& in, const Transform& odom_T_mark,
                                  const Transform& odom_T_cam_now) {
  DesiredGrasp reselected = desired_;
  JointVector q_reselected = JointVector::Zero();
  bool have_reselected = false;
  if (!config_.taught.enabled) {  // a taught image fixes c*
    have_reselected =
        SelectGraspStyle(task_payload_, OdomTBase().inverse() * odom_T_mark, config_.ee_T_cam,
                         config_.camera, config_.grasp, ik_limits_,
                         ApproachJointVector(ArmJoints(in)), &reselected, nullptr,
                         &q_reselected) == DesiredGraspStatus::kOk;
  }
  const GraspStyle chosen = have_reselected ? reselected.style : desired_.style;
  char first_reason[kReasonCapacity] = {};
  for (int k = -1; k < static_cast<int>(config_.grasp.candidate_styles.size()); ++k) {
    const GraspStyle style = k < 0 ? chosen : config_.grasp.candidate_styles[k];
    if (k >= 0 && style.pitch_rad == chosen.pitch_rad &&
        style.x_e_along_mark_x == chosen.x_e_along_mark_x && style.roll_rad == chosen.roll_rad)
      continue;
    DesiredGrasp g = k < 0 ? (have_reselected ? reselected : desired_) : desired_;
    if (k >= 0) {
      if (config_.taught.enabled) break;
      if (MakeDesiredGrasp(task_payload_, style, config_.ee_T_cam, config_.camera,
                           config_.grasp, &g) != DesiredGraspStatus::kOk)
        continue;
    }
    const Transform odom_T_ee_pre = odom_T_mark * g.mark_T_ee_pregrasp;
    const Transform odom_T_ee_grasp = odom_T_mark * g.mark_T_ee_grasp;
    bool planned = false;
    if (k < 0 && have_reselected) {
      // The pre-grasp branch SelectGraspStyle kept (base facing along z_m),
      // not merely the nearest: the insertion is then a straight drive.
      SetBaseGoalFromIk(q_reselected[0], q_reselected[1], q_reselected[2], Route::kWhenShorter);
      arm_target_ = q_reselected.tail<3>();
      planned = true;
    } else {
      planned = PlanMotionTo(in, odom_T_ee_pre, "pre-grasp", Route::kWhenShorter);
    }
    if (planned) {
      // The insertion must be reachable too. The arm joints of a pose depend
      // only on its height and attitude, so the current base frame will do.
      const JointVector q_pre = ApproachJointVector(arm_target_);
      const IkSolutions ik =
          InverseKinematics(OdomTBase().inverse() * odom_T_ee_grasp, ik_limits_, q_pre);
      if (SelectSolution(ik, q_pre) >= 0) {
        if (k >= 0 || have_reselected) {
          // The error is to the c* of the style now planned.
          const Transform cam_star_T_cam =
              g.cam_star_T_mark * odom_T_mark.inverse() * odom_T_cam_now;
          cam_error_cm_ = cam_star_T_cam.translation().norm();
          cam_error_rad_ = RotationAngleBetween(Eigen::Matrix3d::Identity(), cam_star_T_cam.linear());
        }
        desired_ = g;
        odom_T_ee_pre_ = odom_T_ee_pre;
        odom_T_ee_grasp_ = odom_T_ee_grasp;
        return true;
      }
      std::snprintf(reason_, sizeof(reason_),
                    "grasp unreachable from the pre-grasp: IK %s, %d of %d solutions in limits",
                    ToString(ik.status), ik.NumWithinLimits(), ik.count);
    }
    if (k < 0) std::memcpy(first_reason, reason_, sizeof(first_reason));
  }
  std::memcpy(reason_, first_reason, sizeof(reason_));
  return false;
}

// GRASP insertion as one straight drive with the arm as it is: turn in place
// (at the pre-grasp, the jaws still clear of the object) to the heading psi
// from which driving straight ahead brings the grasp centre onto the grasp
// point, then drive. With the base at B, the TCP at o in the base frame and
// the grasp point G (horizontal components), driving along u = (cos psi,
// sin psi) with n = (-sin psi, cos psi) reaches G iff n . (G - B) = o_y, so
// psi = delta - asin(o_y / |G - B|) with delta the bearing of G - B, and the
// distance is u . (G - B) - o_x. No final turn: that would sweep the jaws
// around the object. The jaws' yaw is then off by the pre-grasp's heading
// error (SelectGraspStyle keeps it small), their height and pitch exact. The
// IK of the grasp (PlanMotionTo) may pick another arm branch, or turn the base
// with the jaws at the object; it stays the fallback when this has no answer.
bool ServoController::PlanInsertion(const ControllerInputs& in) {
  const Eigen::Vector3d arm = ArmJoints(in);
  const Transform base_T_ee = ForwardKinematics(ApproachJointVector(arm));
  const Transform odom_T_base = OdomTBase();
  // Same arm: the grasp must be at the pre-grasp's height and attitude, up to
  // a yaw (the base can add only that).
  const Transform base_T_grasp = odom_T_base.inverse() * odom_T_ee_grasp_;
  if (std::abs(base_T_grasp.translation().z() - base_T_ee.translation().z()) > 0.5) return false;
  const Eigen::Vector3d z_now = base_T_ee.linear().col(2), z_goal = base_T_grasp.linear().col(2);
  if (std::abs(z_now.z() - z_goal.z()) > 0.02) return false;  // pitch differs
  const Eigen::Vector2d o = base_T_ee.translation().head<2>();
  const Eigen::Vector2d D = base_T_grasp.translation().head<2>();  // G - B in the base frame
  const double dist = D.norm();
  if (!(dist > std::abs(o.y()) + 1e-6)) return false;
  const double psi = std::atan2(D.y(), D.x()) - std::asin(o.y() / dist);  // relative to now
  const double drive_cm = std::cos(psi) * D.x() + std::sin(psi) * D.y() - o.x();
  if (!(drive_cm > 0.0) || drive_cm > config_.grasp.max_standoff_cm + 5.0 || std::abs(psi) > 0.5) return false;
  SetBaseGoal(psi, drive_cm, 0.0);
  arm_target_ = arm;
  return true;
}

// LIFT: arm joints that raise the grasp centre lift_cm with the base still:
// the shoulder (theta4) alone, a 1-D Newton on the height (finite-difference
// derivative; FK is cheap). The grasp centre then rises on an arc about the
// shoulder and comes a few cm back toward the robot (4.6 cm for 8 cm at the
// 30 deg-up grasp of the bottle), and the jaws pitch with it (~8 deg), which a
// lifted object does not mind. Why not the three joints for a straight-up
// move: after the straight insertion the arm is stretched (theta6 ~ 0, the
// forearm in line with the upper arm) and its roll theta5 = -+90 deg, where a
// vertical move is singular; Newton there ran theta4 to 7 rad, and damped
// least squares rolled theta5 to its limit.
bool ServoController::PlanLift(const ControllerInputs& in) {
  Eigen::Vector3d q = ArmJoints(in);
  const Eigen::Vector3d start = ForwardKinematics(ApproachJointVector(q)).translation();
  const double goal_z = start.z() + config_.lift_cm;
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
    const double t = SaturateModuleTarget(q[i], q[i], config_.arm_limits.modules[i],
                                          config_.arm_limits);
    if (std::abs(t - q[i]) > 1e-9 || !std::isfinite(q[i])) {
      std::snprintf(reason_, sizeof(reason_), "lift needs theta%d = %.2f rad, beyond its limit",
                    4 + i, q[i]);
      return false;
    }
  }
  const double rise = end.z() - start.z();
  const double drift = (end - start).head<2>().norm();
  if (std::abs(rise - config_.lift_cm) > 0.2 || drift > 10.0) {
    std::snprintf(reason_, sizeof(reason_),
                  "lift of %.1f cm unreachable (%.1f cm up, %.1f cm sideways)", config_.lift_cm,
                  rise, drift);
    return false;
  }
  arm_target_ = q;
  return true;
}

// ---------------------------------------------------------------------------
// Task handling and faults.

void ServoController::HandleTask(const ControllerInputs& in) {
  if (!in.task.fresh) return;
  const TaskInput& t = in.task;
  char why[kReasonCapacity];
  if (!ValidateTask(t, why)) {
    task_id_ = t.task_id;
    Fail("%s", why);
    return;
  }
  if (t.action == static_cast<std::int8_t>(TaskAction::kCancel)) {
    if (t.task_id == task_id_ || !task_active_) {
      task_active_ = false;
      Enter(Phase::kIdle);
    }
    return;
  }
  task_id_ = t.task_id;
  if (in.estop.engaged) {
    Fail("task rejected: e-stop engaged");
    return;
  }
  task_active_ = true;
  task_name_[0] = t.name[0];
  task_name_[1] = t.name[1];
  task_serial_ = static_cast<char>(t.serial);
  deliver_x_cm_ = t.deliver_x_cm;
  deliver_y_cm_ = t.deliver_y_cm;
  deliver_yaw_rad_ = t.deliver_yaw_rad;
  reason_[0] = '\0';
  identified_ = false;
  tracking_ = false;
  search_attempts_ = 0;
  bumper_recoveries_ = 0;
  have_target_position_ = false;
  tracked_rejected_ = false;
  memory_.Reset();
  have_aim_ = false;
  aim_index_ = -1;
  target_aim_tried_ = false;
  target_aim_returned_ = false;
  have_vantage_ = false;
  search_turn_sign_ = 1.0;
  corrections_ = 0;
  recenters_ = 0;
  snapshot_failures_ = 0;
  cam_error_cm_ = cam_error_rad_ = -1.0;
  last_seen_utime_ = -1;
  law_failing_since_ = -1;
  last_law_ = ApproachCommand{};
  // Each task starts from the driver's pose, uncalibrated: the task's delivery
  // pose is in the driver's frame, and the slip may differ from the last task's.
  odom_ = OdometryCorrector{};
  if (in.base.utime >= 0) {
    odom_.Reset({in.base.x_cm, in.base.y_cm, in.base.yaw_rad}, in.base.utime);
    base_pose_ = odom_.corrected();
    path_.Reset(Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm));
  } else {
    path_ = Breadcrumbs{};
  }
  Enter(Phase::kSearch, Stage::kPrepare);
}

// Returns false when the task just failed.
bool ServoController::CheckFaults(const ControllerInputs& in) {
  if (in.estop.engaged) {
    Fail("e-stop engaged");
    return false;
  }
  const bool preparing = phase_ == Phase::kSearch && stage_ == Stage::kPrepare;
  if (!preparing) {
    for (int i = 0; i < 3; ++i) {
      const ArmModuleInput& m = in.arm.modules[i];
      if (m.present && (m.state & kStateError)) {
        Fail("arm module %d (theta%d) error %d (%s) in %s", kModuleIds[i], 4 + i,
             m.error_code, ArmErrorName(m.error_code), PhaseName(phase_));
        return false;
      }
    }
    if (in.gripper.utime >= 0 && (in.gripper.state & kStateError)) {
      Fail("gripper error %d (%s) in %s", in.gripper.error_code,
           ArmErrorName(in.gripper.error_code), PhaseName(phase_));
      return false;
    }
    if (in.base.utime >= 0 && in.base.estopped) {
      Fail("base driver reports an e-stop");
      return false;
    }
  }
  if (in.base.utime >= 0 && in.base.motor_fault) {
    Fail("base motor fault");
    return false;
  }
  if (in.base.utime >= 0 && in.base.bumper && phase_ != Phase::kGrasp) {
    // Backing off from a contact, that side may still touch for a moment;
    // the other side touching means something is there too.
    const bool backing_off = ((phase_ == Phase::kSearch && stage_ == Stage::kBackOff) ||
                              (phase_ == Phase::kMove && stage_ == Stage::kMoveBackOff)) &&
                             in.base.bumper_rear == backoff_rear_;
    if (!(backing_off || BeginBumperRecovery(in))) {
      Fail("bumper contact in %s", PhaseName(phase_));
      return false;
    }
  }
  bool arm_missing = false;
  for (const ArmModuleInput& m : in.arm.modules) arm_missing |= !m.present;
  const bool base_stale = IsStale(now_utime_, in.base.utime, config_.max_status_age_s);
  const bool arm_stale =
      arm_missing || IsStale(now_utime_, in.arm.utime, config_.max_status_age_s);
  if (base_stale || arm_stale) {
    hold_reason_ = base_stale ? "base status stale" : "arm status stale";
    if (stale_since_utime_ < 0) stale_since_utime_ = now_utime_;
    if (Elapsed(stale_since_utime_) > config_.stale_status_fail_s) {
      Fail("%s for more than %.2f s%s", hold_reason_, config_.stale_status_fail_s,
           arm_missing ? " (a module missing from ARM_STATUS)" : "");
      return false;
    }
    return true;
  }
  stale_since_utime_ = -1;
  return true;
}

// ---------------------------------------------------------------------------
// Phases.

void ServoController::StepSearch(const ControllerInputs& in) {
  if (stage_ == Stage::kPrepare) {
    // RESET modules in error or halt, HOME unhomed ones, enable the base.
    bool ready = true;
    for (int i = 0; i < 3; ++i) {
      const ArmModuleInput& m = in.arm.modules[i];
      arm_cmd_[i] = ArmModuleCommandOutput{};
      if (m.state & (kStateError | kStateHalt)) {
        arm_cmd_[i].mode = ArmMode::kReset;
        ready = false;
      } else if (!(m.state & kStateHome)) {
        arm_cmd_[i].mode = ArmMode::kHome;
        ready = false;
      } else {
        arm_cmd_[i].mode = ArmMode::kVelocity;
      }
    }
    if (in.gripper.state & kStateError) {
      gripper_cmd_ = GripperCommandOutput{true, GripperMode::kReset, 0, 0, 0};
      ready = false;
    } else if (!(in.gripper.state & kStateHome)) {
      gripper_cmd_ = GripperCommandOutput{true, GripperMode::kHome, 0, 0, 0};
      ready = false;
    }
    if (!in.base.motors_enabled || in.base.estopped) {
      ready = false;
      if (enable_sent_utime_ < 0 || Elapsed(enable_sent_utime_) > 0.5) {
        base_mode_ = BaseMode::kEnable;
        enable_sent_utime_ = now_utime_;
      }
    }
    if (ready) {
      EnterStage(Stage::kPosture);
    } else if (StageTime() > config_.prepare_timeout_s) {
      int bad = -1;
      for (int i = 0; i < 3; ++i)
        if (in.arm.modules[i].state & kStateError) bad = i;
      if (bad >= 0) {
        Fail("arm module %d (theta%d) error %d (%s) persists after RESET", kModuleIds[bad],
             4 + bad, in.arm.modules[bad].error_code,
             ArmErrorName(in.arm.modules[bad].error_code));
      } else {
        Fail("not ready after %.0f s (arm homing, gripper or base enable)",
             config_.prepare_timeout_s);
      }
    }
    return;
  }
  if (stage_ == Stage::kPosture) {
    CommandArmRamp(config_.search_arm_rad);
    if (ArmReached(in, config_.search_arm_rad)) {
      if (config_.survey_turn && odom_.started()) {
        StartSurvey();
      } else {
        have_vantage_ = true;
        vantage_cm_ = Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm);
        EnterStage(Stage::kTurn);
      }
    }
    else if (StageTime() > config_.move_timeout_s)
      Fail("arm did not reach the search posture in %.0f s", config_.move_timeout_s);
    return;
  }
  if (stage_ == Stage::kSurvey) {
    StepSurvey(in);
    return;
  }
  if (stage_ == Stage::kBackOff) {
    CommandArmHold();
    if (TrackBaseGoal(in)) {
      if (backoff_from_approach_ || backoff_from_return_) {
        SearchOn();  // the next ring, from the vantage point (again)
        return;
      }
      if (backoff_from_survey_) {
        // Over again, the other way round, from here; its scale re-bases
        // the yaw from where the first one began, so the turn made before
        // the contact (on the raw scale so far) is corrected too.
        StartSurvey(/*keep_anchor=*/true);
        return;
      }
      EnterStage(Stage::kTurn);
    } else if (StageTime() > config_.backoff_timeout_s) {
      Fail("bumper contact in %s, and backing off %.0f cm did not finish in %.0f s",
           backoff_from_approach_ ? "APPROACH" : "SEARCH", config_.backoff_cm,
           config_.backoff_timeout_s);
    }
    return;
  }
  if (stage_ == Stage::kReturn) {
    // Back to the vantage point, the arm back in the search posture (the
    // approach moved it), ending turned toward the aim.
    CommandArmRamp(config_.search_arm_rad);
    const bool arm_ready = ArmReached(in, config_.search_arm_rad);
    if (TrackBaseGoal(in) && arm_ready) {
      SetSearchTurn(true);
      EnterStage(Stage::kTurn);
    } else if (StageTime() > config_.move_timeout_s) {
      Fail("driving back to where SEARCH began did not finish in %.0f s", config_.move_timeout_s);
    }
    return;
  }
  // kTurn: look at every fresh frame while turning in place.
  CommandArmHold();
  if (HandleArmContact(in)) return;
  if (HoldWhileBlind(in)) return;
  if (config_.resurvey_turns && config_.survey_turn) FeedResurvey(in);
  turn_accum_rad_ += std::abs(WrapAngle(base_pose_.yaw_rad - turn_prev_yaw_));
  turn_prev_yaw_ = base_pose_.yaw_rad;
  if (have_aim_ && turn_accum_rad_ > 2.0 * M_PI + 0.5) {
    // A whole revolution without the aim in view. The target's position is
    // looked for once more from the vantage point; a candidate ring is given
    // up (it was already looked for from there) and the next one taken.
    if (aim_index_ < 0 && !target_aim_returned_) {
      target_aim_returned_ = true;
      if (PlanReturnToVantage()) return;
    }
    if (aim_index_ < 0) {
      target_aim_tried_ = true;
    } else {
      memory_.MarkTried(aim_index_);
    }
    AimNext();
    if (have_aim_ && PlanReturnToVantage()) return;
    SetSearchTurn(true);
    turn_accum_rad_ = 0.0;
  }
  if (in.detections.image_utime != last_frame_utime_) {
    last_frame_utime_ = in.detections.image_utime;
    tracking_ = false;
    bool identified_now = false;
    const int i = FindTarget(in, &identified_now);
    if (i >= 0) {
      const MarkInput& m = in.detections.marks[i];
      if (identified_now && !identified_) {
        if (!IdentifyTarget(in, m)) return;
      }
      if (!identified_now && !identified_) {
        // Drive on: e2 = m00 - alpha m00* < 0 keeps the base driving (no switch
        // before the code is read; the law's switch is ignored unidentified).
        // StepApproach sets Z* so that Z_hat is the depth of a ring of
        // undecoded_diameter_mm, not the 25 cm guess scaled by 1e12.
        desired_features_.center_normalized = Eigen::Vector2d::Zero();
        desired_features_.area = kUndecodedGoalArea;
      }
      tracking_ = true;
      last_center_ = m.center_normalized;
      last_seen_utime_ = in.detections.image_utime;
      last_whole_ = RingWhollyInView(m);
      Enter(Phase::kApproach);
      StepApproach(in);
      return;
    }
  }
  if (StageTime() > config_.search_timeout_s) {
    Fail("mark %c%c%c not found in %.0f s of search%s", task_name_[0], task_name_[1],
         task_serial_, config_.search_timeout_s,
         search_attempts_ > 0 ? " (after losing it)" : "");
    return;
  }
  CommandBase(0.0, search_turn_sign_ * config_.search_w_rad_s);
}

// Turning without fresh frames is blind (perception dead or late: it
// publishes empty frames otherwise): hold still, and fail after
// search_timeout_s of it. True while holding.
bool ServoController::HoldWhileBlind(const ControllerInputs& in) {
  if (!IsStale(now_utime_, in.detections.image_utime, config_.max_detection_age_s)) return false;
  hold_reason_ = "detection stale";
  if (StageTime() > config_.search_timeout_s) {
    Fail("no detections for %.0f s of search (is perception running?)", config_.search_timeout_s);
  }
  return true;
}

void ServoController::StartSurvey(bool keep_anchor) {
  survey_.Start(odom_.raw_unwrapped_yaw());
  memory_.StartSurvey();
  have_vantage_ = true;
  vantage_cm_ = Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm);
  if (!keep_anchor) {
    survey_anchor_raw_ = odom_.raw_unwrapped_yaw();
    survey_anchor_yaw_ = base_pose_.yaw_rad;
  }
  survey_frame_utime_ = -1;
  EnterStage(Stage::kSurvey);
}

int ServoController::SurveyRingsOf(const ControllerInputs& in, SurveyRing* rings) const {
  int n = 0;
  for (int i = 0; i < in.detections.num_marks && i < kMaxMarks && n < TurnSurvey::kMaxRings; ++i) {
    const MarkInput& m = in.detections.marks[i];
    if (!(m.m00_px > 0.0) || !m.center_px.allFinite() || !m.center_normalized.allFinite()) continue;
    rings[n++] = SurveyRing{m.center_px.x(), m.center_px.y(), m.m00_px};
  }
  return n;
}

void ServoController::FeedResurvey(const ControllerInputs& in) {
  if (resurvey_stage_utime_ != stage_start_utime_ || resurvey_sign_ != search_turn_sign_) {
    resurvey_.Start(odom_.raw_unwrapped_yaw());
    resurvey_anchor_yaw_ = base_pose_.yaw_rad;
    resurvey_stage_utime_ = stage_start_utime_;
    resurvey_sign_ = search_turn_sign_;
    resurvey_frame_utime_ = -1;
  }
  if (resurvey_.done() || in.detections.image_utime == resurvey_frame_utime_) return;
  resurvey_frame_utime_ = in.detections.image_utime;
  const int n = SurveyRingsOf(in, survey_rings_.data());
  if (resurvey_.AddFrame(odom_.RawUnwrappedYawAt(in.detections.image_utime), survey_rings_.data(), n) &&
      (!yaw_scale_measured_ || resurvey_.k_yaw() > odom_.yaw_scale() + config_.resurvey_min_gain)) {
    yaw_scale_measured_ = true;
    // Re-based on this turn: its own yaw is recomputed with the new scale.
    odom_.SetYawScale(resurvey_.k_yaw(), resurvey_.start_raw_yaw(), resurvey_anchor_yaw_);
    base_pose_ = odom_.corrected();
    turn_prev_yaw_ = base_pose_.yaw_rad;
  }
}

// The survey turn (TurnSurvey): one revolution in place with the arm still,
// every fresh frame's rings fed with the odometry yaw at its capture time.
// Which marks they are does not matter here; the search proper (kTurn) starts
// afterwards on the corrected odometry, so the bearings and positions it
// remembers are not skewed by the slip.
void ServoController::StepSurvey(const ControllerInputs& in) {
  CommandArmHold();
  if (HandleArmContact(in)) return;
  if (HoldWhileBlind(in)) return;
  if (in.detections.image_utime != survey_frame_utime_) {
    survey_frame_utime_ = in.detections.image_utime;
    const double frame_raw_yaw = odom_.RawUnwrappedYawAt(in.detections.image_utime);
    const Transform base_T_cam = BaseTCam(ArmJoints(in));
    const int n = SurveyRingsOf(in, survey_rings_.data());
    for (int i = 0; i < in.detections.num_marks && i < kMaxMarks; ++i) {
      const MarkInput& m = in.detections.marks[i];
      if (!(m.m00_px > 0.0) || !m.center_px.allFinite() || !m.center_normalized.allFinite()) continue;
      // The panorama SEARCH chooses from afterwards (SearchMemory).
      const SurveySightingKind kind = MatchesTask(m.payload) ? SurveySightingKind::kTarget
                                      : m.payload.valid      ? SurveySightingKind::kOther
                                                             : SurveySightingKind::kUndecoded;
      const double diameter = kind == SurveySightingKind::kUndecoded ? config_.undecoded_diameter_mm
                              : m.payload.diameter_mm > 0.0          ? m.payload.diameter_mm
                                                                     : config_.grasp.default_diameter_mm;
      memory_.AddSurveySighting(
          kind, frame_raw_yaw,
          EstimateBaseTMark(m, base_T_cam, diameter, config_.camera).translation(),
          base_T_cam.translation().head<2>(), m.m00_px,
          m.axis_ratio < std::cos(config_.oblique_candidate_rad), m.center_normalized.x());
    }
    if (survey_.AddFrame(frame_raw_yaw, survey_rings_.data(), n)) {
      yaw_scale_measured_ = true;
      odom_.SetYawScale(survey_.k_yaw(), survey_anchor_raw_, survey_anchor_yaw_);
      base_pose_ = odom_.corrected();
      FileSurveySightings();
      return;
    }
  }
  const double raw_yaw = odom_.raw_unwrapped_yaw();
  if (survey_.exhausted(raw_yaw) || survey_.turned(raw_yaw) > config_.survey_max_turn_rad) {
    FileSurveySightings();  // no ring came round twice: the yaw scale stays 1
    return;
  }
  CommandBase(0.0, search_turn_sign_ * config_.survey_w_rad_s);
}

// Ends the survey: its rings go into the memory with the measured yaw scale,
// and SEARCH turns toward the best of them (or the target, decoded already).
void ServoController::FileSurveySightings() {
  Eigen::Vector3d target;
  if (memory_.FinishSurvey(odom_.yaw_scale(), survey_anchor_raw_, survey_anchor_yaw_,
                           Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm),
                           config_.reject_radius_cm, &target)) {
    target_odom_cm_ = target;
    have_target_position_ = true;
  }
  AimNext();
  SetSearchTurn(true);
  EnterStage(Stage::kTurn);
}

bool ServoController::RingWhollyInView(const MarkInput& mark) const {
  if (mark.flags & kFlagBorderCut) return false;
  // The ring's outer radius from its area: m00 = pi (R^2 - (0.8 R)^2).
  const double r_px = std::sqrt(std::max(0.0, mark.m00_px) / (0.36 * M_PI));
  const double margin = config_.look_border_margin * r_px;
  const CameraIntrinsics& K = config_.camera;
  return mark.center_px.x() - margin >= 0.0 && mark.center_px.y() - margin >= 0.0 &&
         mark.center_px.x() + margin <= K.width - 1 && mark.center_px.y() + margin <= K.height - 1;
}

void ServoController::BackOffFromTurnContact(bool rear) {
  // Turning in place swept a corner of the base (or the arm) into something:
  // move away from it (back off from a front contact, forward from a rear
  // one) and turn the other way.
  ++bumper_recoveries_;
  backoff_from_approach_ = false;
  backoff_from_survey_ = stage_ == Stage::kSurvey;
  backoff_from_return_ = stage_ == Stage::kReturn;
  backoff_rear_ = rear;
  search_turn_sign_ = -search_turn_sign_;
  SetBaseGoal(0.0, backoff_rear_ ? config_.backoff_cm : -config_.backoff_cm, 0.0);
  EnterStage(Stage::kBackOff);
}

bool ServoController::ArmContactWhileTurning(const ControllerInputs& in, double* deviation_rad) {
  *deviation_rad = 0.0;
  if (!(config_.arm_contact_rad > 0.0)) return false;
  const Eigen::Vector3d q = ArmJoints(in);
  if (!q.allFinite()) return false;
  if (arm_hold_stage_utime_ != stage_start_utime_) {
    // Held from where it comes to rest: an arm still braking from the
    // previous phase's motion moves by itself.
    if (!ArmAtRest(in)) return false;
    arm_hold_stage_utime_ = stage_start_utime_;
    arm_hold_ref_ = q;
    return false;
  }
  *deviation_rad = (q - arm_hold_ref_).cwiseAbs().maxCoeff();
  return *deviation_rad > config_.arm_contact_rad;
}

bool ServoController::HandleArmContact(const ControllerInputs& in) {
  double deviation_rad = 0.0;
  if (!ArmContactWhileTurning(in, &deviation_rad)) return false;
  if (bumper_recoveries_ >= config_.max_bumper_recoveries) {
    Fail("arm contact while turning in SEARCH (the held arm moved %.1f mrad) after %d recoveries",
         1e3 * deviation_rad, bumper_recoveries_);
    return true;
  }
  // The gripper leads in the search posture: a contact is in front.
  BackOffFromTurnContact(false);
  return true;
}

bool ServoController::BeginBumperRecovery(const ControllerInputs& in) {
  if (bumper_recoveries_ >= config_.max_bumper_recoveries) return false;
  const bool turning = phase_ == Phase::kSearch && (stage_ == Stage::kTurn ||
                                                    stage_ == Stage::kSurvey ||
                                                    stage_ == Stage::kReturn);
  if (turning) {
    BackOffFromTurnContact(in.base.bumper_rear);
    return true;
  }
  if (phase_ == Phase::kMove && (stage_ == Stage::kMotion || stage_ == Stage::kVerifySweep) &&
      !in.base.bumper_rear) {
    ++bumper_recoveries_;
    backoff_rear_ = false;
    SetBaseGoal(0.0, -config_.backoff_cm, 0.0);
    EnterStage(Stage::kMoveBackOff);
    return true;
  }
  if (phase_ != Phase::kApproach || identified_ || !tracking_ || in.base.bumper_rear) return false;
  ++bumper_recoveries_;
  backoff_rear_ = false;
  // Remember the ring being approached as unreachable from here: its position
  // from its last image (centre, area) at the undecoded diameter.
  blocked_ring_.center_normalized = last_center_;
  blocked_ring_.m00_px = last_m00_;
  blocked_ring_.payload = PayloadInput{};
  blocked_ring_.num_points = 0;
  Reject(in, blocked_ring_);
  tracking_ = false;
  backoff_from_approach_ = true;
  backoff_from_survey_ = false;
  backoff_from_return_ = false;
  SetBaseGoal(0.0, -config_.backoff_cm, 0.0);
  Enter(Phase::kSearch, Stage::kBackOff);
  return true;
}

void ServoController::StepApproach(const ControllerInputs& in) {
  const double age_s = Elapsed(in.detections.image_utime);
  if (in.detections.image_utime != last_frame_utime_ && in.detections.image_utime >= 0) {
    last_frame_utime_ = in.detections.image_utime;
    bool identified_now = false;
    int i = FindTarget(in, &identified_now);
    if (i >= 0 && !identified_ && !identified_now &&
        in.detections.marks[i].axis_ratio < std::cos(config_.oblique_abandon_rad)) {
      // The undecoded ring is now seen too far off its normal to be the way
      // in (oblique_candidate_rad): leave it as if it had decoded as another's.
      Reject(in, in.detections.marks[i]);
      tracked_rejected_ = true;
      i = -1;
    }
    if (i >= 0) {
      const MarkInput& m = in.detections.marks[i];
      if (identified_now && !identified_) {
        if (!IdentifyTarget(in, m)) return;
      }
      last_center_ = m.center_normalized;
      last_seen_utime_ = in.detections.image_utime;
      last_m00_ = m.m00_px;
      last_axis_ratio_ = m.axis_ratio;
      last_whole_ = RingWhollyInView(m);
    } else if (!identified_ && tracked_rejected_) {
      // The ring being approached decoded as another object's: approach the
      // largest other candidate in this frame at once, else search, turning
      // toward the last candidate seen. A rejection is not a loss (it does
      // not count toward max_search_returns).
      tracking_ = false;
      have_aim_ = false;  // any ring in this frame will do
      const int j = FindTarget(in, &identified_now);
      if (j < 0) {
        SearchOn();
        return;
      }
      const MarkInput& m = in.detections.marks[j];
      if (identified_now && !IdentifyTarget(in, m)) return;
      tracking_ = true;
      last_center_ = m.center_normalized;
      last_seen_utime_ = in.detections.image_utime;
      last_m00_ = m.m00_px;
      last_axis_ratio_ = m.axis_ratio;
      last_whole_ = RingWhollyInView(m);
    }
  }
  if (Elapsed(last_seen_utime_) > config_.lost_timeout_s) {
    ++search_attempts_;
    if (search_attempts_ > config_.max_search_returns) {
      Fail("mark lost %d times during APPROACH", search_attempts_);
      return;
    }
    SetSearchTurn(false);
    tracking_ = false;
    // An identified target is looked for where it was seen (and, failing
    // that, from the vantage point); a lost undecoded ring by any ring.
    have_aim_ = false;
    if (identified_) AimNext();
    Enter(Phase::kSearch, Stage::kTurn);
    return;
  }
  if (PhaseTime() > config_.approach_timeout_s) {
    Fail("APPROACH timed out after %.0f s", config_.approach_timeout_s);
    return;
  }
  // Safety: a detection older than max_detection_age_s stops the base.
  if (age_s > config_.max_detection_age_s) {
    hold_reason_ = "detection stale";
    CommandBase(0.0, 0.0);
    CommandArmHold();
    return;
  }
  if (!identified_ &&
      last_m00_ > config_.undecoded_max_area_fraction * config_.camera.width * config_.camera.height) {
    Fail("ring approached to %.0f px^2 but its code never decoded as %c%c%c", last_m00_,
         task_name_[0], task_name_[1], task_serial_);
    return;
  }
  ApproachFeatures current;
  current.center_normalized = last_center_;
  current.area = last_m00_;
  ApproachGains gains = config_.gains;
  if (!identified_) {
    // Z* for the placeholder m00*: Z_hat = Z* sqrt(m00*/m00) is then the depth
    // of a fronto-parallel ring of undecoded_diameter_mm with area m00.
    gains.desired_depth_cm =
        RingDepthFromAreaCm(config_.undecoded_diameter_mm, desired_features_.area, config_.camera);
  } else {
    gains.desired_depth_cm =
        config_.depth_guess_scale *
        (config_.depth_from_desired_grasp ? desired_depth_cm_ : config_.gains.desired_depth_cm);
  }
  const UnicycleApproachCommand cmd = ComputeUnicycleApproach(
      current, desired_features_, ArmJoints(in), config_.ee_T_cam, gains);
  last_law_ = cmd.law;
  if (cmd.law.status != ApproachStatus::kOk) {
    if (law_failing_since_ < 0) law_failing_since_ = now_utime_;
    if (Elapsed(law_failing_since_) > config_.law_failure_timeout_s) {
      Fail("approach law failing: %s", ToString(cmd.law.status));
      return;
    }
    CommandBase(0.0, 0.0);
    CommandArmHold();
    return;
  }
  law_failing_since_ = -1;
  // METHOD §4.1 switches on the area alone; LOOK also needs the whole mark in
  // the image (its snapshots take the mark's points), so with the ring cut by
  // the border the law goes on: e2 >= 0 drives the base back a little while
  // the arm centres the ring.
  if (identified_ && cmd.law.switch_to_grasp && last_whole_) {
    CommandBase(0.0, 0.0);
    CommandArmHold();
    snap1_.frames = 0;
    snapshot_failures_ = 0;
    Enter(Phase::kLook, Stage::kSettle1);
    return;
  }
  CommandBase(cmd.v_cm_s, cmd.w_rad_s);
  CommandArmVelocity(cmd.arm_rates_rad_s);
  qdot_ = cmd.law.qdot;
}

void ServoController::StepLook(const ControllerInputs& in) {
  CommandBase(0.0, 0.0);
  if (PhaseTime() > config_.look_timeout_s) {
    Fail("LOOK timed out after %.0f s", config_.look_timeout_s);
    return;
  }
  auto settled = [&]() {
    if (!BaseAtRest(in) || !ArmAtRest(in)) {
      rest_since_utime_ = -1;
      return false;
    }
    if (rest_since_utime_ < 0) rest_since_utime_ = now_utime_;
    return Elapsed(rest_since_utime_) >= config_.settle_s;
  };
  if (stage_ == Stage::kSettle1 || stage_ == Stage::kSettle2) {
    if (stage_ == Stage::kSettle1) CommandArmHold();
    else CommandArmRamp(arm_target_);
    if (!settled()) return;
    // Only a frame captured after the robot came to rest describes this pose.
    const std::int64_t not_before = rest_since_utime_;
    Snapshot& snap = stage_ == Stage::kSettle1 ? snap1_ : snap2_;
    if (!TakeSnapshot(in, not_before, &snap)) return;
    if (snap.count < config_.min_points) {
      snap.frames = 0;
      if (++snapshot_failures_ >= config_.snapshot_attempts) {
        Fail("LOOK: only %d identified mark points (need %d)", snap.count, config_.min_points);
        return;
      }
      rest_since_utime_ = now_utime_;  // wait for a newer frame
      return;
    }
    if (stage_ == Stage::kSettle1) {
      if (!PlanLookMove(in)) {
        Fail("LOOK: no known movement keeps the mark in view");
        return;
      }
      EnterStage(Stage::kArmMove);
      CommandArmRamp(arm_target_);
      return;
    }
    if (!PlanToPregrasp(in)) {
      char why[kReasonCapacity];
      std::memcpy(why, reason_, sizeof(why));
      Fail("%s", why);
      return;
    }
    Enter(Phase::kMove, Stage::kMotion);
    return;
  }
  // kArmMove: the known movement.
  CommandArmRamp(arm_target_);
  if (ArmReached(in, arm_target_)) {
    snap2_.frames = 0;
    // Follow the ring where the known movement put it (its code may not
    // decode from the new view).
    last_center_ = predicted_center_;
    EnterStage(Stage::kSettle2);
  }
}

void ServoController::StepMove(const ControllerInputs& in) {
  if (StageTime() > config_.move_timeout_s || PhaseTime() > config_.move_phase_timeout_s) {
    Fail("MOVE timed out after %.0f s (%.0f s in its %s)", PhaseTime(), StageTime(),
         stage_ == Stage::kMotion        ? "motion"
         : stage_ == Stage::kVerifySweep ? "sweep"
         : stage_ == Stage::kMoveBackOff ? "back-off"
                                         : "verification");
    return;
  }
  if (stage_ == Stage::kMotion) {
    const bool base_done = TrackBaseGoal(in);
    CommandArmRamp(arm_target_);
    if (base_done && ArmReached(in, arm_target_)) {
      snap_verify_.frames = 0;
      last_center_ = desired_.features.center_normalized;  // where c* sees it
      sweep_stop_ = 0;
      EnterStage(Stage::kVerifySettle);
    }
    return;
  }
  if (stage_ == Stage::kMoveBackOff) {
    // Away from what the bumper touched, the arm held; then the same pre-grasp
    // again, by the route that turns away from the table.
    CommandArmHold();
    if (!TrackBaseGoal(in)) {
      if (StageTime() > config_.backoff_timeout_s)
        Fail("bumper contact in MOVE, and backing off %.0f cm did not finish in %.0f s",
             config_.backoff_cm, config_.backoff_timeout_s);
      return;
    }
    const bool planned = PlanMotionTo(in, odom_T_ee_pre_, "pre-grasp", Route::kPreferred);
    if (!planned) {
      char why[kReasonCapacity];
      std::memcpy(why, reason_, sizeof(why));
      Fail("bumper contact in MOVE, and after backing off: %s", why);
      return;
    }
    sweep_stop_ = 0;
    EnterStage(Stage::kMotion);
    return;
  }
  if (stage_ == Stage::kVerifySweep) {
    CommandArmRamp(arm_target_);
    if (TrackBaseGoal(in)) {
      snap_verify_.frames = 0;
      rest_since_utime_ = -1;
      EnterStage(Stage::kVerifySettle);
    }
    return;
  }
  // kVerifySettle: measure the camera's error to c* from a fresh snapshot and
  // the mark's plane: from this view when the mark's printed size is known
  // (PlaneFromSnapshot), else the plane known from LOOK carried into the
  // current camera frame on odometry.
  CommandBase(0.0, 0.0);
  CommandArmRamp(arm_target_);
  if (!BaseAtRest(in) || !ArmAtRest(in)) {
    rest_since_utime_ = -1;
    return;
  }
  if (rest_since_utime_ < 0) rest_since_utime_ = now_utime_;
  if (Elapsed(rest_since_utime_) < config_.settle_s) return;
  Snapshot& snap = snap_verify_;
  if (!TakeSnapshot(in, rest_since_utime_, &snap)) {
    // Waiting for the first frame of the mark; once one came, for the rest.
    const double look_s = sweep_stop_ == 0 ? config_.verify_look_s : config_.verify_sweep_look_s;
    if (snap.frames > 0 || Elapsed(rest_since_utime_) < config_.settle_s + look_s) return;
    // The mark cut by the border: move by what its ring shows of the miss.
    if (sweep_stop_ == 0 && RecenterOnCutRing(in)) {
      EnterStage(Stage::kMotion);
      return;
    }
    // No view of the mark where c* should show it whole: the move missed by
    // more than the image's half width. Back off, then look around.
    const bool back_off = config_.verify_backoff_cm > 0.0;
    if (sweep_stop_ >= (back_off ? 1 : 0) + 2 * config_.verify_sweep_steps) {
      Fail("MOVE: the mark is not in view at the pre-grasp, nor backed off %.0f cm and turned up "
           "to %.0f deg either way (odometry yaw scale %.3f)",
           back_off ? config_.verify_backoff_cm : 0.0,
           config_.verify_sweep_steps * config_.verify_sweep_step_rad * 180.0 / M_PI,
           odom_.yaw_scale());
      return;
    }
    if (sweep_stop_ == 0) sweep_yaw0_ = base_pose_.yaw_rad;
    ++sweep_stop_;
    const int turn_stop = sweep_stop_ - (back_off ? 1 : 0);  // 0: the back-off
    if (turn_stop == 0) {
      SetBaseGoal(0.0, -config_.verify_backoff_cm, 0.0);
    } else {
      const double side = turn_stop % 2 == 1 ? 1.0 : -1.0;
      const double offset = side * ((turn_stop + 1) / 2) * config_.verify_sweep_step_rad;
      SetBaseGoal(WrapAngle(sweep_yaw0_ + offset - base_pose_.yaw_rad), 0.0, 0.0);
    }
    EnterStage(Stage::kVerifySweep);
    return;
  }
  snap.frames = 0;  // the next verification starts afresh
  sweep_stop_ = 0;
  if (snap.count < config_.min_points) {
    Enter(Phase::kGrasp, Stage::kOpen);
    return;
  }
  Plane plane;
  if (!config_.verify_plane_from_view || !PlaneFromSnapshot(snap, &plane)) {
    const Transform odom_T_cam = snap.odom_T_base *
                                 ForwardKinematics(ApproachJointVector(snap.arm)) * config_.ee_T_cam;
    plane = TransformPlane(odom_T_cam.inverse() * odom_T_cam_prime_, plane_in_cam_prime_);
  }
  Transform cam_star_T_cam;
  if (!ComputeDesiredPose(snap, plane, desired_, &cam_star_T_cam)) {
    Enter(Phase::kGrasp, Stage::kOpen);
    return;
  }
  cam_error_cm_ = cam_star_T_cam.translation().norm();
  cam_error_rad_ = RotationAngleBetween(Eigen::Matrix3d::Identity(), cam_star_T_cam.linear());
  if ((cam_error_cm_ > config_.correction_tolerance_cm ||
       cam_error_rad_ > config_.correction_tolerance_rad) &&
      corrections_ < config_.max_corrections) {
    ++corrections_;
    // Correct from this view (other styles too, if this one is out of reach).
    const GraspStyle before = desired_.style;
    if (PlanFromView(in, snap, plane)) {
      EnterStage(Stage::kMotion);
      return;
    }
    desired_.style = before;
    char why[kReasonCapacity];
    std::memcpy(why, reason_, sizeof(why));
    Fail("camera %.1f cm, %.1f deg from c* and no correction reachable: %s", cam_error_cm_,
         cam_error_rad_ * 180.0 / M_PI, why);
    return;
  }
  if (cam_error_cm_ > config_.grasp_max_error_cm) {
    Fail("camera still %.1f cm from c* after %d corrections", cam_error_cm_, corrections_);
    return;
  }
  Enter(Phase::kGrasp, Stage::kOpen);
}

void ServoController::StepGrasp(const ControllerInputs& in) {
  CommandBase(0.0, 0.0);
  if (stage_ == Stage::kOpen) {
    CommandArmRamp(arm_target_);
    gripper_cmd_ = GripperCommandOutput{true, GripperMode::kMove, desired_.open_width_cm,
                                        config_.gripper_speed_cm_s, 0.0};
    if (in.gripper.width_cm >= desired_.open_width_cm - config_.width_tolerance_cm &&
        std::abs(in.gripper.velocity_cm_s) < 0.2) {
      if (!PlanInsertion(in) && !PlanMotionTo(in, odom_T_ee_grasp_, "grasp")) {
        char why[kReasonCapacity];
        std::memcpy(why, reason_, sizeof(why));
        Fail("%s", why);
        return;
      }
      EnterStage(Stage::kInsert);
    } else if (StageTime() > config_.gripper_timeout_s) {
      Fail("gripper did not open to %.1f cm in %.0f s (at %.1f cm)", desired_.open_width_cm,
           config_.gripper_timeout_s, in.gripper.width_cm);
    }
    return;
  }
  if (stage_ == Stage::kInsert) {
    gripper_cmd_ = GripperCommandOutput{true, GripperMode::kMove, desired_.open_width_cm,
                                        config_.gripper_speed_cm_s, 0.0};
    const bool base_done = TrackBaseGoal(in);
    CommandArmRamp(arm_target_);
    if (base_done && ArmReached(in, arm_target_)) {
      grasp_arm_ = arm_target_;
      EnterStage(Stage::kClose);
    } else if (StageTime() > config_.move_timeout_s) {
      Fail("grasp insertion timed out after %.0f s", config_.move_timeout_s);
    }
    return;
  }
  // kClose.
  CommandArmRamp(arm_target_);
  gripper_cmd_ = GripperCommandOutput{true, GripperMode::kGrip, 0.0, config_.gripper_speed_cm_s,
                                      desired_.force_n};
  if (in.gripper.object_detected) {
    if (!PlanLift(in)) {
      char why[kReasonCapacity];
      std::memcpy(why, reason_, sizeof(why));
      Fail("%s", why);
      return;
    }
    Enter(Phase::kLift, Stage::kRaise);
  } else if (StageTime() > 0.5 && in.gripper.width_cm < config_.empty_width_cm) {
    Fail("gripper closed to %.1f cm without an object", in.gripper.width_cm);
  } else if (StageTime() > config_.gripper_timeout_s) {
    Fail("gripper did not report the object within %.0f s", config_.gripper_timeout_s);
  }
}

void ServoController::StepLift(const ControllerInputs& in) {
  CommandBase(0.0, 0.0);
  CommandArmRamp(arm_target_);
  gripper_cmd_ = GripperCommandOutput{true, GripperMode::kGrip, 0.0, config_.gripper_speed_cm_s,
                                      desired_.force_n};
  if (!in.gripper.object_detected) {
    Fail("object lost from the gripper during LIFT");
    return;
  }
  if (stage_ == Stage::kRaise) {
    if (ArmReached(in, arm_target_)) EnterStage(Stage::kHold);
    else if (StageTime() > config_.move_timeout_s) Fail("LIFT timed out");
    return;
  }
  if (StageTime() >= config_.hold_s) {
    const Eigen::Vector2d here(base_pose_.x_cm, base_pose_.y_cm);
    const Eigen::Vector2d goal(deliver_x_cm_, deliver_y_cm_);
    route_count_ = 0;
    if (config_.deliver_retrace) {
      route_count_ = path_.PlanRetrace(here, config_.retrace_tolerance_cm, route_.data(),
                                       static_cast<int>(route_.size()) - 1);
    }
    const Eigen::Vector2d last = route_count_ > 0 ? route_[route_count_ - 1] : here;
    if (route_count_ == 0 || (goal - last).norm() > 1.0) route_[route_count_++] = goal;
    route_next_ = 0;
    StartDeliverLeg();
    Enter(Phase::kDeliver, Stage::kDrive);
  }
}

void ServoController::StartDeliverLeg() {
  const bool last = route_next_ == route_count_ - 1;
  if (last) {
    // The delivery pose itself, to its heading, at the controller's full
    // precision: reversed to when it lies behind (a way back that is one
    // straight leg too: campaign seed 2031 trial 9 turned in place at the
    // table when this leg was driven forward); without the retrace, turned
    // toward and driven forward, as before it.
    if (config_.deliver_retrace) {
      SetBaseGoalTo(route_[route_next_], deliver_yaw_rad_, false);
      return;
    }
    const Eigen::Vector2d d = route_[route_next_] - Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm);
    const double dist = d.norm();
    const double heading = dist > 1.0 ? std::atan2(d.y(), d.x()) : base_pose_.yaw_rad;
    SetBaseGoal(WrapAngle(heading - base_pose_.yaw_rad), dist > 1.0 ? dist : 0.0,
                WrapAngle(deliver_yaw_rad_ - heading));
    return;
  }
  SetBaseGoalTo(route_[route_next_], std::numeric_limits<double>::quiet_NaN(), true);
}

void ServoController::StepDeliver(const ControllerInputs& in) {
  if (PhaseTime() > config_.deliver_timeout_s) {
    Fail("DELIVER timed out after %.0f s", config_.deliver_timeout_s);
    return;
  }
  if (stage_ == Stage::kDrive || stage_ == Stage::kLower) {
    gripper_cmd_ = GripperCommandOutput{true, GripperMode::kGrip, 0.0,
                                        config_.gripper_speed_cm_s, desired_.force_n};
    if (!in.gripper.object_detected) {
      Fail("object lost from the gripper during DELIVER");
      return;
    }
  }
  if (stage_ == Stage::kDrive) {
    CommandArmRamp(arm_target_);
    if (TrackBaseGoal(in)) {
      if (++route_next_ < route_count_) {
        StartDeliverLeg();
        return;
      }
      arm_target_ = grasp_arm_;
      EnterStage(Stage::kLower);
    }
    return;
  }
  CommandBase(0.0, 0.0);
  CommandArmRamp(arm_target_);
  if (stage_ == Stage::kLower) {
    if (ArmReached(in, arm_target_)) EnterStage(Stage::kRelease);
    return;
  }
  gripper_cmd_ = GripperCommandOutput{true, GripperMode::kMove, desired_.open_width_cm,
                                      config_.gripper_speed_cm_s, 0.0};
  if (in.gripper.width_cm >= desired_.open_width_cm - config_.width_tolerance_cm) {
    task_active_ = false;
    Enter(Phase::kDone);
  } else if (StageTime() > config_.gripper_timeout_s) {
    Fail("gripper did not release in %.0f s", config_.gripper_timeout_s);
  }
}

// ---------------------------------------------------------------------------

const ControllerOutputs& ServoController::Step(const ControllerInputs& in) {
  now_utime_ = in.now_utime;
  dt_s_ = prev_step_utime_ >= 0 && now_utime_ > prev_step_utime_
              ? std::min(static_cast<double>(now_utime_ - prev_step_utime_) / 1e6,
                         2.0 * nominal_dt_s_)
              : nominal_dt_s_;
  prev_step_utime_ = now_utime_;
  base_mode_ = BaseMode::kVelocity;
  cmd_v_cm_s_ = cmd_w_rad_s_ = 0.0;
  CommandArmHold();
  gripper_cmd_.active = false;
  qdot_.setZero();
  hold_reason_ = "";

  if (in.base.utime >= 0) odom_.Update({in.base.x_cm, in.base.y_cm, in.base.yaw_rad}, in.base.utime);
  if (odom_.started()) base_pose_ = odom_.corrected();
  HandleTask(in);
  if (task_active_ && odom_.started() && phase_ != Phase::kDeliver)
    path_.Add(Eigen::Vector2d(base_pose_.x_cm, base_pose_.y_cm));
  if (task_active_ && CheckFaults(in) && hold_reason_[0] == '\0') {
    switch (phase_) {
      case Phase::kSearch: StepSearch(in); break;
      case Phase::kApproach: StepApproach(in); break;
      case Phase::kLook: StepLook(in); break;
      case Phase::kMove: StepMove(in); break;
      case Phase::kGrasp: StepGrasp(in); break;
      case Phase::kLift: StepLift(in); break;
      case Phase::kDeliver: StepDeliver(in); break;
      default: break;
    }
  }
  Finalize(in);
  return out_;
}

void ServoController::Finalize(const ControllerInputs& in) {
  const bool estop = in.estop.engaged;
  const bool stopped = estop || phase_ == Phase::kFailed;
  const bool hold = hold_reason_[0] != '\0';
  const bool idle = !task_active_;
  if (estop) hold_reason_ = "e-stop";

  // Base.
  BaseCommandOutput& b = out_.base;
  if (stopped) {
    b = BaseCommandOutput{BaseMode::kStop, 0.0, 0.0};
  } else if (hold || idle) {
    b = BaseCommandOutput{BaseMode::kVelocity, 0.0, 0.0};
  } else if (base_mode_ != BaseMode::kVelocity) {
    b = BaseCommandOutput{base_mode_, 0.0, 0.0};
  } else {
    b.mode = BaseMode::kVelocity;
    SaturateBase(cmd_v_cm_s_, cmd_w_rad_s_, prev_v_cm_s_, prev_w_rad_s_, config_.base_limits,
                 dt_s_, &b.v_cm_s, &b.w_rad_s);
  }
  b.v_cm_s = SanitizeFinite(b.v_cm_s, &sanitized_);
  b.w_rad_s = SanitizeFinite(b.w_rad_s, &sanitized_);
  if (b.mode != BaseMode::kVelocity) b.v_cm_s = b.w_rad_s = 0.0;
  prev_v_cm_s_ = b.v_cm_s;
  prev_w_rad_s_ = b.w_rad_s;

  // Arm.
  for (int i = 0; i < 3; ++i) {
    ArmModuleCommandOutput& a = out_.arm[i];
    const ModuleLimits& lim = config_.arm_limits.modules[i];
    const double pos = in.arm.modules[i].position_rad;
    const ArmModuleCommandOutput& want = arm_cmd_[i];
    a = ArmModuleCommandOutput{};
    if (stopped) {
      a.mode = ArmMode::kHalt;
    } else if (hold || idle) {
      a.mode = ArmMode::kVelocity;  // zero: the module brakes at its own limit
    } else if (want.mode == ArmMode::kVelocity) {
      a.mode = ArmMode::kVelocity;
      a.velocity_rad_s =
          SaturateModuleVelocity(want.velocity_rad_s, prev_arm_v_[i], pos, lim, config_.arm_limits, dt_s_);
    } else if (want.mode == ArmMode::kPositionRamp) {
      a.mode = ArmMode::kPositionRamp;
      a.position_rad = SaturateModuleTarget(want.position_rad, pos, lim, config_.arm_limits);
      a.max_velocity_rad_s =
          SaturateRampVelocity(want.max_velocity_rad_s, lim, config_.arm_limits);
      a.max_acceleration_rad_s2 =
          SaturateRampAcceleration(want.max_acceleration_rad_s2, lim, config_.arm_limits);
    } else {
      a.mode = want.mode;  // RESET, HOME, HALT, NONE: no numbers
    }
    a.position_rad = SanitizeFinite(a.position_rad, &sanitized_);
    a.velocity_rad_s = SanitizeFinite(a.velocity_rad_s, &sanitized_);
    a.max_velocity_rad_s = SanitizeFinite(a.max_velocity_rad_s, &sanitized_);
    a.max_acceleration_rad_s2 = SanitizeFinite(a.max_acceleration_rad_s2, &sanitized_);
    // The next velocity command starts from what the module does now unless
    // it is already following velocity commands.
    const double measured = std::isfinite(in.arm.modules[i].velocity_rad_s)
                                ? in.arm.modules[i].velocity_rad_s : 0.0;
    prev_arm_v_[i] = a.mode == ArmMode::kVelocity && !hold && !idle ? a.velocity_rad_s : measured;
  }

  // Gripper: on change; an unchanged command is repeated (in case it was lost)
  // only every 0.5 s while the gripper shows no sign of obeying it (not in
  // motion, no object), since a MOVE or GRIP restarts its ramp from where the
  // jaws are: repeated at 10 Hz, a GRIP never built up its force (the
  // simulated PG70 reset it to ~3 N every 0.1 s and never detected the
  // bottle). HALT on an e-stop, repeated at 10 Hz.
  GripperCommandOutput g = gripper_cmd_;
  if (estop) g = GripperCommandOutput{true, GripperMode::kHalt, 0.0, 0.0, 0.0};
  g.width_cm = SanitizeFinite(g.width_cm, &sanitized_);
  g.speed_cm_s = SanitizeFinite(g.speed_cm_s, &sanitized_);
  g.force_n = SanitizeFinite(g.force_n, &sanitized_);
  if (g.active) {
    const bool changed = g.mode != gripper_last_.mode || g.width_cm != gripper_last_.width_cm ||
                         g.force_n != gripper_last_.force_n || !gripper_last_.active;
    const bool obeying = (in.gripper.state & kStateMotion) != 0 || in.gripper.object_detected;
    const bool repeat = g.mode == GripperMode::kHalt
                            ? Elapsed(gripper_sent_utime_) >= 0.1
                            : Elapsed(gripper_sent_utime_) >= 0.5 && !obeying;
    if (changed || gripper_sent_utime_ < 0 || repeat) {
      gripper_last_ = g;
      gripper_sent_utime_ = now_utime_;
    } else {
      g.active = false;
    }
  }
  out_.gripper = g;

  // Status.
  ServoStatusOutput& s = out_.status;
  s.task_id = task_id_;
  s.phase = static_cast<std::int8_t>(phase_);
  const bool law = phase_ == Phase::kApproach || phase_ == Phase::kLook;
  s.e1 = law ? last_law_.center_error : Eigen::Vector2d::Zero();
  // Before the code is read m00* is a placeholder (kUndecodedGoalArea): e2
  // and the goal are published as 0 then, not as -5e11.
  s.e2_px = law && identified_ ? last_law_.area_error : 0.0;
  s.m00_px = last_m00_;
  s.m00_goal_px = identified_ ? config_.gains.alpha * desired_features_.area : 0.0;
  s.depth_estimate_cm = last_law_.depth_estimate_cm;
  s.detection_age_ms =
      in.detections.image_utime >= 0 ? Elapsed(in.detections.image_utime) * 1e3 : -1.0;
  if (phase_ != Phase::kApproach || hold) {
    qdot_.setZero();
    qdot_[0] = b.w_rad_s;
    qdot_[1] = b.v_cm_s;
    for (int i = 0; i < 3; ++i) qdot_[3 + i] = out_.arm[i].mode == ArmMode::kVelocity
                                                   ? out_.arm[i].velocity_rad_s
                                                   : in.arm.modules[i].velocity_rad_s;
  } else {
    qdot_[0] = b.w_rad_s;
    qdot_[1] = b.v_cm_s;
    for (int i = 0; i < 3; ++i) qdot_[3 + i] = out_.arm[i].velocity_rad_s;
  }
  for (int i = 0; i < 6; ++i) s.qdot[i] = SanitizeFinite(qdot_[i], &sanitized_);
  s.e1 = Eigen::Vector2d(SanitizeFinite(s.e1.x(), &sanitized_), SanitizeFinite(s.e1.y(), &sanitized_));
  s.e2_px = SanitizeFinite(s.e2_px, &sanitized_);
  s.m00_px = SanitizeFinite(s.m00_px, &sanitized_);
  s.m00_goal_px = SanitizeFinite(s.m00_goal_px, &sanitized_);
  s.depth_estimate_cm = SanitizeFinite(s.depth_estimate_cm, &sanitized_);
  s.detection_age_ms = SanitizeFinite(s.detection_age_ms, &sanitized_);
  s.cam_error_cm = SanitizeFinite(cam_error_cm_, &sanitized_);
  s.cam_error_rad = SanitizeFinite(cam_error_rad_, &sanitized_);
  s.has_goal = identified_ && !config_.taught.enabled;
  s.mark_T_cam_goal =
      s.has_goal ? desired_.cam_star_T_mark.inverse().matrix() : Eigen::Matrix4d::Identity();
  s.search_attempts = search_attempts_;
  s.odom_yaw_scale = odom_.yaw_scale();
  if (phase_ == Phase::kFailed) std::memcpy(s.failure_reason, reason_, sizeof(reason_));
  else s.failure_reason[0] = '\0';
  s.sanitized = sanitized_;
  s.hold_reason = hold_reason_;
}

}  // namespace vsgrasp
