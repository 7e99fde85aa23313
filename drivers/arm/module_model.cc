#include "drivers/arm/module_model.h"

#include "common/base/assert.h"
#include "common/m5/state_word.h"

namespace vsgrasp::arm_driver {
namespace {
// The state-word bits a short state carries (state_word.h ShortStateToStateWord).
const uint32_t kShortBits = m5::ShortStateToStateWord(0xFF);
}  // namespace

ModuleModel::ModuleModel(const ModuleInfo& info, int comm_loss_cycles)
    : info_(info),
      comm_loss_cycles_(comm_loss_cycles),
      position_(info.position),
      module_word_(info.state_word) {
  VSGRASP_DEMAND(m5::IsValidModuleId(info.id) && comm_loss_cycles >= 1);
  // A module in HALT at start-up (the M5 default after power-up) is halted until
  // RESET like one the driver halted.
  halted_ = (info.state_word & m5::state::kHalt) != 0;
}

void ModuleModel::RequestHalt() {
  pending_ = PendingCommand::kHalt;
  motion_ = MotionKind::kIdle;
  ramp_pending_ = false;
  halted_ = true;
}

void ModuleModel::RequestReset() {
  pending_ = PendingCommand::kReset;
  motion_ = MotionKind::kIdle;
  ramp_pending_ = false;
  halted_ = false;
  latched_code_ = error_code::kNone;
  latched_bits_ = 0;
}

void ModuleModel::RequestHome() {
  pending_ = PendingCommand::kHome;
  motion_ = MotionKind::kIdle;
  ramp_pending_ = false;
}

void ModuleModel::SetVelocity(double velocity, int64_t now_utime) {
  if (motion_ != MotionKind::kVelocity) last_step_utime_ = -1;
  motion_ = MotionKind::kVelocity;
  ramp_pending_ = false;
  velocity_command_ = velocity;
  last_velocity_utime_ = now_utime;
}

void ModuleModel::SetRamp(double target, double ramp_velocity, double ramp_acceleration) {
  // Only a change is sent: the controller repeats a ramp command every cycle.
  const bool same = motion_ == MotionKind::kRamp && target == ramp_target_ &&
                    ramp_velocity == ramp_velocity_ && ramp_acceleration == ramp_acceleration_;
  motion_ = MotionKind::kRamp;
  if (same) return;
  ramp_target_ = target;
  ramp_velocity_ = ramp_velocity;
  ramp_acceleration_ = ramp_acceleration;
  ramp_pending_ = true;
}

void ModuleModel::SetCurrentLimit(double current_a) {
  if (current_a == current_limit_ && !current_limit_pending_) return;
  current_limit_ = current_a;
  current_limit_pending_ = true;
}

void ModuleModel::LatchError(int32_t code, uint32_t extra_bits) {
  latched_code_ = code;
  latched_bits_ |= extra_bits;
  RequestHalt();
}

void ModuleModel::UpdatePosition(double position, int64_t now_utime) {
  // Velocity by finite differences of acknowledged positions (the public ROS
  // driver's way), over at least one cycle: two replies of one cycle share a time.
  if (position_utime_ >= 0 && now_utime > position_utime_) {
    velocity_ = (position - position_) / ((now_utime - position_utime_) * 1e-6);
  }
  if (now_utime > position_utime_ || position_utime_ < 0) position_utime_ = now_utime;
  position_ = position;
  ++position_updates_;
}

void ModuleModel::SetShortState(uint8_t short_state) {
  module_word_ = (module_word_ & ~kShortBits) | m5::ShortStateToStateWord(short_state);
}

void ModuleModel::OnReply(const m5::Reply& reply, int64_t now_utime) {
  switch (reply.kind) {
    case m5::ReplyKind::kCommandAck:
      if (reply.command == m5::Command::kHalt && pending_ == PendingCommand::kHalt) {
        pending_ = PendingCommand::kNone;
      } else if (reply.command == m5::Command::kReset && pending_ == PendingCommand::kReset) {
        pending_ = PendingCommand::kNone;
        // The module cleared its error; the next state read confirms it.
        module_word_ &= ~(m5::state::kError | m5::state::kHalt);
      } else if (reply.command == m5::Command::kHome && pending_ == PendingCommand::kHome) {
        pending_ = PendingCommand::kNone;
      }
      break;
    case m5::ReplyKind::kSetExtendedAck:
      if (reply.parameter == m5::Parameter::kActFrampVel) {
        written_ramp_velocity_ = ramp_velocity_;
      } else if (reply.parameter == m5::Parameter::kActFrampAcc) {
        written_ramp_acceleration_ = ramp_acceleration_;
      } else if (reply.parameter == m5::Parameter::kActFmaxCur) {
        current_limit_pending_ = false;
      }
      break;
    case m5::ReplyKind::kGetExtended:
      switch (reply.parameter) {
        case m5::Parameter::kActState:
          module_word_ = reply.value_uint32;
          break;
        case m5::Parameter::kActFposStateDio:
          UpdatePosition(reply.position_rad, now_utime);
          SetShortState(reply.short_state);
          break;
        case m5::Parameter::kActFpos:
          UpdatePosition(reply.value_float, now_utime);
          break;
        case m5::Parameter::kActFcur:
          current_ = reply.value_float;
          break;
        default:
          break;
      }
      break;
    case m5::ReplyKind::kMotionEcho:
      break;
    case m5::ReplyKind::kMotionState:
      UpdatePosition(reply.position_rad, now_utime);
      SetShortState(reply.short_state);
      if (m5::PlainMode(reply.mode) == m5::MotionMode::kFramp && motion_ == MotionKind::kRamp) {
        ramp_pending_ = false;
      }
      break;
  }
}

void ModuleModel::EndCycle(int requests, int replies) {
  if (replies > 0) {
    missed_cycles_ = 0;
    comm_lost_ = false;
    return;
  }
  if (requests == 0) return;
  if (++missed_cycles_ >= comm_loss_cycles_ && !comm_lost_) {
    comm_lost_ = true;
    latched_code_ = error_code::kCommunication;
    // Motion stops being sent (accepts_motion); the HALT reaches the module when
    // it answers again.
    RequestHalt();
  }
}

uint32_t ModuleModel::state_word() const {
  uint32_t word = module_word_ | latched_bits_;
  if (latched_code_ != error_code::kNone) word |= m5::state::kError;
  if (comm_lost_) word |= m5::state::kCommError | m5::state::kError;
  return word;
}

int32_t ModuleModel::error_code() const {
  const uint32_t word = state_word();
  if (!(word & m5::state::kError)) return error_code::kNone;
  if (latched_code_ != error_code::kNone) return latched_code_;
  if (word & m5::state::kTowError) return error_code::kTracking;
  if (word & (m5::state::kBeyondSoft | m5::state::kBeyondHard)) return error_code::kPositionLimit;
  return error_code::kNone;  // a module fault with no ERROR_* of its own: the word says which
}

bool ModuleModel::accepts_motion() const {
  return !comm_lost_ && !halted_ && latched_code_ == error_code::kNone &&
         !(module_word_ & m5::state::kError) && pending_ != PendingCommand::kReset;
}

}  // namespace vsgrasp::arm_driver
