#pragma once

// A scripted M5 bus for the arm driver's tests: small PowerCube module simulators
// that answer what a host sends with common/m5/module_codec.h, behind an in-memory
// CanBus (ScriptedBus) or, for the pseudo-terminal test, driven by an SLCAN adapter
// thread (ScriptedModules alone).
//
// A module: position integrates the commanded motion (FSTEP: to its target in its
// time; FRAMP: at the ramp velocity; HOME: to 0 at half speed, then homed), set up by
// the motion command and started by START_MOVE (synchronised motion, as the driver
// uses it); HALT stops and holds until RESET; a target beyond its limits puts it in
// error (ERROR | BEYOND_SOFT) until RESET. A gripper module may have an object
// between its jaws: it cannot close past object_width, and there its current rises to
// the current limit (CURLIMIT). Faults: silent (answers nothing), garbage (answers
// frames that are no M5 reply), in error, losing every k-th reply.
//
// Time advances only by Advance(dt_s): the tests step it between cycles.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/can/can_bus.h"
#include "common/can/candump.h"
#include "common/m5/module_codec.h"
#include "common/m5/state_word.h"

namespace vsgrasp::test {

struct ScriptedModule {
  int id = 1;
  uint16_t version = 0x4612;
  double min_pos = -2, max_pos = 2, max_vel = 1.5, max_acc = 3;
  double position = 0;
  bool homed = true;
  bool error = false;
  bool beyond_soft = false;
  bool halted = false;
  double current = 0;
  double current_limit = 5;
  double ramp_vel = 1.0, ramp_acc = 1.0;
  // Gripper: the jaws cannot close below this (0: nothing between them).
  double object_width = 0;
  // Faults.
  bool silent = false;
  bool garbage = false;
  int lose_every = 0;  // drop every k-th reply (0: none)
  int replies_made = 0;

  // Motion.
  enum class Motion { kIdle, kStep, kRamp, kHome } motion = Motion::kIdle, pending = Motion::kIdle;
  double target = 0, speed = 0;  // the motion in progress
  double pending_target = 0, pending_speed = 0;
  int watchdog_refreshes = 0;
  int start_moves = 0;

  bool moving() const { return motion != Motion::kIdle; }

  uint32_t StateWord() const {
    namespace s = m5::state;
    uint32_t w = 0;
    if (error) w |= s::kError | s::kHalt;
    if (homed) w |= s::kHome;
    if (halted) w |= s::kHalt;
    if (beyond_soft) w |= s::kBeyondSoft;
    if (moving()) {
      w |= s::kMotion;
    } else {
      w |= s::kBrakeActive | s::kRampEnd;
    }
    if (object_width > 0 && current >= current_limit - 1e-9) w |= s::kCurLimit;
    return w;
  }
  uint8_t ShortState() const {
    uint8_t b = 0;
    if (error) b |= m5::short_state::kError;
    if (moving())
      b |= m5::short_state::kMotion;
    else
      b |= m5::short_state::kRampEnd;
    return b;
  }

  void Advance(double dt) {
    current = 0;
    if (motion == Motion::kIdle) return;
    const double step = speed * dt;
    const double d = target - position;
    double next = std::abs(d) <= step ? target : position + std::copysign(step, d);
    if (object_width > 0 && next < object_width) {
      current = current_limit;  // squeezing the object at the limit
      position = object_width;
      return;  // blocked: the motion never ends by itself
    }
    position = next;
    if (position == target) {
      if (motion == Motion::kHome) homed = true;
      motion = Motion::kIdle;
    }
  }

  // The reply to one request addressed to this module (or none).
  bool Answer(const m5::Request& q, CanFrame* reply) {
    using m5::Command;
    using m5::Parameter;
    switch (q.command) {
      case Command::kReset:
        error = beyond_soft = halted = false;
        *reply = m5::EncodeCommandAck(id, q.command);
        return true;
      case Command::kHome:
        if (!error && !halted) {
          pending = Motion::kHome;
          pending_target = 0;
          pending_speed = 0.5 * max_vel;
          motion = Motion::kHome;  // HOME starts by itself
          target = 0;
          speed = 0.5 * max_vel;
          pending = Motion::kIdle;
        }
        *reply = m5::EncodeCommandAck(id, q.command);
        return true;
      case Command::kHalt:
        halted = true;
        motion = pending = Motion::kIdle;
        *reply = m5::EncodeCommandAck(id, q.command);
        return true;
      case Command::kSetExtended:
        if (q.parameter == Parameter::kActFrampVel) ramp_vel = q.value_float;
        if (q.parameter == Parameter::kActFrampAcc) ramp_acc = q.value_float;
        if (q.parameter == Parameter::kActFmaxCur) current_limit = q.value_float;
        *reply = m5::EncodeSetExtendedAck(id, q.parameter);
        return true;
      case Command::kGetExtended:
        switch (q.parameter) {
          case Parameter::kDefVersion:
            *reply = m5::EncodeGetReplyUint16(id, q.parameter, version);
            return true;
          case Parameter::kActFminPos:
            *reply = m5::EncodeGetReplyFloat(id, q.parameter, static_cast<float>(min_pos));
            return true;
          case Parameter::kActFmaxPos:
            *reply = m5::EncodeGetReplyFloat(id, q.parameter, static_cast<float>(max_pos));
            return true;
          case Parameter::kActFmaxVel:
            *reply = m5::EncodeGetReplyFloat(id, q.parameter, static_cast<float>(max_vel));
            return true;
          case Parameter::kActFmaxAcc:
            *reply = m5::EncodeGetReplyFloat(id, q.parameter, static_cast<float>(max_acc));
            return true;
          case Parameter::kActFpos:
            *reply = m5::EncodeGetReplyFloat(id, q.parameter, static_cast<float>(position));
            return true;
          case Parameter::kActFcur:
            *reply = m5::EncodeGetReplyFloat(id, q.parameter, static_cast<float>(current));
            return true;
          case Parameter::kActState:
            *reply = m5::EncodeGetReplyUint32(id, q.parameter, StateWord());
            return true;
          case Parameter::kActFposStateDio:
            *reply =
                m5::EncodeGetReplyPosStateDio(id, static_cast<float>(position), ShortState(), 0);
            return true;
          default:
            return false;
        }
      case Command::kSetMotion: {
        const m5::MotionMode plain = m5::PlainMode(q.mode);
        if (!error && !halted) {
          if (q.motion_value < min_pos || q.motion_value > max_pos) {
            error = beyond_soft = true;
            motion = pending = Motion::kIdle;
          } else if (plain == m5::MotionMode::kFstep) {
            pending = Motion::kStep;
            pending_target = q.motion_value;
            pending_speed = std::abs(q.motion_value - position) / std::max(1e-3, q.time_ms * 1e-3);
          } else if (plain == m5::MotionMode::kFramp) {
            pending = Motion::kRamp;
            pending_target = q.motion_value;
            pending_speed = ramp_vel;
          }
        }
        if (m5::IsAcknowledgedMode(q.mode)) {
          *reply =
              m5::EncodeMotionStateReply(id, q.mode, static_cast<float>(position), ShortState(), 0);
        } else {
          *reply = m5::EncodeMotionEcho(id, q.mode);
        }
        return true;
      }
      default:
        return false;
    }
  }

  void OnBroadcast(const m5::Request& q) {
    if (q.command == m5::Command::kWatchdog) ++watchdog_refreshes;
    if (q.command == m5::Command::kHalt) {
      halted = true;
      motion = pending = Motion::kIdle;
    }
    if (q.command == m5::Command::kStartMove) {
      ++start_moves;
      if (pending != Motion::kIdle) {
        motion = pending;
        target = pending_target;
        speed = pending_speed;
        pending = Motion::kIdle;
      }
    }
  }
};

/// The modules of one bus: fed the host's frames, they say what to answer.
class ScriptedModules {
 public:
  ScriptedModule& Add(const ScriptedModule& m) {
    modules_[m.id] = m;
    return modules_[m.id];
  }
  ScriptedModule& operator[](int id) { return modules_.at(id); }
  bool Has(int id) const { return modules_.count(id) > 0; }

  /// The frames the modules put on the bus in answer to `frame`.
  std::vector<CanFrame> Handle(const CanFrame& frame) {
    std::vector<CanFrame> out;
    const m5::RequestResult r = m5::DecodeRequest(frame);
    if (!r.ok()) return out;
    if (r.request.broadcast) {
      for (auto& [id, m] : modules_) m.OnBroadcast(r.request);
      return out;
    }
    auto it = modules_.find(r.request.module_id);
    if (it == modules_.end()) return out;
    ScriptedModule& m = it->second;
    if (m.silent) return out;
    CanFrame reply;
    if (!m.Answer(r.request, &reply)) return out;
    ++m.replies_made;
    if (m.lose_every > 0 && m.replies_made % m.lose_every == 0) return out;
    if (m.garbage) {
      // On its reply id, but byte 0 is no M5 command.
      reply.dlc = 3;
      reply.data[0] = 0x55;
      reply.data[1] = 0xAA;
      reply.data[2] = 0x55;
    }
    out.push_back(reply);
    return out;
  }

  void Advance(double dt_s) {
    for (auto& [id, m] : modules_) m.Advance(dt_s);
  }

 private:
  std::map<int, ScriptedModule> modules_;
};

/// The in-memory bus: what the host sends goes to the modules at once, their
/// answers wait in a queue for Receive. Every frame both ways is logged as
/// candump -L text ("(T) can0 ID#DATA", T the bus's own time in s).
class ScriptedBus : public CanBus {
 public:
  ScriptedModules& modules() { return modules_; }

  CanResult Send(const CanFrame& frame) override {
    if (!IsValidCanFrame(frame)) return CanResult::Error("invalid frame");
    if (unplugged) return CanResult::Error("scripted: the adapter is unplugged");
    sent_.push_back(frame);
    log_.push_back(FormatCandumpLine(time_s_, "can0", frame));
    for (const CanFrame& r : modules_.Handle(frame)) {
      queue_.push_back(r);
      log_.push_back(FormatCandumpLine(time_s_, "can0", r));
    }
    return CanResult::Ok();
  }
  CanResult Receive(CanFrame* frame, std::chrono::milliseconds timeout) override {
    if (unplugged) return CanResult::Error("scripted: the adapter is unplugged");
    if (queue_.empty()) {
      // Nothing can arrive: a real bus would wait out the timeout.
      if (timeout.count() > 0)
        std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(5)));
      return CanResult::Timeout();
    }
    *frame = queue_.front();
    queue_.pop_front();
    return CanResult::Ok();
  }
  std::string Describe() const override { return "scripted"; }

  /// Every Send and Receive fails, as when a USB adapter is pulled out.
  bool unplugged = false;

  /// Advances the modules and the bus's time.
  void Advance(double dt_s) {
    modules_.Advance(dt_s);
    time_s_ += dt_s;
  }
  /// A frame as if a module had sent it (garbage, a late reply).
  void Inject(const CanFrame& frame) { queue_.push_back(frame); }

  const std::vector<CanFrame>& sent() const { return sent_; }
  std::vector<std::string> TakeLog() {
    std::vector<std::string> out;
    out.swap(log_);
    return out;
  }
  void ClearSent() { sent_.clear(); }
  /// Sent frames as candump text ("0E1#02").
  std::vector<std::string> SentText() const {
    std::vector<std::string> out;
    for (const CanFrame& f : sent_) out.push_back(FormatCandumpFrame(f));
    return out;
  }

 private:
  ScriptedModules modules_;
  std::deque<CanFrame> queue_;
  std::vector<CanFrame> sent_;
  std::vector<std::string> log_;
  double time_s_ = 0;
};

}  // namespace vsgrasp::test
