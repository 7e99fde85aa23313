#pragma once

// The arm's CAN side in hardware-in-the-loop mode (simulator/README.md, "Hardware
// in the loop"): the SLCAN adapter's end of the serial line (common/can
// SlcanAdapter) and, behind it on the bus, the four PowerCube modules and the
// gripper as M5 nodes (docs/hardware.md §1-§3), acting on the simulator's own
// models (PowercubeModule, GripperModel), so a real arm driver (vsgrasp-arm-driver
// --can slcan:PATH) talks to the simulated arm exactly as to the real one.
//
// Pure: bytes from the host and the time in, bytes to the host out; the caller
// (SimProcess, through a pseudo-terminal) owns the I/O. Time is simulated seconds.
//
// Per host line, in order: the adapter's answer ("\r", "z\r" or BEL), then, for a
// transmitted frame that reaches a module, the module's reply line ("t0A1...\r"),
// written in the same simulator tick (a real module answers within about 0.2 ms,
// under the simulator's 1 ms tick). Requests to ids with no module (discovery asks
// 1..31), frames that are no M5 request, and broadcasts get no reply, as on a bus.
//
// What each module does (reply forms: common/m5/module_codec.h):
//   RESET / HOME / HALT        the model's Reset / Home / Halt; ack (byte 0). A
//                              broadcast acts on every module, unanswered.
//   SET_EXTENDED               FRAMPVEL / FRAMPACC kept for the next FRAMP (0: the
//                              module's maximum), FMAXCUR and ACT_CONFIG kept and
//                              read back; the limits (FMIN/FMAXPOS, FMAXVEL,
//                              FMAXACC, IMIN/IMAXPOS) are acknowledged but not
//                              changed: the simulator's come from robot.xml
//                              (counted as ignored_writes).
//   GET_EXTENDED               DEF_VERSION, DEF_SERIALNO, DEF_CONFIG, ACT_CONFIG,
//                              ACT_STATE (the model's state word), ACT_FPOS /
//                              ACT_FVEL (the simulated joint), ACT_FCUR (0: the
//                              arm's currents are not modelled; the gripper's is
//                              GripperCurrentA of its force), the limits
//                              from ModuleLimits, FMAXCUR, ACT_FPOSSTATEDIO.
//                              ACT_IPOS / IMIN / IMAX (encoder ticks) are not
//                              modelled: no reply (counted as unsupported).
//   SET_MOTION FRAMP(_ACK)     MoveRamp with the kept ramp velocity/acceleration
//              FVEL(_ACK)      MoveVelocity (the model's 250 ms velocity watchdog)
//              FSTEP(_ACK)     latched: the target and time wait for START_MOVE
//              FCUR(_ACK)      arm: not modelled, no motion (counted unsupported);
//                              gripper: see below
//     The plain mode is echoed (0B MM); the _ACK form answers with the position,
//     the short state after the command, and the digital I/O (always 0).
//   START_MOVE (broadcast)     every module with a latched FSTEP starts it
//                              (PowercubeModule::MoveStep). HARDWARE.md's reading:
//                              the public driver sends each module its FSTEP and
//                              then one START_MOVE "so all modules move together",
//                              which the modules' synchronised-motion
//                              configuration does; FRAMP, FVEL and FCUR start at
//                              once (the configuration bit itself is not modelled).
//                              A second FSTEP before START_MOVE replaces the first;
//                              RESET and HALT drop a latched one.
//   WATCHDOG (broadcast)       refreshes every module's communication watchdog.
//                              The first refresh arms it [assumed: the manuals
//                              enable it by configuration]; no refresh for
//                              HilM5Options::watchdog_s then puts an arm module in
//                              error (ERROR_WATCHDOG, PowercubeModule::
//                              WatchdogExpired: it stops at its maximum
//                              deceleration) and halts the gripper; disarmed until
//                              the next refresh.
//   SAVE_POS (broadcast)       nothing to do (the simulated modules keep no
//                              position across power cycles).
//
// The gripper (HARDWARE.md §Schunk PG70: older firmware is one more M5 module;
// its id is not fixed, [assumed] one above the arm's, 5) in SI units: position is
// the jaws' opening in m, velocity m/s. FRAMP(width) is GripperModel::Move at the
// kept FRAMPVEL (0: the model's default speed), except that FRAMP to the closed
// end (0) with a current limit written (ACT_FMAXCUR) is a grip at the force of
// that current (how the driver grips: a current-limited close, which stalls on
// the object); FCUR with a negative current
// (closing) is Grip with force |I| / kGripperMaxCurrentA * max_force_n at the kept
// FRAMPVEL, a positive one opens fully (Move); FVEL and FSTEP are not modelled for
// it (unsupported, no motion). Values the model refuses (a width outside 0..68 mm, a
// force above its maximum) are answered but not obeyed (counted as rejected).
//
// Faults (hil_faults.h): requests and replies lost with their fractions, silent
// modules (no reply and no action: a node gone from the bus, whose armed watchdog
// then stops it).
//
// Ownership: borrows the models and the faults (both outlive it); owns the adapter
// state and each module's wire-side state. Allocates only the output string.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/can/can_frame.h"
#include "common/can/slcan_adapter.h"
#include "common/m5/module_codec.h"
#include "simulator/gripper_model.h"
#include "simulator/hil_faults.h"
#include "simulator/powercube_module.h"

namespace vsgrasp::sim {

/// [assumed] The PG70's current at its maximum force (200 N, GripperLimits):
/// force is proportional to current. Not from a datasheet; the arm driver
/// assumes the same, 200 N at 3 A (ArmDriverSettings::gripper_newton_per_amp
/// 66.7), and the two ends of the wire must agree for a grip to be seen.
inline constexpr double kGripperMaxCurrentA = 3.0;
/// [assumed] The gripper's acceleration limit as ACT_FMAXACC reports it (the model
/// has none: its jaw servo is rate-limited only).
inline constexpr double kGripperMaxAcceleration_m_s2 = 0.5;
/// [assumed] The arm modules' current limit until FMAXCUR is written.
inline constexpr double kArmDefaultMaxCurrentA = 10.0;
/// DEF_VERSION of every simulated module: the simulator's, no Schunk firmware's.
inline constexpr uint16_t kSimModuleVersion = 0x0100;
/// DEF_SERIALNO of module id n: kSimSerialBase + n.
inline constexpr uint32_t kSimSerialBase = 0x00510000;

struct HilM5Options {
  std::array<int, 4> arm_ids = {1, 2, 3, 4};  // module index i -> M5 id
  int gripper_id = 5;                         // [assumed] one above the arm's
  /// The modules' communication watchdog once armed [assumed: the public driver
  /// refreshes every 40 ms; the manuals' period was not found].
  double watchdog_s = 0.1;
};

/// The simulated joint as a module's encoder and motor report it.
struct JointMeasurement {
  double position = 0;  // rad (gripper: opening, m)
  double velocity = 0;  // rad/s (gripper: m/s)
  double current_a = 0;
};

struct HilM5Stats {
  int64_t host_lines = 0;         // commands from the host to the adapter
  int64_t adapter_refusals = 0;   // answered with BEL
  int64_t frames = 0;             // frames the host put on the bus
  int64_t dropped_requests = 0;   // lost on the bus (faults)
  int64_t not_requests = 0;       // frames no module reads (DecodeRequest failed)
  int64_t unanswered = 0;         // to an id with no module, or a silent one
  int64_t replies = 0;            // put on the bus by a module
  int64_t dropped_replies = 0;    // lost on the way back (faults)
  int64_t rejected = 0;           // commands a model refused (non-finite, out of range)
  int64_t unsupported = 0;        // parameters or modes not modelled
  int64_t ignored_writes = 0;     // limit writes acknowledged, not applied
  int64_t start_moves = 0;        // START_MOVE broadcasts
  int64_t watchdog_expiries = 0;  // modules stopped by their watchdog
};

class HilM5Bus {
 public:
  /// `arm[i]` is the module with id options.arm_ids[i]; `faults` may be null.
  HilM5Bus(std::array<PowercubeModule*, 4> arm, GripperModel* gripper, const HilM5Options& options,
           HilWireFaults* faults);

  /// The gripper's motor current for a jaw force (negative: closing), the
  /// inverse of FCUR's mapping.
  double GripperCurrentA(double force_n) const;

  /// The simulated joints' state this tick (index 0..3: the arm; 4: the gripper).
  void SetMeasured(int index, const JointMeasurement& measurement);

  /// Takes the host's bytes received this tick at `now_s`: the adapter's answers
  /// and the modules' replies are appended to *out.
  void Receive(const uint8_t* bytes, size_t n, double now_s, std::string* out);

  /// Once per tick, after Receive: the watchdogs.
  void Tick(double now_s);

  const HilM5Stats& stats() const { return stats_; }
  bool adapter_open() const { return adapter_.is_open(); }

 private:
  // The wire-side state of one node (what the module keeps besides its motion).
  struct Node {
    int id = 0;
    int index = 0;  // 0..3 arm, 4 gripper
    float ramp_velocity = 0, ramp_acceleration = 0;
    float max_current_a = 0;
    uint32_t act_config = 0;
    bool step_latched = false;
    double step_target = 0, step_time_s = 0;
    bool watchdog_armed = false;
    double last_refresh_s = 0;
  };

  void OnFrame(const CanFrame& frame, double now_s, std::string* out);
  // The node's reply (false: none) to a request addressed to it.
  bool Handle(Node* node, const m5::Request& request, double now_s, CanFrame* reply);
  bool HandleGet(const Node& node, m5::Parameter parameter, CanFrame* reply);
  void HandleMotion(Node* node, const m5::Request& request, double now_s);
  void Broadcast(const m5::Request& request, double now_s);
  void Count(ModuleCommandStatus status);
  void Count(GripperCommandStatus status);
  void Emit(const CanFrame& frame, std::string* out);
  Node* Find(int id);
  bool IsGripper(const Node& node) const { return node.index == 4; }
  int32_t StateWord(const Node& node) const;
  uint8_t ShortState(const Node& node) const;

  std::array<PowercubeModule*, 4> arm_;
  GripperModel* gripper_;
  HilM5Options options_;
  HilWireFaults* faults_;
  SlcanAdapter adapter_;
  std::array<Node, 5> nodes_;
  std::array<JointMeasurement, 5> measured_{};
  HilM5Stats stats_;
};

}  // namespace vsgrasp::sim
