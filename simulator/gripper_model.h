#pragma once

// The PG70-like gripper's behaviour (lcmtypes/gripper_command_t.lcm), without LCM or
// MuJoCo: turns MOVE / GRIP / HALT / RESET / HOME into a jaw servo command
// (World::SetGripperServo) and reports the M5-style state.
//
// From the hardware (HARDWARE.md): opening 0..68 mm, up to about 0.08 m/s, gripping
// is a current-limited close (the force limit is the motor's current limit).
// [assumed]: MOVE uses a moderate force limit (move_force_n) so it stops at an
// obstacle instead of crushing it, and ends there; GRIP closes at the commanded speed
// until the jaws stall at the force limit, which is "object detected" if they stall
// above min_object_width_m; HOME opens fully; HALT holds the current width.

#include <cstdint>

namespace vsgrasp::sim {

struct GripperLimits {
  double max_width_m = 0.068;
  double max_speed_m_s = 0.08;
  double max_force_n = 200.0;
  double move_force_n = 30.0;
  double default_speed_m_s = 0.05;
  double min_object_width_m = 0.002;
};

struct GripperServo {
  double width_m = 0;
  double width_rate_m_s = 0;
  double force_limit_n = 0;
};

enum class GripperCommandStatus {
  kAccepted,
  kRejectedNonFinite,
  kRejectedInvalid,
  kIgnoredInError
};

class GripperModel {
 public:
  GripperModel(const GripperLimits& limits, double width_m);

  GripperCommandStatus Move(double width_m, double speed_m_s);
  GripperCommandStatus Grip(double force_n, double speed_m_s);
  GripperCommandStatus Halt();
  GripperCommandStatus Reset();
  GripperCommandStatus Home();

  /// Advances by dt given the measured opening, its rate and the motor force.
  GripperServo Step(double dt_s, double measured_width_m, double measured_rate_m_s,
                    double motor_force_n);

  int32_t state() const;  // M5 bits (powercube_module.h M5State)
  bool object_detected() const { return object_detected_; }
  double force_estimate_n() const { return force_n_; }
  const GripperLimits& limits() const { return limits_; }

 private:
  enum class Mode { kIdle, kMove, kGrip };
  GripperLimits limits_;
  Mode mode_ = Mode::kIdle;
  bool homed_ = true;
  bool halted_ = false;
  bool ramp_end_ = true;
  bool object_detected_ = false;
  double target_ = 0, speed_ = 0, force_limit_ = 0;
  double setpoint_ = 0;
  double measured_width_ = 0;
  double stall_s_ = 0;
  double force_n_ = 0;
};

}  // namespace vsgrasp::sim
