#include "simulator/base_driver.h"

#include <algorithm>
#include <cmath>

#include "common/base/assert.h"
#include "common/math/rotation.h"

namespace vsgrasp::sim {
namespace {

double Toward(double value, double target, double max_change) {
  return value + std::clamp(target - value, -max_change, max_change);
}

}  // namespace

BaseDriver::BaseDriver(const BaseLimits& limits) : limits_(limits) {
  VSGRASP_THROW_UNLESS(limits.max_v_m_s > 0 && limits.max_w_rad_s > 0 && limits.max_acc_m_s2 > 0 &&
                       limits.max_wacc_rad_s2 > 0 && limits.watchdog_s > 0);
}

CommandStatus BaseDriver::CommandVelocity(double v_m_s, double w_rad_s, double now_s) {
  if (!std::isfinite(v_m_s) || !std::isfinite(w_rad_s)) return CommandStatus::kRejectedNonFinite;
  if (!enabled_ || estopped_) return CommandStatus::kIgnoredInState;
  v_target_ = std::clamp(v_m_s, -limits_.max_v_m_s, limits_.max_v_m_s);
  w_target_ = std::clamp(w_rad_s, -limits_.max_w_rad_s, limits_.max_w_rad_s);
  last_command_s_ = now_s;
  watchdog_stopped_ = false;
  return CommandStatus::kAccepted;
}

CommandStatus BaseDriver::CommandStop(double now_s) {
  v_target_ = w_target_ = 0;
  last_command_s_ = now_s;
  watchdog_stopped_ = false;
  return CommandStatus::kAccepted;
}

CommandStatus BaseDriver::CommandEnable(double now_s) {
  enabled_ = true;
  estopped_ = false;
  return CommandStop(now_s);
}

void BaseDriver::CommandDisable() {
  enabled_ = false;
  v_target_ = w_target_ = 0;
}

void BaseDriver::EStop() {
  estopped_ = true;
  v_target_ = w_target_ = 0;
}

void BaseDriver::Step(double now_s, double dt_s) {
  VSGRASP_DEMAND(dt_s > 0);
  if (last_command_s_ < 0 || now_s - last_command_s_ >= limits_.watchdog_s) {
    watchdog_stopped_ = true;
  }
  if (watchdog_stopped_ || !enabled_ || estopped_) v_target_ = w_target_ = 0;
  const double v0 = v_, w0 = w_;
  v_ = Toward(v_, v_target_, limits_.max_acc_m_s2 * dt_s);
  w_ = Toward(w_, w_target_, limits_.max_wacc_rad_s2 * dt_s);
  // Odometry from the track speeds, midpoint rule over the period.
  const double v_mid = 0.5 * (v0 + v_), w_mid = 0.5 * (w0 + w_);
  const double heading = yaw_ + 0.5 * w_mid * dt_s;
  x_ += v_mid * std::cos(heading) * dt_s;
  y_ += v_mid * std::sin(heading) * dt_s;
  yaw_ = WrapAngle(yaw_ + w_mid * dt_s);
}

int32_t BaseDriver::flags() const {
  int32_t f = 0;
  if (enabled_) f |= BaseFlags::kMotorsEnabled;
  if (watchdog_stopped_) f |= BaseFlags::kWatchdogStopped;
  if (estopped_) f |= BaseFlags::kEstopped;
  if (bumper_front_) f |= BaseFlags::kBumperFront;
  if (bumper_rear_) f |= BaseFlags::kBumperRear;
  return f;
}

}  // namespace vsgrasp::sim
