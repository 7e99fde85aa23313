#include "drivers/arm/bus_scheduler.h"

#include <algorithm>
#include <cmath>

#include "common/base/assert.h"
#include "common/can/bus_load.h"
#include "common/m5/protocol.h"

namespace vsgrasp::arm_driver {
namespace {

using m5::MotionReply;
using m5::Parameter;

// The ROS driver's horizon beyond dt, and its cap on dt.
constexpr double kStepHorizon_s = 0.01;
constexpr double kMaxStepDt_s = 0.05;

void Add(CycleFrames* out, const CanFrame& f, int module, uint8_t reply_dlc, bool motion) {
  out->frames.push_back(ScheduledFrame{f, module, reply_dlc, motion});
}

}  // namespace

StepTarget VelocityStep(const ModuleModel& module, int64_t now_utime, double period_s) {
  double dt =
      module.last_step_utime() < 0 ? period_s : (now_utime - module.last_step_utime()) * 1e-6;
  dt = std::clamp(dt, 0.0, kMaxStepDt_s);
  const double horizon = dt + kStepHorizon_s;
  StepTarget s;
  s.target = module.position() + module.velocity_command() * horizon;
  s.time_ms = static_cast<uint16_t>(std::lround(horizon * 1000.0));
  return s;
}

CycleFrames ScheduleCycle(const ScheduleInput& in) {
  VSGRASP_DEMAND(in.modules != nullptr);
  const std::vector<ModuleModel>& modules = *in.modules;
  CycleFrames out;
  out.frames.reserve(4 * modules.size() + 3);
  std::vector<bool> busy(modules.size(), false);
  bool any_motion = false;
  for (size_t i = 0; i < modules.size(); ++i) {
    const ModuleModel& m = modules[i];
    const int id = m.id();
    const int mi = static_cast<int>(i);
    switch (m.pending_command()) {
      case PendingCommand::kHalt:
        Add(&out, m5::EncodeHalt(id), mi, m5::kCommandDlc, false);
        busy[i] = true;
        continue;
      case PendingCommand::kReset:
        Add(&out, m5::EncodeReset(id), mi, m5::kCommandDlc, false);
        busy[i] = true;
        continue;
      case PendingCommand::kHome:
        Add(&out, m5::EncodeHome(id), mi, m5::kCommandDlc, false);
        busy[i] = true;
        continue;
      case PendingCommand::kNone:
        break;
    }
    if (!m.accepts_motion()) continue;
    if (m.motion() == MotionKind::kVelocity) {
      const StepTarget s = VelocityStep(m, in.now_utime, in.period_s);
      Add(&out,
          m5::EncodeFstep(id, static_cast<float>(s.target), s.time_ms, MotionReply::kWithState), mi,
          m5::kMotionAckStateDlc, true);
      busy[i] = any_motion = true;
    } else if (m.motion() == MotionKind::kRamp && m.ramp_pending()) {
      if (m.current_limit_pending()) {
        Add(&out,
            m5::EncodeSetExtendedFloat(id, Parameter::kActFmaxCur,
                                       static_cast<float>(m.current_limit())),
            mi, m5::kSetExtendedAckDlc, false);
      }
      if (!m.ramp_velocity_written()) {
        Add(&out,
            m5::EncodeSetExtendedFloat(id, Parameter::kActFrampVel,
                                       static_cast<float>(m.ramp_velocity())),
            mi, m5::kSetExtendedAckDlc, false);
      }
      if (!m.ramp_acceleration_written()) {
        Add(&out,
            m5::EncodeSetExtendedFloat(id, Parameter::kActFrampAcc,
                                       static_cast<float>(m.ramp_acceleration())),
            mi, m5::kSetExtendedAckDlc, false);
      }
      Add(&out, m5::EncodeFramp(id, static_cast<float>(m.ramp_target()), MotionReply::kWithState),
          mi, m5::kMotionAckStateDlc, true);
      busy[i] = any_motion = true;
    }
  }
  if (any_motion) Add(&out, m5::EncodeStartMove(), -1, 0, false);
  for (size_t i = 0; i < modules.size(); ++i) {
    if (busy[i]) continue;
    const int mi = static_cast<int>(i);
    if (mi == in.gripper_index && in.cycle % 2 == 1) {
      Add(&out, m5::EncodeGetExtended(modules[i].id(), Parameter::kActFcur), mi, m5::kGetReplyDlc,
          false);
    } else {
      Add(&out, m5::EncodeGetExtended(modules[i].id(), Parameter::kActFposStateDio), mi,
          m5::kMotionAckStateDlc, false);
    }
  }
  if (!modules.empty()) {
    const size_t rr = static_cast<size_t>(in.cycle % static_cast<int64_t>(modules.size()));
    Add(&out, m5::EncodeGetExtended(modules[rr].id(), Parameter::kActState), static_cast<int>(rr),
        m5::kGetReplyDlc, false);
  }
  if (in.last_watchdog_utime < 0 ||
      (in.now_utime - in.last_watchdog_utime) * 1e-6 >= in.watchdog_period_s - 1e-9) {
    Add(&out, m5::EncodeWatchdogRefresh(), -1, 0, false);
    out.watchdog_sent = true;
  }
  return out;
}

CycleBudget BudgetOf(const CycleFrames& cycle, double cycle_hz, int bitrate_bps) {
  CycleBudget b;
  for (const ScheduledFrame& f : cycle.frames) {
    b.bits += CanFrameBits(f.frame, CanStuffing::kWorstCase);
    if (f.module_index < 0) {
      ++b.broadcasts;
    } else {
      ++b.requests;
    }
    if (f.reply_dlc > 0) {
      ++b.replies;
      b.bits += CanStandardFrameBits(f.reply_dlc, CanStuffing::kWorstCase);
    }
  }
  b.frames = b.requests + b.replies + b.broadcasts;
  b.wire_time_s = CanBitsTime_s(b.bits, bitrate_bps);
  b.load = CanBusLoad(b.bits, cycle_hz, bitrate_bps);
  return b;
}

namespace {

std::vector<ModuleModel> Models(int arm_modules, bool gripper) {
  std::vector<ModuleModel> models;
  ModuleInfo info;
  info.limits = {-2, 2, 1.5, 3};
  info.state_word = m5::state::kHome;
  for (int i = 0; i < arm_modules + (gripper ? 1 : 0); ++i) {
    info.id = i + 1;
    models.emplace_back(info, 5);
  }
  return models;
}

}  // namespace

CycleFrames WorstCaseCycle(int arm_modules, bool gripper) {
  std::vector<ModuleModel> models = Models(arm_modules, gripper);
  for (ModuleModel& m : models) {
    m.SetRamp(1.0, 0.5, 1.0);
    if (gripper && &m == &models.back()) m.SetCurrentLimit(2.0);
  }
  ScheduleInput in;
  in.modules = &models;
  in.gripper_index = gripper ? arm_modules : -1;
  in.last_watchdog_utime = -1;
  return ScheduleCycle(in);
}

CycleFrames VelocityCycle(int arm_modules, bool gripper) {
  std::vector<ModuleModel> models = Models(arm_modules, gripper);
  for (int i = 0; i < arm_modules; ++i) models[i].SetVelocity(0.5, 0);
  ScheduleInput in;
  in.modules = &models;
  in.gripper_index = gripper ? arm_modules : -1;
  in.now_utime = 10000;
  in.last_watchdog_utime = 0;  // not due
  return ScheduleCycle(in);
}

}  // namespace vsgrasp::arm_driver
