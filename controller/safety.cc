#include "controller/safety.h"

#include <algorithm>
#include <cmath>

#include "controller/driver_bits.h"

namespace vsgrasp {

namespace {
double Clamp(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }
bool Finite(double x) { return std::isfinite(x); }
}  // namespace

double SaturateModuleVelocity(double v_rad_s, double v_prev_rad_s, double position_rad,
                              const ModuleLimits& limits, const PowercubeLimits& config,
                              double dt_s) {
  if (!Finite(v_rad_s) || !Finite(position_rad)) return 0.0;
  if (!Finite(v_prev_rad_s)) v_prev_rad_s = 0.0;
  const double vmax = config.rate_fraction * limits.max_velocity_rad_s;
  const double amax = config.rate_fraction * limits.max_acceleration_rad_s2;
  double v = Clamp(v_rad_s, -vmax, vmax);
  if (dt_s > 0.0 && Finite(dt_s)) {
    const double dv = amax * dt_s;
    v = Clamp(v, v_prev_rad_s - dv, v_prev_rad_s + dv);
  }
  // Braking bound: from speed v the module needs v^2 / (2 a) to stop, so the
  // speed toward a limit d away is at most sqrt(2 a d).
  const double lo = limits.min_position_rad + config.position_margin_rad;
  const double hi = limits.max_position_rad - config.position_margin_rad;
  const double up_room = std::max(0.0, hi - position_rad);
  const double down_room = std::max(0.0, position_rad - lo);
  v = std::min(v, std::sqrt(2.0 * amax * up_room));
  v = std::max(v, -std::sqrt(2.0 * amax * down_room));
  return v;
}

double SaturateModuleTarget(double target_rad, double position_rad, const ModuleLimits& limits,
                            const PowercubeLimits& config) {
  const double lo = limits.min_position_rad + config.position_margin_rad;
  const double hi = limits.max_position_rad - config.position_margin_rad;
  if (!Finite(target_rad)) target_rad = Finite(position_rad) ? position_rad : 0.0;
  return Clamp(target_rad, lo, hi);
}

double SaturateRampVelocity(double requested_rad_s, const ModuleLimits& limits,
                            const PowercubeLimits& config) {
  const double vmax = config.rate_fraction * limits.max_velocity_rad_s;
  if (!Finite(requested_rad_s) || requested_rad_s <= 0.0) return vmax;
  return std::min(requested_rad_s, vmax);
}

double SaturateRampAcceleration(double requested_rad_s2, const ModuleLimits& limits,
                                const PowercubeLimits& config) {
  const double amax = config.rate_fraction * limits.max_acceleration_rad_s2;
  if (!Finite(requested_rad_s2) || requested_rad_s2 <= 0.0) return amax;
  return std::min(requested_rad_s2, amax);
}

void SaturateBase(double v_cm_s, double w_rad_s, double v_prev_cm_s, double w_prev_rad_s,
                  const BaseLimits& limits, double dt_s, double* v_out_cm_s, double* w_out_rad_s) {
  double v = Finite(v_cm_s) ? Clamp(v_cm_s, -limits.max_v_cm_s, limits.max_v_cm_s) : 0.0;
  double w = Finite(w_rad_s) ? Clamp(w_rad_s, -limits.max_w_rad_s, limits.max_w_rad_s) : 0.0;
  if (!Finite(v_prev_cm_s)) v_prev_cm_s = 0.0;
  if (!Finite(w_prev_rad_s)) w_prev_rad_s = 0.0;
  if (dt_s > 0.0 && Finite(dt_s)) {
    v = Clamp(v, v_prev_cm_s - limits.max_acc_cm_s2 * dt_s,
              v_prev_cm_s + limits.max_acc_cm_s2 * dt_s);
    w = Clamp(w, w_prev_rad_s - limits.max_wacc_rad_s2 * dt_s,
              w_prev_rad_s + limits.max_wacc_rad_s2 * dt_s);
  }
  *v_out_cm_s = v;
  *w_out_rad_s = w;
}

namespace {

void LimitBase(const MotionCommands& requested, const OutputGate& gate,
               const BaseLimits& base_limits, double dt_s, SafetyLimitsMemory* memory,
               BaseCommandOutput* out) {
  std::int64_t* sanitized = &memory->sanitized;
  BaseCommandOutput& b = *out;
  if (gate.stopped) {
    b = BaseCommandOutput{BaseMode::kStop, 0.0, 0.0};
  } else if (gate.hold || gate.idle) {
    b = BaseCommandOutput{BaseMode::kVelocity, 0.0, 0.0};
  } else if (requested.base_mode != BaseMode::kVelocity) {
    b = BaseCommandOutput{requested.base_mode, 0.0, 0.0};
  } else {
    b.mode = BaseMode::kVelocity;
    SaturateBase(requested.v_cm_s, requested.w_rad_s, memory->prev_v_cm_s, memory->prev_w_rad_s,
                 base_limits, dt_s, &b.v_cm_s, &b.w_rad_s);
  }
  b.v_cm_s = SanitizeFinite(b.v_cm_s, sanitized);
  b.w_rad_s = SanitizeFinite(b.w_rad_s, sanitized);
  if (b.mode != BaseMode::kVelocity) b.v_cm_s = b.w_rad_s = 0.0;
  memory->prev_v_cm_s = b.v_cm_s;
  memory->prev_w_rad_s = b.w_rad_s;
}

void LimitArmModule(const ArmModuleInput& module, const ArmModuleCommandOutput& want,
                    const ModuleLimits& lim, const PowercubeLimits& arm_limits,
                    const OutputGate& gate, double dt_s, double* prev_v_rad_s,
                    std::int64_t* sanitized, ArmModuleCommandOutput* out) {
  ArmModuleCommandOutput& a = *out;
  const double pos = module.position_rad;
  a = ArmModuleCommandOutput{};
  if (gate.stopped) {
    a.mode = ArmMode::kHalt;
  } else if (gate.hold || gate.idle) {
    a.mode = ArmMode::kVelocity;  // zero: the module brakes at its own limit
  } else if (want.mode == ArmMode::kVelocity) {
    a.mode = ArmMode::kVelocity;
    a.velocity_rad_s =
        SaturateModuleVelocity(want.velocity_rad_s, *prev_v_rad_s, pos, lim, arm_limits, dt_s);
  } else if (want.mode == ArmMode::kPositionRamp) {
    a.mode = ArmMode::kPositionRamp;
    a.position_rad = SaturateModuleTarget(want.position_rad, pos, lim, arm_limits);
    a.max_velocity_rad_s = SaturateRampVelocity(want.max_velocity_rad_s, lim, arm_limits);
    a.max_acceleration_rad_s2 =
        SaturateRampAcceleration(want.max_acceleration_rad_s2, lim, arm_limits);
  } else {
    a.mode = want.mode;  // RESET, HOME, HALT, NONE: no numbers
  }
  a.position_rad = SanitizeFinite(a.position_rad, sanitized);
  a.velocity_rad_s = SanitizeFinite(a.velocity_rad_s, sanitized);
  a.max_velocity_rad_s = SanitizeFinite(a.max_velocity_rad_s, sanitized);
  a.max_acceleration_rad_s2 = SanitizeFinite(a.max_acceleration_rad_s2, sanitized);
  // The next velocity command starts from what the module does now unless
  // it is already following velocity commands.
  const double measured = std::isfinite(module.velocity_rad_s) ? module.velocity_rad_s : 0.0;
  *prev_v_rad_s =
      a.mode == ArmMode::kVelocity && !gate.hold && !gate.idle ? a.velocity_rad_s : measured;
}

void GateGripper(const GripperStatusInput& gripper, const GripperCommandOutput& requested,
                 const OutputGate& gate, std::int64_t now_utime, SafetyLimitsMemory* memory,
                 GripperCommandOutput* out) {
  std::int64_t* sanitized = &memory->sanitized;
  GripperCommandOutput g = requested;
  if (gate.estop) g = GripperCommandOutput{true, GripperMode::kHalt, 0.0, 0.0, 0.0};
  g.width_cm = SanitizeFinite(g.width_cm, sanitized);
  g.speed_cm_s = SanitizeFinite(g.speed_cm_s, sanitized);
  g.force_n = SanitizeFinite(g.force_n, sanitized);
  if (g.active) {
    const GripperCommandOutput& last = memory->gripper_last;
    const bool changed = g.mode != last.mode || g.width_cm != last.width_cm ||
                         g.force_n != last.force_n || !last.active;
    const bool obeying = (gripper.state & kModuleStateMotion) != 0 || gripper.object_detected;
    const double since_sent_s = static_cast<double>(now_utime - memory->gripper_sent_utime) * 1e-6;
    const bool repeat =
        g.mode == GripperMode::kHalt ? since_sent_s >= 0.1 : since_sent_s >= 0.5 && !obeying;
    if (changed || memory->gripper_sent_utime < 0 || repeat) {
      memory->gripper_last = g;
      memory->gripper_sent_utime = now_utime;
    } else {
      g.active = false;
    }
  }
  *out = g;
}

}  // namespace

void ApplySafetyLimits(const ControllerInputs& in, const MotionCommands& requested,
                       const OutputGate& gate, const PowercubeLimits& arm_limits,
                       const BaseLimits& base_limits, double dt_s, std::int64_t now_utime,
                       SafetyLimitsMemory* memory, ControllerOutputs* out) {
  LimitBase(requested, gate, base_limits, dt_s, memory, &out->base);
  for (int i = 0; i < 3; ++i) {
    LimitArmModule(in.arm.modules[i], requested.arm[i], arm_limits.modules[i], arm_limits, gate,
                   dt_s, &memory->prev_arm_v_rad_s[i], &memory->sanitized, &out->arm[i]);
  }
  GateGripper(in.gripper, requested.gripper, gate, now_utime, memory, &out->gripper);
}

}  // namespace vsgrasp
