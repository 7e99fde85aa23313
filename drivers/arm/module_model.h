#pragma once

// One M5 module as the host sees it (docs/hardware.md §1): what start-up read from
// it (id, version, limits), what its replies said last (position, velocity, state
// word), what the driver asked of it and has not yet been acknowledged, and the
// errors the driver itself latched. Pure: no I/O; the bus scheduler reads it to
// build a cycle's frames, the driver feeds it the replies.
//
// State word. The published word is the module's own (ACT_STATE 0x27, read in
// round robin) with its short-state bits (ERROR, SWR, SW1, SW2, MOTION, RAMP_END,
// INPROGRESS, FULLBUFFER) replaced by the newest short state (every motion
// acknowledgement and ACT_FPOSSTATEDIO 0x62 reply carries one), so it is bit for
// bit the module's, at most one cycle old for those bits. On top the driver sets
// ERROR (and BEYOND_SOFT for a limit) for an error it latched itself, which the
// module cannot know of, and COMM_ERROR while the module does not answer.
//
// COMM_ERROR: `comm_loss_cycles` consecutive cycles in which the module was sent a
// request and answered nothing. The driver derives N = ceil(comm_loss_s * rate):
// 5 at 100 Hz for the default 50 ms. Why 50 ms: long enough that one late or lost
// reply (an SLCAN adapter's USB stall, a scheduling hiccup of a few ms) is not a
// fault; short enough that the controller sees it five times sooner than the 250 ms
// velocity watchdog would stop the module, while a module at 2 rad/s moves 0.1 rad.
// The error (ERROR, ERROR_COMMUNICATION) stays latched until RESET, since a module
// that comes back may have stopped or reset itself meanwhile.
//
// Errors latched here (limits, watchdog, not homed, communication) and the module's
// own ERROR refuse motion until RESET, as the simulator's module does
// (simulator/powercube_module.h); so does a HALT.
//
// Ownership: a value type; the driver owns one per module.

#include <cstdint>

#include "common/m5/host_codec.h"
#include "common/m5/state_word.h"

namespace vsgrasp::arm_driver {

struct ModuleLimits {
  double min_position = 0, max_position = 0;  // rad (m for a linear module)
  double max_velocity = 0;                    // rad/s
  double max_acceleration = 0;                // rad/s^2
};

/// What start-up read from a module.
struct ModuleInfo {
  int id = 0;
  uint16_t version = 0;  // DEF_VERSION
  ModuleLimits limits;
  double position = 0;      // ACT_FPOS at start-up
  uint32_t state_word = 0;  // ACT_STATE at start-up
};

/// arm_module_status_t.ERROR_*.
namespace error_code {
inline constexpr int32_t kNone = 0, kPositionLimit = 1, kVelocityLimit = 2, kNotHomed = 3,
                         kTracking = 4, kWatchdog = 5, kCommunication = 7;
}

enum class PendingCommand : uint8_t { kNone, kReset, kHome, kHalt };
enum class MotionKind : uint8_t { kIdle, kVelocity, kRamp };

class ModuleModel {
 public:
  ModuleModel(const ModuleInfo& info, int comm_loss_cycles);

  // ---- What the driver asks (applied by the scheduler's next frames) ----
  /// HALT, resent every cycle until acknowledged; stops any motion; refuses motion
  /// until RESET.
  void RequestHalt();
  /// RESET: clears the driver's latched errors and the halt now, the module's own
  /// on its acknowledgement; resent until acknowledged.
  void RequestReset();
  void RequestHome();
  /// VELOCITY mode: an FSTEP every cycle toward position + v (dt + 10 ms).
  void SetVelocity(double velocity, int64_t now_utime);
  /// POSITION_RAMP: ramp velocity and acceleration (written only when they differ
  /// from what the module has) and FRAMP to `target`, once.
  void SetRamp(double target, double ramp_velocity, double ramp_acceleration);
  /// The motor current limit ACT_FMAXCUR (A) to write before the next ramp (the
  /// gripper's force limit); written only when it differs.
  void SetCurrentLimit(double current_a);
  /// An error the driver found (a limit, its watchdog): ERROR | `extra_bits` in the
  /// published word, `code` as error code, and a HALT.
  void LatchError(int32_t code, uint32_t extra_bits);

  // ---- Replies and cycles ----
  /// A reply from this module (ParseReply ok, module id this one's).
  void OnReply(const m5::Reply& reply, int64_t now_utime);
  /// An FSTEP was sent at `now_utime` (the next step's dt is measured from it).
  void OnStepSent(int64_t now_utime) { last_step_utime_ = now_utime; }
  /// The end of a cycle in which this module was sent `requests` requests and
  /// answered `replies` frames (any, late ones included).
  void EndCycle(int requests, int replies);

  // ---- What the scheduler and the status read ----
  int id() const { return info_.id; }
  const ModuleInfo& info() const { return info_; }
  const ModuleLimits& limits() const { return info_.limits; }
  PendingCommand pending_command() const { return pending_; }
  MotionKind motion() const { return motion_; }
  double velocity_command() const { return velocity_command_; }
  int64_t last_velocity_command_utime() const { return last_velocity_utime_; }
  int64_t last_step_utime() const { return last_step_utime_; }
  bool ramp_pending() const { return ramp_pending_; }
  double ramp_target() const { return ramp_target_; }
  double ramp_velocity() const { return ramp_velocity_; }
  double ramp_acceleration() const { return ramp_acceleration_; }
  /// Whether the module holds the ramp velocity / acceleration / current limit
  /// asked for (its write was acknowledged).
  bool ramp_velocity_written() const { return written_ramp_velocity_ == ramp_velocity_; }
  bool ramp_acceleration_written() const {
    return written_ramp_acceleration_ == ramp_acceleration_;
  }
  bool current_limit_pending() const { return current_limit_pending_; }
  double current_limit() const { return current_limit_; }

  double position() const { return position_; }
  double velocity() const { return velocity_; }
  double current() const { return current_; }
  /// The published state word (see above).
  uint32_t state_word() const;
  int32_t error_code() const;
  bool homed() const { return (module_word_ & m5::state::kHome) != 0; }
  bool comm_lost() const { return comm_lost_; }
  bool halted() const { return halted_; }
  /// Whether a motion command may be obeyed now: answering, no error (the driver's
  /// or the module's), not halted. (Homing is checked by the driver: an unhomed
  /// module's motion is an error, not an ignored command.)
  bool accepts_motion() const;
  /// Replies whose position changed the model (for tests and stats).
  int64_t position_updates() const { return position_updates_; }

 private:
  void UpdatePosition(double position, int64_t now_utime);
  void SetShortState(uint8_t short_state);

  ModuleInfo info_;
  int comm_loss_cycles_;

  PendingCommand pending_ = PendingCommand::kNone;
  MotionKind motion_ = MotionKind::kIdle;
  bool halted_ = false;
  double velocity_command_ = 0;
  int64_t last_velocity_utime_ = 0;
  int64_t last_step_utime_ = -1;
  bool ramp_pending_ = false;
  double ramp_target_ = 0, ramp_velocity_ = 0, ramp_acceleration_ = 0;
  double written_ramp_velocity_ = -1, written_ramp_acceleration_ = -1;
  bool current_limit_pending_ = false;
  double current_limit_ = 0;

  double position_ = 0, velocity_ = 0, current_ = 0;
  int64_t position_utime_ = -1;
  int64_t position_updates_ = 0;
  uint32_t module_word_ = 0;  // the module's word with the newest short state merged in
  int32_t latched_code_ = error_code::kNone;
  uint32_t latched_bits_ = 0;
  bool comm_lost_ = false;
  int missed_cycles_ = 0;
};

}  // namespace vsgrasp::arm_driver
