#include "simulator/powercube_module.h"

#include <algorithm>
#include <cmath>

#include "common/base/assert.h"

namespace vsgrasp::sim {

PowercubeModule::PowercubeModule(const ModuleLimits& limits, double position_rad, bool homed)
    : limits_(limits), homed_(homed), pos_(position_rad), target_(position_rad) {
  VSGRASP_THROW_UNLESS(limits.soft_min_rad < limits.soft_max_rad && limits.max_velocity_rad_s > 0 &&
                       limits.max_acceleration_rad_s2 > 0 && limits.tow_limit_rad > 0 &&
                       limits.watchdog_s > 0);
}

void PowercubeModule::EnterError(ModuleError error, int32_t extra_bits,
                                 double measured_position_rad) {
  error_ = error;
  error_bits_ |= extra_bits;
  // Stop: decelerate at the maximum rate from the current setpoint (or, on a
  // tracking error, hold where the joint really is).
  if (error == ModuleError::kTracking) {
    pos_ = measured_position_rad;
    vel_ = 0;
  }
  mode_ = Mode::kStopping;
  homing_ = false;
}

ModuleCommandStatus PowercubeModule::Reset(double) {
  error_ = ModuleError::kNone;
  error_bits_ = 0;
  halted_ = false;
  brake_ = false;
  if (mode_ != Mode::kStopping) mode_ = Mode::kIdle;
  return ModuleCommandStatus::kAccepted;
}

ModuleCommandStatus PowercubeModule::Home(double now_s) {
  if (error_ != ModuleError::kNone || halted_) return ModuleCommandStatus::kIgnoredInError;
  homing_ = true;
  const double v = 0.5 * limits_.max_velocity_rad_s;
  target_ = limits_.home_position_rad;
  ramp_v_ = v;
  ramp_a_ = limits_.max_acceleration_rad_s2;
  mode_ = Mode::kRamp;
  brake_ = false;
  ramp_end_ = false;
  (void)now_s;
  return ModuleCommandStatus::kAccepted;
}

ModuleCommandStatus PowercubeModule::Halt(double) {
  halted_ = true;
  mode_ = Mode::kStopping;
  homing_ = false;
  return ModuleCommandStatus::kAccepted;
}

ModuleCommandStatus PowercubeModule::MoveRamp(double target_rad, double ramp_velocity_rad_s,
                                              double ramp_acceleration_rad_s2, double now_s) {
  if (!std::isfinite(target_rad) || !std::isfinite(ramp_velocity_rad_s) ||
      !std::isfinite(ramp_acceleration_rad_s2)) {
    return ModuleCommandStatus::kRejectedNonFinite;
  }
  if (error_ != ModuleError::kNone || halted_) return ModuleCommandStatus::kIgnoredInError;
  if (!homed_) {
    EnterError(ModuleError::kNotHomed, 0, pos_);
    return ModuleCommandStatus::kEnteredError;
  }
  if (target_rad < limits_.soft_min_rad || target_rad > limits_.soft_max_rad) {
    EnterError(ModuleError::kPositionLimit, M5State::kBeyondSoft, pos_);
    return ModuleCommandStatus::kEnteredError;
  }
  target_ = target_rad;
  ramp_v_ = ramp_velocity_rad_s > 0 ? std::min(ramp_velocity_rad_s, limits_.max_velocity_rad_s)
                                    : limits_.max_velocity_rad_s;
  ramp_a_ = ramp_acceleration_rad_s2 > 0
                ? std::min(ramp_acceleration_rad_s2, limits_.max_acceleration_rad_s2)
                : limits_.max_acceleration_rad_s2;
  mode_ = Mode::kRamp;
  brake_ = false;
  ramp_end_ = false;
  (void)now_s;
  return ModuleCommandStatus::kAccepted;
}

ModuleCommandStatus PowercubeModule::MoveVelocity(double velocity_rad_s, double now_s) {
  if (!std::isfinite(velocity_rad_s)) return ModuleCommandStatus::kRejectedNonFinite;
  if (error_ != ModuleError::kNone || halted_) return ModuleCommandStatus::kIgnoredInError;
  if (!homed_) {
    EnterError(ModuleError::kNotHomed, 0, pos_);
    return ModuleCommandStatus::kEnteredError;
  }
  if (std::abs(velocity_rad_s) > limits_.max_velocity_rad_s) {
    EnterError(ModuleError::kVelocityLimit, 0, pos_);
    return ModuleCommandStatus::kEnteredError;
  }
  velocity_target_ = velocity_rad_s;
  last_velocity_command_s_ = now_s;
  mode_ = Mode::kVelocity;
  brake_ = false;
  ramp_end_ = false;
  return ModuleCommandStatus::kAccepted;
}

ModuleCommandStatus PowercubeModule::MoveStep(double target_rad, double time_s, double now_s) {
  if (!std::isfinite(target_rad) || !std::isfinite(time_s))
    return ModuleCommandStatus::kRejectedNonFinite;
  if (error_ != ModuleError::kNone || halted_) return ModuleCommandStatus::kIgnoredInError;
  if (!homed_) {
    EnterError(ModuleError::kNotHomed, 0, pos_);
    return ModuleCommandStatus::kEnteredError;
  }
  if (target_rad < limits_.soft_min_rad || target_rad > limits_.soft_max_rad) {
    EnterError(ModuleError::kPositionLimit, M5State::kBeyondSoft, pos_);
    return ModuleCommandStatus::kEnteredError;
  }
  const double distance = std::abs(target_rad - pos_);
  const double wanted = time_s > 0 ? distance / time_s : limits_.max_velocity_rad_s;
  step_limited_ = wanted > limits_.max_velocity_rad_s;
  step_v_ = std::copysign(std::min(wanted, limits_.max_velocity_rad_s), target_rad - pos_);
  target_ = target_rad;
  // A zero distance leaves ramp_v_ 0: the ramp ends on its first step (at the target).
  ramp_v_ = std::abs(step_v_);
  ramp_a_ = limits_.max_acceleration_rad_s2;
  mode_ = Mode::kRamp;
  brake_ = false;
  ramp_end_ = false;
  (void)now_s;
  return ModuleCommandStatus::kAccepted;
}

void PowercubeModule::WatchdogExpired() {
  if (error_ == ModuleError::kNone) EnterError(ModuleError::kWatchdog, 0, pos_);
}

void PowercubeModule::InjectError() { EnterError(ModuleError::kInjected, 0, pos_); }

void PowercubeModule::Step(double now_s, double dt_s, double measured_position_rad) {
  VSGRASP_DEMAND(dt_s > 0);
  const double a_max = limits_.max_acceleration_rad_s2;
  const double dv = a_max * dt_s;
  ramp_phase_ = 0;

  if (mode_ == Mode::kVelocity && now_s - last_velocity_command_s_ > limits_.watchdog_s) {
    EnterError(ModuleError::kWatchdog, 0, measured_position_rad);
  }
  if (error_ == ModuleError::kNone &&
      std::abs(pos_ - measured_position_rad) > limits_.tow_limit_rad) {
    EnterError(ModuleError::kTracking, M5State::kTowError, measured_position_rad);
  }
  const double v0 = vel_;  // after the checks: an error may have reset the setpoint

  switch (mode_) {
    case Mode::kIdle:
      vel_ = 0;
      break;
    case Mode::kStopping:
      vel_ = vel_ > 0 ? std::max(0.0, vel_ - dv) : std::min(0.0, vel_ + dv);
      pos_ += 0.5 * (v0 + vel_) * dt_s;
      if (vel_ == 0.0) {
        mode_ = Mode::kIdle;
        brake_ = true;
      }
      break;
    case Mode::kVelocity: {
      vel_ = v0 + std::clamp(velocity_target_ - v0, -dv, dv);
      pos_ += 0.5 * (v0 + vel_) * dt_s;
      break;
    }
    case Mode::kRamp: {
      // Online trapezoid: aim at the largest speed from which the ramp deceleration
      // still stops at the target, v* = sign(d) min(v_ramp, sqrt(2 a d)), and change
      // the speed toward it by at most a dt. Exact trapezoid timing up to one period;
      // a target changed mid-move re-plans from the current state.
      const double a = ramp_a_, d = target_ - pos_;
      const double step_dv = a * dt_s;
      if (std::abs(d) <= 0.5 * step_dv * dt_s && std::abs(v0) <= step_dv) {
        pos_ = target_;
        vel_ = 0;
        mode_ = Mode::kIdle;
        ramp_end_ = true;
        if (homing_) {
          homed_ = true;
          homing_ = false;
        }
        break;
      }
      // Distance left after this period's travel at the current speed decides braking.
      const double d_after = d - v0 * dt_s;
      double v_star =
          std::copysign(std::min(ramp_v_, std::sqrt(2.0 * a * std::abs(d_after))), d_after);
      if (d_after * d < 0) v_star = 0;  // would pass the target this period: stop at it
      vel_ = v0 + std::clamp(v_star - v0, -step_dv, step_dv);
      double next = pos_ + 0.5 * (v0 + vel_) * dt_s;
      if ((target_ - next) * d < 0) next = target_;  // never overshoot the target
      pos_ = next;
      if (std::abs(vel_) > std::abs(v0) + 1e-12) {
        ramp_phase_ = M5State::kRampAcc;
      } else if (std::abs(std::abs(vel_) - ramp_v_) < 1e-9) {
        ramp_phase_ = M5State::kRampSteady;
      } else {
        ramp_phase_ = M5State::kRampDec;
      }
      break;
    }
  }

  // Soft limits bound every motion: reaching one stops the setpoint there, in error.
  if (pos_ > limits_.soft_max_rad || pos_ < limits_.soft_min_rad) {
    pos_ = std::clamp(pos_, limits_.soft_min_rad, limits_.soft_max_rad);
    vel_ = 0;
    if (error_ == ModuleError::kNone)
      EnterError(ModuleError::kPositionLimit, M5State::kBeyondSoft, pos_);
    mode_ = Mode::kIdle;
    brake_ = true;
  }
}

int32_t PowercubeModule::state() const {
  int32_t s = error_bits_ | ramp_phase_;
  if (error_ != ModuleError::kNone) s |= M5State::kError;
  if (homed_) s |= M5State::kHome;
  if (halted_ || error_ != ModuleError::kNone) s |= M5State::kHalt;
  if (brake_) s |= M5State::kBrakeActive;
  if (vel_ != 0.0 || mode_ == Mode::kRamp) s |= M5State::kMotion;
  if (ramp_end_) s |= M5State::kRampEnd;
  return s;
}

}  // namespace vsgrasp::sim
