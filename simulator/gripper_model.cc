#include "simulator/gripper_model.h"

#include <algorithm>
#include <cmath>

#include "common/base/assert.h"
#include "simulator/powercube_module.h"

namespace vsgrasp::sim {
namespace {
constexpr double kStallSpeed_m_s = 0.001;
constexpr double kStallTime_s = 0.05;
}  // namespace

GripperModel::GripperModel(const GripperLimits& limits, double width_m)
    : limits_(limits), target_(width_m), setpoint_(width_m), measured_width_(width_m) {
  VSGRASP_THROW_UNLESS(limits.max_width_m > 0 && limits.max_speed_m_s > 0 &&
                       limits.max_force_n > 0);
  force_limit_ = limits_.move_force_n;
}

GripperCommandStatus GripperModel::Move(double width_m, double speed_m_s) {
  if (!std::isfinite(width_m) || !std::isfinite(speed_m_s))
    return GripperCommandStatus::kRejectedNonFinite;
  if (width_m < 0 || width_m > limits_.max_width_m || speed_m_s < 0)
    return GripperCommandStatus::kRejectedInvalid;
  if (halted_) return GripperCommandStatus::kIgnoredInError;
  mode_ = Mode::kMove;
  setpoint_ = measured_width_;  // a new motion starts where the jaws are
  target_ = width_m;
  speed_ = speed_m_s > 0 ? std::min(speed_m_s, limits_.max_speed_m_s) : limits_.default_speed_m_s;
  force_limit_ = limits_.move_force_n;
  ramp_end_ = false;
  object_detected_ = false;
  stall_s_ = 0;
  return GripperCommandStatus::kAccepted;
}

GripperCommandStatus GripperModel::Grip(double force_n, double speed_m_s) {
  if (!std::isfinite(force_n) || !std::isfinite(speed_m_s))
    return GripperCommandStatus::kRejectedNonFinite;
  if (force_n <= 0 || force_n > limits_.max_force_n || speed_m_s < 0)
    return GripperCommandStatus::kRejectedInvalid;
  if (halted_) return GripperCommandStatus::kIgnoredInError;
  mode_ = Mode::kGrip;
  setpoint_ = measured_width_;
  target_ = 0;
  speed_ = speed_m_s > 0 ? std::min(speed_m_s, limits_.max_speed_m_s) : limits_.default_speed_m_s;
  force_limit_ = force_n;
  ramp_end_ = false;
  object_detected_ = false;
  stall_s_ = 0;
  return GripperCommandStatus::kAccepted;
}

GripperCommandStatus GripperModel::Halt() {
  halted_ = true;
  mode_ = Mode::kIdle;
  return GripperCommandStatus::kAccepted;
}

GripperCommandStatus GripperModel::Reset() {
  halted_ = false;
  return GripperCommandStatus::kAccepted;
}

GripperCommandStatus GripperModel::Home() {
  if (halted_) return GripperCommandStatus::kIgnoredInError;
  const GripperCommandStatus s = Move(limits_.max_width_m, limits_.default_speed_m_s);
  homed_ = true;
  return s;
}

GripperServo GripperModel::Step(double dt_s, double measured_width_m, double measured_rate_m_s,
                                double motor_force_n) {
  VSGRASP_DEMAND(dt_s > 0);
  force_n_ = std::abs(motor_force_n);
  measured_width_ = measured_width_m;
  GripperServo out;
  out.force_limit_n = force_limit_;
  if (mode_ == Mode::kIdle) {
    // Hold: in HALT or after a move, keep the width where it is (a blocked GRIP keeps
    // squeezing: its setpoint stays closed).
    out.width_m = setpoint_;
    return out;
  }
  // The setpoint runs toward the target at the commanded speed; when the jaws are
  // blocked it runs ahead and the servo saturates at the force limit.
  const double step = speed_ * dt_s;
  const double previous = setpoint_;
  setpoint_ += std::clamp(target_ - setpoint_, -step, step);
  out.width_m = setpoint_;
  out.width_rate_m_s = (setpoint_ - previous) / dt_s;
  const bool stalled = std::abs(measured_rate_m_s) < kStallSpeed_m_s &&
                       std::abs(measured_width_m - setpoint_) > 0.001;
  stall_s_ = stalled ? stall_s_ + dt_s : 0;
  const bool at_target = std::abs(measured_width_m - target_) < 0.0005 &&
                         std::abs(measured_rate_m_s) < kStallSpeed_m_s;
  if (mode_ == Mode::kGrip) {
    if (stall_s_ >= kStallTime_s && force_n_ >= 0.9 * force_limit_ &&
        measured_width_m > limits_.min_object_width_m) {
      object_detected_ = true;
      ramp_end_ = true;
      setpoint_ = target_;  // keep squeezing with the force limit
      mode_ = Mode::kIdle;
    } else if (at_target) {
      ramp_end_ = true;  // closed on nothing
      mode_ = Mode::kIdle;
    }
  } else if (at_target || stall_s_ >= kStallTime_s) {
    // MOVE ends at the target or at an obstacle (then holds where it stopped).
    if (!at_target) setpoint_ = measured_width_m;
    ramp_end_ = true;
    mode_ = Mode::kIdle;
  }
  return out;
}

int32_t GripperModel::state() const {
  int32_t s = 0;
  if (homed_) s |= M5State::kHome;
  if (halted_) s |= M5State::kHalt;
  if (mode_ != Mode::kIdle) s |= M5State::kMotion;
  if (ramp_end_) s |= M5State::kRampEnd;
  return s;
}

}  // namespace vsgrasp::sim
