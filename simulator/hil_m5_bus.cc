#include "simulator/hil_m5_bus.h"

#include <cmath>

#include "common/base/assert.h"
#include "common/m5/state_word.h"

namespace vsgrasp::sim {
namespace {

// The wire carries single-precision floats, and a module compares them with
// its own limits, which are floats too: a target the host meant as the limit
// arrives as float(limit), a little above or below the model's double limit
// (float(0.068) = 0.0680000037). Such a value is the limit.
double SnapToLimit(double value, double lo, double hi) {
  if (static_cast<float>(value) == static_cast<float>(lo)) return lo;
  if (static_cast<float>(value) == static_cast<float>(hi)) return hi;
  return value;
}

using m5::Command;
using m5::MotionMode;
using m5::Parameter;

}  // namespace

HilM5Bus::HilM5Bus(std::array<PowercubeModule*, 4> arm, GripperModel* gripper,
                   const HilM5Options& options, HilWireFaults* faults)
    : arm_(arm), gripper_(gripper), options_(options), faults_(faults) {
  for (int i = 0; i < 4; ++i) {
    VSGRASP_DEMAND(arm_[i] != nullptr);
    nodes_[i].id = options.arm_ids[i];
    nodes_[i].index = i;
    nodes_[i].max_current_a = static_cast<float>(kArmDefaultMaxCurrentA);
  }
  VSGRASP_DEMAND(gripper_ != nullptr);
  nodes_[4].id = options.gripper_id;
  nodes_[4].index = 4;
  nodes_[4].max_current_a = static_cast<float>(kGripperMaxCurrentA);
  for (const Node& a : nodes_) {
    VSGRASP_THROW_UNLESS(m5::IsValidModuleId(a.id));
    for (const Node& b : nodes_) VSGRASP_THROW_UNLESS(&a == &b || a.id != b.id);
  }
  VSGRASP_THROW_UNLESS(options.watchdog_s > 0);
}

void HilM5Bus::SetMeasured(int index, const JointMeasurement& measurement) {
  measured_.at(static_cast<size_t>(index)) = measurement;
}

double HilM5Bus::GripperCurrentA(double force_n) const {
  return -std::abs(force_n) * kGripperMaxCurrentA / gripper_->limits().max_force_n;
}

void HilM5Bus::Receive(const uint8_t* bytes, size_t n, double now_s, std::string* out) {
  SlcanAdapterStep step;
  for (size_t i = 0; i < n; ++i) {
    if (!adapter_.Push(bytes[i], &step)) continue;
    ++stats_.host_lines;
    if (!step.accepted) ++stats_.adapter_refusals;
    out->append(step.reply, step.reply_length);  // the adapter answers first ...
    if (step.command == SlcanHostCommand::kTransmit && step.accepted) {
      OnFrame(step.frame, now_s, out);  // ... then the module, 0.2 ms later
    }
  }
}

void HilM5Bus::Tick(double now_s) {
  for (Node& node : nodes_) {
    if (!node.watchdog_armed || now_s - node.last_refresh_s <= options_.watchdog_s) continue;
    node.watchdog_armed = false;
    node.step_latched = false;
    ++stats_.watchdog_expiries;
    if (IsGripper(node)) {
      gripper_->Halt();
    } else {
      arm_[node.index]->WatchdogExpired();
    }
  }
}

HilM5Bus::Node* HilM5Bus::Find(int id) {
  for (Node& node : nodes_) {
    if (node.id == id) return &node;
  }
  return nullptr;
}

void HilM5Bus::OnFrame(const CanFrame& frame, double now_s, std::string* out) {
  ++stats_.frames;
  if (faults_ != nullptr && faults_->DropRequest()) {
    ++stats_.dropped_requests;
    return;
  }
  const m5::RequestResult decoded = m5::DecodeRequest(frame);
  if (!decoded.ok()) {
    ++stats_.not_requests;
    return;
  }
  const m5::Request& request = decoded.request;
  if (request.broadcast) {
    Broadcast(request, now_s);
    return;
  }
  Node* node = Find(request.module_id);
  if (node == nullptr || (faults_ != nullptr && faults_->Silent(node->id, now_s))) {
    ++stats_.unanswered;
    return;
  }
  CanFrame reply;
  if (!Handle(node, request, now_s, &reply)) return;
  Emit(reply, out);
}

void HilM5Bus::Emit(const CanFrame& frame, std::string* out) {
  if (faults_ != nullptr && faults_->DropReply()) {
    ++stats_.dropped_replies;
    return;
  }
  char line[kSlcanMaxLineChars];
  const size_t n = SlcanAdapter::EncodeReceived(frame, line, sizeof line);
  VSGRASP_DEMAND(n > 0);
  out->append(line, n);
  ++stats_.replies;
}

void HilM5Bus::Broadcast(const m5::Request& request, double now_s) {
  if (request.command == Command::kStartMove) ++stats_.start_moves;
  for (Node& node : nodes_) {
    if (faults_ != nullptr && faults_->Silent(node.id, now_s)) continue;
    switch (request.command) {
      case Command::kReset:
      case Command::kHome:
      case Command::kHalt: {
        CanFrame unused;
        Handle(&node, request, now_s, &unused);  // as addressed, but nobody answers
        break;
      }
      case Command::kWatchdog:
        node.watchdog_armed = true;
        node.last_refresh_s = now_s;
        break;
      case Command::kStartMove:
        if (node.step_latched && !IsGripper(node)) {
          node.step_latched = false;
          Count(arm_[node.index]->MoveStep(node.step_target, node.step_time_s, now_s));
        }
        break;
      default:  // SAVE_POS: nothing to save
        break;
    }
  }
}

void HilM5Bus::Count(ModuleCommandStatus status) {
  if (status == ModuleCommandStatus::kRejectedNonFinite) ++stats_.rejected;
}

void HilM5Bus::Count(GripperCommandStatus status) {
  if (status == GripperCommandStatus::kRejectedNonFinite ||
      status == GripperCommandStatus::kRejectedInvalid) {
    ++stats_.rejected;
  }
}

int32_t HilM5Bus::StateWord(const Node& node) const {
  return IsGripper(node) ? gripper_->state() : arm_[node.index]->state();
}

uint8_t HilM5Bus::ShortState(const Node& node) const {
  const uint32_t s = static_cast<uint32_t>(StateWord(node));
  uint8_t b = 0;
  if (s & m5::state::kError) b |= m5::short_state::kError;
  if (s & m5::state::kMotion) b |= m5::short_state::kMotion;
  if (s & m5::state::kRampEnd) b |= m5::short_state::kRampEnd;
  return b;
}

bool HilM5Bus::Handle(Node* node, const m5::Request& request, double now_s, CanFrame* reply) {
  const int id = node->id;
  const bool gripper = IsGripper(*node);
  switch (request.command) {
    case Command::kReset:
      node->step_latched = false;
      if (gripper) {
        Count(gripper_->Reset());
      } else {
        Count(arm_[node->index]->Reset(now_s));
      }
      *reply = m5::EncodeCommandAck(id, request.command);
      return true;
    case Command::kHome:
      if (gripper) {
        Count(gripper_->Home());
      } else {
        Count(arm_[node->index]->Home(now_s));
      }
      *reply = m5::EncodeCommandAck(id, request.command);
      return true;
    case Command::kHalt:
      node->step_latched = false;
      if (gripper) {
        Count(gripper_->Halt());
      } else {
        Count(arm_[node->index]->Halt(now_s));
      }
      *reply = m5::EncodeCommandAck(id, request.command);
      return true;
    case Command::kSetExtended:
      switch (request.parameter) {
        case Parameter::kActFrampVel:
          node->ramp_velocity = request.value_float;
          break;
        case Parameter::kActFrampAcc:
          node->ramp_acceleration = request.value_float;
          break;
        case Parameter::kActFmaxCur:
          node->max_current_a = request.value_float;
          break;
        case Parameter::kActConfig:
          node->act_config = request.value_uint32;
          break;
        default:  // the limits: robot.xml's, not the host's
          ++stats_.ignored_writes;
          break;
      }
      *reply = m5::EncodeSetExtendedAck(id, request.parameter);
      return true;
    case Command::kGetExtended:
      if (HandleGet(*node, request.parameter, reply)) return true;
      ++stats_.unsupported;
      return false;
    case Command::kSetMotion: {
      HandleMotion(node, request, now_s);
      if (!m5::IsAcknowledgedMode(request.mode)) {
        *reply = m5::EncodeMotionEcho(id, request.mode);
      } else {
        *reply = m5::EncodeMotionStateReply(id, request.mode,
                                            static_cast<float>(measured_[node->index].position),
                                            ShortState(*node), 0);
      }
      return true;
    }
    default:  // broadcast-only commands never arrive addressed (DecodeRequest)
      return false;
  }
}

bool HilM5Bus::HandleGet(const Node& node, Parameter parameter, CanFrame* reply) {
  const int id = node.id;
  const JointMeasurement& m = measured_[node.index];
  const bool gripper = IsGripper(node);
  double min_pos = 0, max_pos = 0, max_vel = 0, max_acc = 0;
  if (gripper) {
    max_pos = gripper_->limits().max_width_m;
    max_vel = gripper_->limits().max_speed_m_s;
    max_acc = kGripperMaxAcceleration_m_s2;
  } else {
    const ModuleLimits& l = arm_[node.index]->limits();
    min_pos = l.soft_min_rad;
    max_pos = l.soft_max_rad;
    max_vel = l.max_velocity_rad_s;
    max_acc = l.max_acceleration_rad_s2;
  }
  auto f = [&](double v) {
    *reply = m5::EncodeGetReplyFloat(id, parameter, static_cast<float>(v));
    return true;
  };
  switch (parameter) {
    case Parameter::kDefVersion:
      *reply = m5::EncodeGetReplyUint16(id, parameter, kSimModuleVersion);
      return true;
    case Parameter::kDefSerialNo:
      *reply = m5::EncodeGetReplyUint32(id, parameter, kSimSerialBase + static_cast<uint32_t>(id));
      return true;
    case Parameter::kDefConfig:
      *reply = m5::EncodeGetReplyUint32(id, parameter, 0);
      return true;
    case Parameter::kActConfig:
      *reply = m5::EncodeGetReplyUint32(id, parameter, node.act_config);
      return true;
    case Parameter::kActState:
      *reply = m5::EncodeGetReplyUint32(id, parameter, static_cast<uint32_t>(StateWord(node)));
      return true;
    case Parameter::kActFpos:
      return f(m.position);
    case Parameter::kActFvel:
      return f(m.velocity);
    case Parameter::kActFcur:
      return f(m.current_a);
    case Parameter::kActFminPos:
      return f(min_pos);
    case Parameter::kActFmaxPos:
      return f(max_pos);
    case Parameter::kActFmaxVel:
      return f(max_vel);
    case Parameter::kActFmaxAcc:
      return f(max_acc);
    case Parameter::kActFmaxCur:
      return f(node.max_current_a);
    case Parameter::kActFrampVel:
      return f(node.ramp_velocity);
    case Parameter::kActFrampAcc:
      return f(node.ramp_acceleration);
    case Parameter::kActFposStateDio:
      *reply =
          m5::EncodeGetReplyPosStateDio(id, static_cast<float>(m.position), ShortState(node), 0);
      return true;
    default:  // the encoder-tick parameters
      return false;
  }
}

void HilM5Bus::HandleMotion(Node* node, const m5::Request& request, double now_s) {
  const MotionMode mode = m5::PlainMode(request.mode);
  const double value = request.motion_value;
  if (IsGripper(*node)) {
    switch (mode) {
      case MotionMode::kFramp: {
        const double width_m = SnapToLimit(value, 0.0, gripper_->limits().max_width_m);
        if (width_m == 0.0 && node->max_current_a > 0) {
          Count(gripper_->Grip(std::min(node->max_current_a / kGripperMaxCurrentA, 1.0) *
                                   gripper_->limits().max_force_n,
                               node->ramp_velocity));
        } else {
          Count(gripper_->Move(width_m, node->ramp_velocity));
        }
        return;
      }
      case MotionMode::kFcur:
        if (value < 0) {
          Count(gripper_->Grip(-value * gripper_->limits().max_force_n / kGripperMaxCurrentA,
                               node->ramp_velocity));
        } else if (value > 0) {
          Count(gripper_->Move(gripper_->limits().max_width_m, node->ramp_velocity));
        } else {
          ++stats_.rejected;
        }
        return;
      default:
        ++stats_.unsupported;
        return;
    }
  }
  PowercubeModule* module = arm_[node->index];
  switch (mode) {
    case MotionMode::kFramp:
      Count(module->MoveRamp(
          SnapToLimit(value, module->limits().soft_min_rad, module->limits().soft_max_rad),
          node->ramp_velocity, node->ramp_acceleration, now_s));
      return;
    case MotionMode::kFvel:
      Count(module->MoveVelocity(value, now_s));
      return;
    case MotionMode::kFstep:
      node->step_latched = true;
      node->step_target = value;
      node->step_time_s = request.time_ms * 1e-3;
      return;
    default:  // FCUR: the arm's joint servo has no current mode
      ++stats_.unsupported;
      return;
  }
}

}  // namespace vsgrasp::sim
