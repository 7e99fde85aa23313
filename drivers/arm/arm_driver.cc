#include "drivers/arm/arm_driver.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "common/base/assert.h"
#include "common/m5/host_codec.h"
#include "common/m5/state_word.h"

namespace vsgrasp::arm_driver {
namespace {

using vsgrasp_lcm::arm_module_command_t;
using vsgrasp_lcm::gripper_command_t;
using Steady = std::chrono::steady_clock;

bool AllFinite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// A ramp limit as the simulator's module takes it: <= 0 is the module's own, a
// larger one is the module's (it cannot go faster than its configured maximum).
double RampLimit(double asked, double module_max) {
  return asked > 0 ? std::min(asked, module_max) : module_max;
}

// Gripper stall detection, as the simulator's gripper model does it: slower than
// 1 mm/s for 50 ms while at the force limit (90 % of the current limit, or the
// module's CURLIMIT bit).
constexpr double kStallSpeed_m_s = 0.001;
constexpr double kStallTime_s = 0.05;
constexpr double kAtLimitFraction = 0.9;

}  // namespace

ArmDriver::ArmDriver(CanBus* bus, const ArmDriverSettings& settings,
                     std::vector<ModuleInfo> modules, double rate_hz)
    : bus_(bus), settings_(settings), period_s_(1.0 / rate_hz) {
  VSGRASP_DEMAND(bus != nullptr && rate_hz > 0);
  arm_count_ = static_cast<int>(settings.arm_module_ids.size());
  const size_t expected = settings.arm_module_ids.size() + (settings.gripper_module_id ? 1 : 0);
  VSGRASP_DEMAND(modules.size() == expected);
  // N consecutive silent cycles = comm_loss_s (module_model.h says why 50 ms).
  const int n = std::max(1, static_cast<int>(std::ceil(settings.comm_loss_s * rate_hz - 1e-9)));
  for (const ModuleInfo& info : modules) models_.emplace_back(info, n);
  if (settings.gripper_module_id != 0) gripper_index_ = arm_count_;
}

void ArmDriver::Reject(const std::string& why) {
  ++rejected_;
  last_rejection_ = why;
}

int ArmDriver::IndexOf(int module_id) const {
  for (size_t i = 0; i < models_.size(); ++i) {
    if (models_[i].id() == module_id) return static_cast<int>(i);
  }
  return -1;
}

std::vector<int> ArmDriver::comm_lost_ids() const {
  std::vector<int> ids;
  for (const ModuleModel& m : models_) {
    if (m.comm_lost()) ids.push_back(m.id());
  }
  return ids;
}

void ArmDriver::OnArmCommand(const vsgrasp_lcm::arm_command_t& msg, int64_t now_utime) {
  using M = arm_module_command_t;
  // The whole message is checked before any of it is obeyed (never half-applied).
  if (msg.num_modules != static_cast<int>(msg.modules.size()))
    return Reject("ARM_COMMAND size mismatch");
  std::set<int> seen;
  for (const M& m : msg.modules) {
    const int index = IndexOf(m.module_id);
    if (index < 0 || index >= arm_count_)
      return Reject("ARM_COMMAND for unknown module id " + std::to_string(m.module_id));
    if (!seen.insert(m.module_id).second)
      return Reject("ARM_COMMAND names module " + std::to_string(m.module_id) + " twice");
    if (!AllFinite(
            {m.position_rad, m.velocity_rad_s, m.max_velocity_rad_s, m.max_acceleration_rad_s2}))
      return Reject("ARM_COMMAND with a non-finite value");
    if (m.mode != M::MODE_NONE && m.mode != M::MODE_RESET && m.mode != M::MODE_HOME &&
        m.mode != M::MODE_HALT && m.mode != M::MODE_POSITION_RAMP && m.mode != M::MODE_VELOCITY)
      return Reject("ARM_COMMAND with unknown mode " + std::to_string(m.mode));
  }
  for (const M& m : msg.modules) {
    ModuleModel& module = models_[static_cast<size_t>(IndexOf(m.module_id))];
    const ModuleLimits& lim = module.limits();
    const std::string who = "module " + std::to_string(m.module_id) + ": ";
    if (m.mode == M::MODE_NONE) continue;
    if (m.mode == M::MODE_HALT) {
      module.RequestHalt();
      continue;
    }
    if (estop_) continue;  // refused while the e-stop is engaged
    switch (m.mode) {
      case M::MODE_RESET:
        module.RequestReset();
        break;
      case M::MODE_HOME:
        if (module.accepts_motion()) module.RequestHome();
        break;
      case M::MODE_POSITION_RAMP:
      case M::MODE_VELOCITY: {
        if (!module.accepts_motion()) break;  // halted or in error: ignored until RESET
        if (!module.homed()) {
          module.LatchError(error_code::kNotHomed, 0);
          Reject(who + "motion before HOME");
          break;
        }
        if (m.mode == M::MODE_POSITION_RAMP) {
          if (!(m.position_rad >= lim.min_position && m.position_rad <= lim.max_position)) {
            module.LatchError(error_code::kPositionLimit, m5::state::kBeyondSoft);
            Reject(who + "ramp target " + std::to_string(m.position_rad) + " beyond [" +
                   std::to_string(lim.min_position) + ", " + std::to_string(lim.max_position) +
                   "]");
            break;
          }
          module.SetRamp(m.position_rad, RampLimit(m.max_velocity_rad_s, lim.max_velocity),
                         RampLimit(m.max_acceleration_rad_s2, lim.max_acceleration));
        } else {
          if (std::abs(m.velocity_rad_s) > lim.max_velocity) {
            module.LatchError(error_code::kVelocityLimit, 0);
            Reject(who + "velocity " + std::to_string(m.velocity_rad_s) + " beyond " +
                   std::to_string(lim.max_velocity));
            break;
          }
          module.SetVelocity(m.velocity_rad_s, now_utime);
        }
        break;
      }
      default:
        break;
    }
  }
}

// Gripper. The PG70 speaks M5 as a linear module: position = opening / width_per_unit
// [assumed m, arm_driver_settings.h]. MOVE is a FRAMP_ACK to the width with the
// move force's current limit, so it stops at an obstacle (the simulator's MOVE).
// GRIP is a current-limited close: ACT_FMAXCUR = force / (N per A), then FRAMP_ACK
// to the closed position at the commanded speed. Chosen over FCUR (a constant
// current) because the jaws then close at the commanded speed_m_s and the module's
// own position loop holds them, squeezing at the current limit once blocked, which
// is how the simulator models it (the setpoint runs ahead, the servo saturates at
// the force limit); FCUR would ignore the speed and hold no position if the object
// slips out. [assumed] the PG70's firmware saturates rather than flags a tracking
// error while blocked; a module that flags TOW_ERROR shows it in GRIPPER_STATUS.
void ArmDriver::OnGripperCommand(const vsgrasp_lcm::gripper_command_t& msg, int64_t) {
  using G = gripper_command_t;
  if (gripper_index_ < 0) return Reject("GRIPPER_COMMAND but no gripper is configured");
  if (!AllFinite({msg.width_m, msg.speed_m_s, msg.force_n}))
    return Reject("GRIPPER_COMMAND with a non-finite value");
  ModuleModel& g = models_[static_cast<size_t>(gripper_index_)];
  const double wpu = settings_.gripper_width_per_unit;
  const double min_w = g.limits().min_position * wpu, max_w = g.limits().max_position * wpu;
  const double max_speed_m_s = g.limits().max_velocity * wpu;
  switch (msg.mode) {
    case G::MODE_HALT:
      g.RequestHalt();
      grip_mode_ = GripMode::kIdle;
      return;
    case G::MODE_RESET:
    case G::MODE_HOME:
    case G::MODE_MOVE:
    case G::MODE_GRIP:
      break;
    default:
      return Reject("GRIPPER_COMMAND with unknown mode " + std::to_string(msg.mode));
  }
  if (msg.mode == G::MODE_MOVE && (msg.width_m < min_w || msg.width_m > max_w || msg.speed_m_s < 0))
    return Reject("GRIPPER_COMMAND MOVE to " + std::to_string(msg.width_m) + " m outside [" +
                  std::to_string(min_w) + ", " + std::to_string(max_w) + "] or negative speed");
  if (msg.mode == G::MODE_GRIP &&
      (msg.force_n <= 0 || msg.force_n > settings_.gripper_max_force_n || msg.speed_m_s < 0))
    return Reject("GRIPPER_COMMAND GRIP force " + std::to_string(msg.force_n) + " N outside (0, " +
                  std::to_string(settings_.gripper_max_force_n) + "] or negative speed");
  if (estop_) return;
  if (msg.mode == G::MODE_RESET) {
    g.RequestReset();
    grip_mode_ = GripMode::kIdle;
    return;
  }
  if (!g.accepts_motion()) return;  // halted or in error: ignored until RESET
  object_detected_ = false;
  stall_since_utime_ = -1;
  if (msg.mode == G::MODE_HOME) {
    g.RequestHome();
    grip_mode_ = GripMode::kIdle;
    return;
  }
  if (!g.homed()) {
    g.LatchError(error_code::kNotHomed, 0);
    return Reject("gripper: motion before HOME");
  }
  const double speed_m_s = msg.speed_m_s > 0 ? std::min(msg.speed_m_s, max_speed_m_s)
                                             : settings_.gripper_default_speed_m_s;
  const double force_n = msg.mode == G::MODE_MOVE ? settings_.gripper_move_force_n : msg.force_n;
  grip_current_limit_a_ = force_n / settings_.gripper_newton_per_amp;
  g.SetCurrentLimit(grip_current_limit_a_);
  const double target = msg.mode == G::MODE_MOVE ? msg.width_m / wpu : g.limits().min_position;
  g.SetRamp(target, speed_m_s / wpu,
            std::min(settings_.gripper_acceleration_m_s2 / wpu, g.limits().max_acceleration));
  grip_mode_ = msg.mode == G::MODE_MOVE ? GripMode::kMove : GripMode::kGrip;
}

void ArmDriver::OnEstop(const vsgrasp_lcm::estop_t& msg) {
  if (!msg.engaged) {
    estop_ = false;  // nothing restarts: every module stays halted until RESET
    return;
  }
  if (!estop_) {
    for (ModuleModel& m : models_) m.RequestHalt();
    grip_mode_ = GripMode::kIdle;
  }
  estop_ = true;
}

void ArmDriver::CheckWatchdogs(int64_t now_utime) {
  for (int i = 0; i < arm_count_; ++i) {
    ModuleModel& m = models_[static_cast<size_t>(i)];
    if (m.motion() != MotionKind::kVelocity || !m.accepts_motion()) continue;
    if ((now_utime - m.last_velocity_command_utime()) * 1e-6 > settings_.velocity_watchdog_s) {
      m.LatchError(error_code::kWatchdog, 0);
      continue;
    }
    // The step goes at most dt + 10 ms ahead; one that would pass a limit is the
    // velocity command's limit violation (the simulator's module stops there in error).
    // A step back toward the range from just beyond it (a module stopped a hair past
    // its limit) is no violation.
    const StepTarget s = VelocityStep(m, now_utime, period_s_);
    const ModuleLimits& lim = m.limits();
    if ((s.target < lim.min_position && s.target < m.position()) ||
        (s.target > lim.max_position && s.target > m.position())) {
      m.LatchError(error_code::kPositionLimit, m5::state::kBeyondSoft);
      Reject("module " + std::to_string(m.id()) + ": velocity step to " + std::to_string(s.target) +
             " would pass its position limit");
    }
  }
}

CycleStats ArmDriver::Cycle(int64_t now_utime, Steady::time_point reply_deadline) {
  CycleStats stats;
  CheckWatchdogs(now_utime);
  ScheduleInput in;
  in.modules = &models_;
  in.gripper_index = gripper_index_;
  in.cycle = cycle_;
  in.now_utime = now_utime;
  in.period_s = period_s_;
  in.last_watchdog_utime = last_watchdog_utime_;
  in.watchdog_period_s = settings_.module_watchdog_period_s;
  last_cycle_ = ScheduleCycle(in);

  const size_t n = models_.size();
  std::vector<int> requests(n, 0), replies(n, 0);
  // The requests still waiting for their reply this cycle.
  std::vector<const ScheduledFrame*> outstanding;
  for (const ScheduledFrame& f : last_cycle_.frames) {
    // A request counts as asked even when the bus refused it: a dead adapter must
    // end in COMM_ERROR like a silent module.
    if (f.module_index >= 0) ++requests[static_cast<size_t>(f.module_index)];
    const CanResult r = bus_->Send(f.frame);
    if (!r.ok()) {
      ++stats.send_errors;
      continue;
    }
    ++stats.sent;
    if (f.module_index >= 0) {
      if (f.reply_dlc > 0) outstanding.push_back(&f);
      if (f.is_motion &&
          models_[static_cast<size_t>(f.module_index)].motion() == MotionKind::kVelocity) {
        models_[static_cast<size_t>(f.module_index)].OnStepSent(now_utime);
      }
    }
  }
  if (last_cycle_.watchdog_sent) last_watchdog_utime_ = now_utime;

  while (!outstanding.empty()) {
    const auto left = reply_deadline - Steady::now();
    const auto wait =
        std::max(std::chrono::milliseconds(0), std::chrono::ceil<std::chrono::milliseconds>(left));
    CanFrame frame;
    const CanResult r = bus_->Receive(&frame, wait);
    if (r.status == CanStatus::kTimeout) break;
    if (r.status == CanStatus::kError) {
      ++stats.garbage;
      if (left.count() <= 0) break;
      continue;
    }
    const m5::ReplyResult reply = m5::ParseReply(frame);
    if (!reply.ok()) {
      ++stats.garbage;
      continue;
    }
    const int index = IndexOf(reply.reply.module_id);
    if (index < 0) {
      ++stats.foreign;
      continue;
    }
    ++stats.replies;
    ++replies[static_cast<size_t>(index)];
    models_[static_cast<size_t>(index)].OnReply(reply.reply, now_utime);
    for (size_t k = 0; k < outstanding.size(); ++k) {
      if (m5::IsReplyTo(reply.reply, outstanding[k]->frame)) {
        outstanding.erase(outstanding.begin() + static_cast<long>(k));
        break;
      }
    }
  }
  for (size_t i = 0; i < n; ++i) {
    const bool was_lost = models_[i].comm_lost();
    models_[i].EndCycle(requests[i], replies[i]);
    if (!was_lost && models_[i].comm_lost()) {
      ++comm_errors_;
      stats.comm_loss = true;
      if (static_cast<int>(i) == gripper_index_) grip_mode_ = GripMode::kIdle;
    }
  }
  UpdateGripperDetection(now_utime);
  ++cycle_;
  return stats;
}

void ArmDriver::UpdateGripperDetection(int64_t now_utime) {
  if (gripper_index_ < 0 || grip_mode_ != GripMode::kGrip || object_detected_) return;
  const ModuleModel& g = models_[static_cast<size_t>(gripper_index_)];
  const double wpu = settings_.gripper_width_per_unit;
  const bool stalled = !g.ramp_pending() && std::abs(g.velocity() * wpu) < kStallSpeed_m_s;
  const bool at_limit = (g.state_word() & m5::state::kCurLimit) != 0 ||
                        std::abs(g.current()) >= kAtLimitFraction * grip_current_limit_a_;
  const bool wide = g.position() * wpu > settings_.gripper_min_object_width_m;
  if (stalled && at_limit && wide) {
    if (stall_since_utime_ < 0) stall_since_utime_ = now_utime;
    if ((now_utime - stall_since_utime_) * 1e-6 >= kStallTime_s - 1e-9) object_detected_ = true;
  } else {
    stall_since_utime_ = -1;
  }
}

vsgrasp_lcm::arm_status_t ArmDriver::ArmStatus(int64_t utime) {
  vsgrasp_lcm::arm_status_t msg{};
  msg.utime = utime;
  msg.seq = arm_seq_++;
  msg.num_modules = static_cast<int8_t>(arm_count_);
  for (int i = 0; i < arm_count_; ++i) {
    const ModuleModel& m = models_[static_cast<size_t>(i)];
    vsgrasp_lcm::arm_module_status_t s{};
    s.module_id = static_cast<int8_t>(m.id());
    s.position_rad = m.position();
    s.velocity_rad_s = m.velocity();
    s.current_a = m.current();
    s.state = static_cast<int32_t>(m.state_word());
    s.error_code = m.error_code();
    s.brake_active = (m.state_word() & m5::state::kBrakeActive) != 0;
    msg.modules.push_back(s);
  }
  return msg;
}

vsgrasp_lcm::gripper_status_t ArmDriver::GripperStatus(int64_t utime) {
  vsgrasp_lcm::gripper_status_t msg{};
  msg.utime = utime;
  msg.seq = gripper_seq_++;
  if (gripper_index_ < 0) return msg;
  const ModuleModel& g = models_[static_cast<size_t>(gripper_index_)];
  const double wpu = settings_.gripper_width_per_unit;
  msg.width_m = g.position() * wpu;
  msg.velocity_m_s = g.velocity() * wpu;
  msg.force_n = std::abs(g.current()) * settings_.gripper_newton_per_amp;
  msg.state = static_cast<int32_t>(g.state_word());
  msg.error_code = g.error_code();
  msg.object_detected = object_detected_;
  return msg;
}

}  // namespace vsgrasp::arm_driver
