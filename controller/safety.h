#pragma once

// Safety layer of the controller: every command passes through here on its way
// out (ApplySafetyLimits, once per cycle after the phase logic), so no phase
// can command a joint past its position, velocity or acceleration limit, an
// e-stop or a failed task stops everything the very cycle it happens, and no
// NaN or infinity ever reaches a driver.
//
// Pure, allocation-free functions; none throws. Units: rad, rad/s, rad/s^2 for
// the arm; cm, cm/s, cm/s^2 and rad/s, rad/s^2 for the base (the math core's
// units; the shell converts to SI).

#include <array>
#include <cmath>
#include <cstdint>

#include "controller/controller_io.h"

namespace vsgrasp {

/// One PowerCube module's limits. The defaults of PowercubeLimits below are the
/// simulated arm's (simulator/models/robot.xml, <custom>: arm_soft_min/max,
/// arm_max_vel, arm_max_acc), which follow HARDWARE.md's "up to about 2 rad/s,
/// a few rad/s^2". The real limits are read from each module; put them here.
struct ModuleLimits {
  double min_position_rad = -2.0;
  double max_position_rad = 2.0;
  double max_velocity_rad_s = 1.5;
  double max_acceleration_rad_s2 = 3.0;
};

/// Limits of the three controlled modules (theta4, theta5, theta6 = M5 ids 2,
/// 3, 4), plus how far inside them the controller stays. A module that is
/// commanded beyond its own limit goes into error and halts until a RESET
/// (arm_command_t), so the controller keeps a margin below every limit.
struct PowercubeLimits {
  std::array<ModuleLimits, 3> modules = {{
      {-2.0, 2.0, 1.5, 3.0},  // theta4 (id 2)
      {-2.9, 2.9, 2.0, 4.0},  // theta5 (id 3)
      {-2.0, 2.0, 2.0, 4.0},  // theta6 (id 4)
  }};
  /// Positions are kept this far inside [min, max].
  double position_margin_rad = 0.05;
  /// Velocities and accelerations are kept at this fraction of the maximum.
  double rate_fraction = 0.8;
};

/// Base drive limits [assumed, as robot.xml's base_max_*]. The controller's
/// own limits, kept below the driver's (0.6 m/s, 1.5 rad/s, 0.8 m/s^2, 3 rad/s^2).
struct BaseLimits {
  double max_v_cm_s = 30.0;
  double max_w_rad_s = 1.0;
  double max_acc_cm_s2 = 50.0;
  double max_wacc_rad_s2 = 2.0;
};

/// Saturates one module's velocity command for a cycle of dt_s seconds:
///   1. |v| <= rate_fraction * max_velocity;
///   2. |v - v_prev| <= rate_fraction * max_acceleration * dt (acceleration);
///   3. position: with the margin-reduced range [lo, hi] and a = rate_fraction *
///      max_acceleration, v toward a limit is at most sqrt(2 a d) (d the distance
///      left), so the module can always brake before the limit; at or past a
///      limit no velocity further out is allowed.
/// The braking bound (3) wins over the acceleration bound (2): stopping before a
/// limit is the point. A non-finite v or position gives 0.
double SaturateModuleVelocity(double v_rad_s, double v_prev_rad_s, double position_rad,
                              const ModuleLimits& limits, const PowercubeLimits& config,
                              double dt_s);

/// Clamps a position-ramp target into the margin-reduced range; a non-finite
/// target gives the current position (or 0 if that too is not finite).
double SaturateModuleTarget(double target_rad, double position_rad, const ModuleLimits& limits,
                            const PowercubeLimits& config);

/// The ramp velocity and acceleration for a module's position ramp: the
/// requested ones clamped to rate_fraction of the module's maxima (<= 0 or
/// non-finite requests give those maxima).
double SaturateRampVelocity(double requested_rad_s, const ModuleLimits& limits,
                            const PowercubeLimits& config);
double SaturateRampAcceleration(double requested_rad_s2, const ModuleLimits& limits,
                                const PowercubeLimits& config);

/// Saturates a base (v, w) command: magnitude limits, then acceleration limits
/// relative to the previous command. Non-finite inputs give 0.
void SaturateBase(double v_cm_s, double w_rad_s, double v_prev_cm_s, double w_prev_rad_s,
                  const BaseLimits& limits, double dt_s, double* v_out_cm_s, double* w_out_rad_s);

/// The last line of defence: x if finite, else 0 and ++*count.
inline double SanitizeFinite(double x, std::int64_t* count) {
  if (std::isfinite(x)) return x;
  ++*count;
  return 0.0;
}

/// True when a status stamped at `status_utime` is older than `max_age_s` at
/// `now_utime` (or was never received: status_utime < 0).
inline bool IsStale(std::int64_t now_utime, std::int64_t status_utime, double max_age_s) {
  if (status_utime < 0) return true;
  return static_cast<double>(now_utime - status_utime) > max_age_s * 1e6;
}

/// The commands the phase logic asks for in a cycle, before the limits.
struct MotionCommands {
  BaseMode base_mode = BaseMode::kVelocity;
  double v_cm_s = 0.0, w_rad_s = 0.0;
  std::array<ArmModuleCommandOutput, 3> arm{};
  GripperCommandOutput gripper;
};

/// What gates the outputs this cycle.
struct OutputGate {
  bool estop = false;    ///< e-stop engaged: base STOP, arm HALT, gripper HALT
  bool stopped = false;  ///< e-stop or a failed task: base STOP, arm HALT
  bool hold = false;     ///< a hold reason (stale status or detection): all motion zero
  bool idle = false;     ///< no active task: all motion zero
};

/// What the limits carry from one cycle to the next.
struct SafetyLimitsMemory {
  /// The previous base command and module velocities (acceleration limits).
  double prev_v_cm_s = 0.0, prev_w_rad_s = 0.0;
  std::array<double, 3> prev_arm_v_rad_s{};
  /// The last gripper command sent, and when.
  GripperCommandOutput gripper_last;
  std::int64_t gripper_sent_utime = -1;
  /// Non-finite values replaced by 0 so far (ServoStatusOutput::sanitized).
  std::int64_t sanitized = 0;
};

/// The base, arm and gripper outputs of a cycle of dt_s seconds at now_utime
/// from the requested commands:
///   base     STOP when stopped; zero velocity when held or idle; a non-velocity
///            mode (ENABLE) as is, with zero numbers; else SaturateBase.
///   arm      HALT when stopped; zero velocity when held or idle (the module
///            brakes at its own limit); velocity: SaturateModuleVelocity;
///            position ramp: SaturateModuleTarget, SaturateRampVelocity and
///            SaturateRampAcceleration; RESET, HOME, HALT, NONE without numbers.
///   gripper  HALT on an e-stop. A command is sent when it changed; an
///            unchanged one is repeated (in case it was lost) only every 0.5 s
///            while the gripper shows no sign of obeying it (not in motion, no
///            object): a MOVE or GRIP restarts its ramp from where the jaws
///            are, so a GRIP repeated at 10 Hz never builds up its force. An
///            e-stop's HALT is repeated at 10 Hz. Otherwise `active` is false.
/// Every number passes SanitizeFinite. Writes out->base, out->arm, out->gripper.
void ApplySafetyLimits(const ControllerInputs& in, const MotionCommands& requested,
                       const OutputGate& gate, const PowercubeLimits& arm_limits,
                       const BaseLimits& base_limits, double dt_s, std::int64_t now_utime,
                       SafetyLimitsMemory* memory, ControllerOutputs* out);

}  // namespace vsgrasp
