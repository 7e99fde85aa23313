#include "controller/safety.h"

#include <algorithm>
#include <cmath>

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

double SaturateModuleTarget(double target_rad, double position_rad,
                            const ModuleLimits& limits, const PowercubeLimits& config) {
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
                  const BaseLimits& limits, double dt_s, double* v_out_cm_s,
                  double* w_out_rad_s) {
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

}  // namespace vsgrasp
