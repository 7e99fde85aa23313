#pragma once

// One Schunk PowerCube module's behaviour (M5 protocol, docs/hardware.md), without
// LCM or MuJoCo: it turns commands into a position/velocity setpoint for the joint
// servo (World::SetArmSetpoint) and keeps the M5 state word.
//
// From the M5 manuals (HARDWARE.md): modes FRAMP (trapezoidal position ramp with ramp
// velocity/acceleration), FVEL (velocity), HALT, RESET, HOME; state bits as in the
// state word (param 0x27); a module in error stays halted until RESET; after power-up
// it must be homed; motion beyond the soft limits sets BEYOND_SOFT. As
// lcmtypes/arm_command_t.lcm specifies: a target beyond the limits or a velocity
// beyond the maximum is an error; velocity mode halts (with an error) 250 ms after
// the last command (the module watchdog).
// [assumed]: ramp limits larger than the module's are clamped to the module's; the
// homing move goes to position 0 at half the maximum speed; a tracking error beyond
// tow_limit_rad is TOW_ERROR; HALT decelerates at the maximum acceleration, then
// holds with the brake; reaching a soft limit in velocity mode stops the setpoint at
// the limit.
//
// Time is passed in (simulated or wall), never read.

#include <cstdint>

namespace vsgrasp::sim {

struct ModuleLimits {
  double soft_min_rad = -2.0, soft_max_rad = 2.0;
  double max_velocity_rad_s = 1.5;
  double max_acceleration_rad_s2 = 3.0;
  double tow_limit_rad = 0.15;
  double watchdog_s = 0.25;
  double home_position_rad = 0.0;
};

/// M5 state word bits (arm_module_status_t.STATE_*).
struct M5State {
  static constexpr int32_t kError = 0x1, kHome = 0x2, kHalt = 0x4, kTowError = 0x10;
  static constexpr int32_t kBrakeActive = 0x200, kMotion = 0x800;
  static constexpr int32_t kRampAcc = 0x1000, kRampSteady = 0x2000, kRampDec = 0x4000,
                           kRampEnd = 0x8000;
  static constexpr int32_t kBeyondHard = 0x2000000, kBeyondSoft = 0x4000000;
};

/// arm_module_status_t.ERROR_*.
enum class ModuleError : int32_t {
  kNone = 0,
  kPositionLimit = 1,
  kVelocityLimit = 2,
  kNotHomed = 3,
  kTracking = 4,
  kWatchdog = 5,
  kInjected = 6,
  kCommunication = 7
};

enum class ModuleCommandStatus { kAccepted, kRejectedNonFinite, kIgnoredInError, kEnteredError };

class PowercubeModule {
 public:
  PowercubeModule(const ModuleLimits& limits, double position_rad, bool homed);

  ModuleCommandStatus Reset(double now_s);
  ModuleCommandStatus Home(double now_s);
  ModuleCommandStatus Halt(double now_s);
  /// FRAMP to target; ramp limits <= 0 mean the module's own (clamped to them).
  ModuleCommandStatus MoveRamp(double target_rad, double ramp_velocity_rad_s,
                               double ramp_acceleration_rad_s2, double now_s);
  /// FVEL; |velocity| beyond the maximum is an error. Feeds the watchdog.
  ModuleCommandStatus MoveVelocity(double velocity_rad_s, double now_s);
  /// FSTEP (HARDWARE.md: "position reached in a given time"): to `target_rad` at
  /// the speed |target - setpoint| / time_s, limited to the maximum velocity
  /// (step_velocity_limited() says whether it was), on the ramp of MoveRamp at
  /// the maximum acceleration, so the target is reached about v / a_max after
  /// time_s [assumed: the manuals give no acceleration for FSTEP]. time_s <= 0
  /// means as fast as the module can. Targets beyond the soft limits, not homed,
  /// in error: as MoveRamp. Does not feed the velocity watchdog (the move ends
  /// by itself at its target).
  ModuleCommandStatus MoveStep(double target_rad, double time_s, double now_s);
  /// The module's communication watchdog (M5 WATCHDOG refresh by broadcast,
  /// simulator/hil_m5_bus.h) ran out: enter error (ERROR_WATCHDOG) now.
  void WatchdogExpired();
  /// Simulator fault injection: enter error (ERROR_INJECTED) now.
  void InjectError();

  /// Advances the setpoint by dt given the joint's measured position/velocity
  /// (tracking check, soft limits, watchdog, ramp phases).
  void Step(double now_s, double dt_s, double measured_position_rad);

  double setpoint_position_rad() const { return pos_; }
  double setpoint_velocity_rad_s() const { return vel_; }
  int32_t state() const;
  ModuleError error() const { return error_; }
  bool brake_active() const { return brake_; }
  const ModuleLimits& limits() const { return limits_; }
  /// The speed of the last accepted MoveStep and whether it was limited to the
  /// maximum velocity.
  double step_velocity_rad_s() const { return step_v_; }
  bool step_velocity_limited() const { return step_limited_; }

 private:
  enum class Mode { kIdle, kRamp, kVelocity, kStopping };
  void EnterError(ModuleError error, int32_t extra_bits, double measured_position_rad);

  ModuleLimits limits_;
  Mode mode_ = Mode::kIdle;
  bool homed_;
  bool homing_ = false;
  bool halted_ = false;
  bool brake_ = true;
  bool ramp_end_ = false;
  ModuleError error_ = ModuleError::kNone;
  int32_t error_bits_ = 0;  // TOW_ERROR / BEYOND_SOFT latched with the error
  int32_t ramp_phase_ = 0;  // kRampAcc / kRampSteady / kRampDec while ramping
  double pos_, vel_ = 0;
  double target_ = 0, ramp_v_ = 0, ramp_a_ = 0;
  double velocity_target_ = 0;
  double last_velocity_command_s_ = 0;
  double step_v_ = 0;
  bool step_limited_ = false;
};

}  // namespace vsgrasp::sim
