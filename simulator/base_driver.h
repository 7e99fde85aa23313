#pragma once

// The tracked base's driver behaviour, without LCM (lcmtypes/base_*.lcm).
//
// From the hardware (docs/hardware.md, ARCOS-like protocol of the nearest
// documented analogue): motors are off at start-up until ENABLE; a watchdog stops
// the base when velocity commands cease (250 ms here, as lcmtypes/README.md says);
// STOP decelerates to rest; an e-stop latches until ENABLE. [assumed] (the Grandar
// AS-RF protocol is not public): the speed and acceleration limits (robot.xml), and
// that odometry integrates the track (encoder) speeds, so it drifts from the truth
// by the tracks' slip.
//
// Time is passed in, never read from a clock, so the driver runs the same on
// simulated and wall time.

#include <cstdint>

namespace vsgrasp::sim {

struct BaseLimits {
  double max_v_m_s = 0.6;
  double max_w_rad_s = 1.5;
  double max_acc_m_s2 = 0.8;
  double max_wacc_rad_s2 = 3.0;
  double watchdog_s = 0.25;
};

/// Bits of base_status_t.flags.
struct BaseFlags {
  static constexpr int32_t kMotorsEnabled = 1;
  static constexpr int32_t kWatchdogStopped = 2;
  static constexpr int32_t kBumperFront = 4;
  static constexpr int32_t kBumperRear = 8;
  static constexpr int32_t kEstopped = 64;
};

enum class CommandStatus { kAccepted, kRejectedNonFinite, kRejectedInvalid, kIgnoredInState };

class BaseDriver {
 public:
  explicit BaseDriver(const BaseLimits& limits);

  /// Velocity command: the base follows (v, w), clamped to the speed limits, with
  /// the acceleration limits. Ignored (kIgnoredInState) while the motors are off or
  /// the e-stop is latched; rejected if non-finite. Feeds the watchdog when accepted.
  CommandStatus CommandVelocity(double v_m_s, double w_rad_s, double now_s);
  /// Decelerate to rest at the maximum rate (feeds the watchdog).
  CommandStatus CommandStop(double now_s);
  /// Enable the motors, clear a latched e-stop, and stop.
  CommandStatus CommandEnable(double now_s);
  /// Motors off (ARCOS ENABLE 0, CLOSE): decelerate to rest, ignore motion until
  /// ENABLE. Not an e-stop: nothing latches.
  void CommandDisable();
  /// Latch the e-stop: decelerate to rest, ignore motion until ENABLE.
  void EStop();
  /// The bumpers' state this period (the world's contacts), reported in
  /// flags(). [assumed] Only reported: the motors are not stopped by the
  /// driver (a bumper stop is the controller's decision, as with the
  /// ARCOS-like analogue's bumpers with its "stall on bump" option off).
  void SetBumpers(bool front, bool rear) {
    bumper_front_ = front;
    bumper_rear_ = rear;
  }

  /// Advances the track speeds by one control period dt (ramps, watchdog) and
  /// integrates odometry. Returns nothing; read track_v/track_w to drive the world.
  void Step(double now_s, double dt_s);

  double track_v_m_s() const { return v_; }
  double track_w_rad_s() const { return w_; }
  double odom_x_m() const { return x_; }
  double odom_y_m() const { return y_; }
  double odom_yaw_rad() const { return yaw_; }
  int32_t flags() const;
  /// Time of the last command obeyed (-1 if none).
  double last_command_s() const { return last_command_s_; }
  const BaseLimits& limits() const { return limits_; }

 private:
  BaseLimits limits_;
  bool enabled_ = false;
  bool estopped_ = false;
  bool watchdog_stopped_ = true;
  bool bumper_front_ = false, bumper_rear_ = false;
  double last_command_s_ = -1;
  double v_target_ = 0, w_target_ = 0;
  double v_ = 0, w_ = 0;
  double x_ = 0, y_ = 0, yaw_ = 0;
};

}  // namespace vsgrasp::sim
