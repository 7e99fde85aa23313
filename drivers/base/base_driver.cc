#include "drivers/base/base_driver.h"

#include <cmath>
#include <cstdio>

#include "common/base/assert.h"

namespace vsgrasp::drivers {
namespace {

using Msg = vsgrasp_lcm::base_command_t;
using Status = vsgrasp_lcm::base_status_t;

std::int64_t Us(double s) { return static_cast<std::int64_t>(std::llround(s * 1e6)); }

double WrapPi(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace

const char* ToString(CommandVerdict verdict) {
  switch (verdict) {
    case CommandVerdict::kAccepted:
      return "accepted";
    case CommandVerdict::kRejectedNonFinite:
      return "BASE_COMMAND with a non-finite value";
    case CommandVerdict::kRejectedBeyondLimits:
      return "BASE_COMMAND beyond the speed limits";
    case CommandVerdict::kRejectedUnknownMode:
      return "BASE_COMMAND with an unknown mode";
    case CommandVerdict::kIgnoredInState:
      return "ignored: motors off, e-stopped or no contact with the base";
  }
  return "unknown";
}

BaseSerialDriver::BaseSerialDriver(const BaseDriverSettings& settings, ByteTransport* transport,
                                   arcos::BaseProtocol* protocol)
    : settings_(settings), transport_(transport), protocol_(protocol) {
  VSGRASP_DEMAND(transport != nullptr && protocol != nullptr);
  arcos::ValidateArcosGeometry(settings.geometry);
  ValidateBaseDriverSettings(settings);
}

std::int64_t BaseSerialDriver::protocol_errors() const {
  const arcos::FramingErrors f = protocol_->framing_errors();
  return static_cast<std::int64_t>(f.bad_checksum + f.bad_length) + malformed_status_ +
         garbage_reads_;
}

CommandVerdict BaseSerialDriver::OnCommand(const Msg& command, std::int64_t now_us) {
  // Validate the whole message first (sim_process.cc OnBase).
  if (!std::isfinite(command.v_m_s) || !std::isfinite(command.w_rad_s)) {
    ++rejected_commands_;
    return CommandVerdict::kRejectedNonFinite;
  }
  if (command.mode != Msg::MODE_VELOCITY && command.mode != Msg::MODE_STOP &&
      command.mode != Msg::MODE_ENABLE) {
    ++rejected_commands_;
    return CommandVerdict::kRejectedUnknownMode;
  }
  if (command.mode == Msg::MODE_VELOCITY) {
    if (std::abs(command.v_m_s) > settings_.geometry.max_v_m_s ||
        std::abs(command.w_rad_s) > settings_.geometry.max_w_rad_s ||
        protocol_->EncodeVelocity(command.v_m_s, command.w_rad_s).limited) {
      ++rejected_commands_;
      return CommandVerdict::kRejectedBeyondLimits;
    }
    if (!enabled_ || estopped_ || link_lost_) return CommandVerdict::kIgnoredInState;
    mode_ = Mode::kVelocity;
    v_m_s_ = command.v_m_s;
    w_rad_s_ = command.w_rad_s;
  } else {
    if (command.mode == Msg::MODE_ENABLE) {
      // ENABLE 1 when the driver had the motors off or the base reports them off.
      if (!enabled_ || !state_.motors_enabled) enable_pending_ = true;
      enabled_ = true;
      estopped_ = false;
    }
    if (mode_ != Mode::kStop || watchdog_stopped_) {
      stop_confirmed_ = false;
      stop_started_us_ = now_us;
    }
    mode_ = Mode::kStop;
    v_m_s_ = w_rad_s_ = 0;
  }
  last_command_us_ = now_us;
  watchdog_stopped_ = false;
  Accept(command);
  return CommandVerdict::kAccepted;
}

void BaseSerialDriver::Accept(const Msg& command) {
  trace_pending_ = true;
  pending_.command_utime = command.utime;
  pending_.source_image_utime = command.source_image_utime;
}

void BaseSerialDriver::OnEstop(bool engaged, std::int64_t now_us) {
  if (!engaged) return;  // released: the base waits for MODE_ENABLE (as the simulator's)
  estopped_ = true;
  mode_ = Mode::kStop;
  v_m_s_ = w_rad_s_ = 0;
  stop_confirmed_ = false;
  stop_started_us_ = now_us;
  if (connected_) Send(protocol_->EncodeEStop());  // now; then every cycle while latched
}

void BaseSerialDriver::Send(const arcos::WireBytes& bytes) {
  if (!bytes.empty()) transport_->Write(bytes.data(), bytes.size);
}

void BaseSerialDriver::ReadLine(std::int64_t now_us) {
  // Bounded, so a line flooding bytes cannot hold the cycle: 16 reads of 256
  // bytes is 4 KB a cycle, 200 KB/s at 50 Hz, beyond any serial rate.
  std::uint8_t buffer[256];
  for (int reads = 0; reads < 16; ++reads) {
    const std::size_t n = transport_->Read(buffer, sizeof buffer, std::chrono::milliseconds(0));
    if (n == 0) break;
    const arcos::FramingErrors before = protocol_->framing_errors();
    std::size_t at = 0;
    arcos::PacketView packet;
    while (true) {
      while (protocol_->NextPacket(&packet)) OnPacket(packet, now_us);
      if (at == n) break;
      at += protocol_->Write(buffer + at, n - at);
    }
    const arcos::FramingErrors after = protocol_->framing_errors();
    const bool counted =
        after.bad_checksum != before.bad_checksum || after.bad_length != before.bad_length;
    if (after.skipped_bytes != before.skipped_bytes && !counted) ++garbage_reads_;
    if (after.skipped_bytes != before.skipped_bytes || counted) {
      error_until_us_ = now_us + Us(settings_.status_timeout_s);
    }
  }
}

void BaseSerialDriver::OnPacket(const arcos::PacketView& packet, std::int64_t now_us) {
  if (!connected_) {
    const arcos::ConnectStep step = protocol_->Connect(&packet, now_us);
    Send(step.send);
    connect_detail_ = step.detail;
    if (step.state == arcos::ConnectState::kConnected) OnConnected(now_us);
    return;
  }
  const arcos::PacketResult result = protocol_->OnPacket(packet, now_us, &state_);
  if (result.kind == arcos::PacketKind::kMalformed) {
    ++malformed_status_;
    error_until_us_ = now_us + Us(settings_.status_timeout_s);
  } else if (result.kind == arcos::PacketKind::kStatus) {
    ++sip_count_;
    last_sip_us_ = now_us;
    status_utime_ = now_us;
    if (stop_started_us_ >= 0 && now_us > stop_started_us_ && state_.v_m_s == 0 &&
        state_.w_rad_s == 0) {
      stop_confirmed_ = true;
    }
  }
}

void BaseSerialDriver::OnConnected(std::int64_t now_us) {
  connected_ = true;
  connect_detail_.clear();
  // The connect sequence ends at the first status packet, which the protocol
  // has not read as status: the next one starts the odometry. Until then the
  // link counts as alive from now.
  last_sip_us_ = now_us;
}

void BaseSerialDriver::LoseConnection() {
  // Keep the pose: the new connection's odometry starts at zero again.
  if (sip_count_ > 0) {
    const double c = std::cos(yaw0_rad_), s = std::sin(yaw0_rad_);
    x0_m_ += c * state_.x_m - s * state_.y_m;
    y0_m_ += s * state_.x_m + c * state_.y_m;
    yaw0_rad_ = WrapPi(yaw0_rad_ + state_.yaw_rad);
  }
  const arcos::BaseState kept = state_;
  state_ = arcos::BaseState{};
  state_.battery_v = kept.battery_v;
  state_.status_count = kept.status_count;
  protocol_->Disconnect();
  connected_ = false;
  connect_detail_ = "reconnecting: no status packet";
  enabled_ = false;
  enable_pending_ = false;
  mode_ = Mode::kStop;
  v_m_s_ = w_rad_s_ = 0;
  ++reconnects_;
}

void BaseSerialDriver::Cycle(std::int64_t now_us) {
  ReadLine(now_us);
  if (connected_ && now_us - last_sip_us_ > Us(settings_.reconnect_after_s)) LoseConnection();
  if (!connected_) {
    const arcos::ConnectStep step = protocol_->Connect(nullptr, now_us);
    Send(step.send);
    connect_detail_ = step.detail;
    if (step.state == arcos::ConnectState::kConnected) {
      OnConnected(now_us);
    } else if (step.state == arcos::ConnectState::kFailed) {
      // Report it and start over: a base switched on later still connects.
      ++connect_failures_;
      std::fprintf(stderr, "vsgrasp-base-driver: %s\n", step.detail.c_str());
      protocol_->Disconnect();
    }
  }
  // The command watchdog, exactly as the simulator's (>= watchdog_s).
  if (last_command_us_ < 0 || now_us - last_command_us_ >= Us(settings_.watchdog_s)) {
    if (!watchdog_stopped_) {
      stop_confirmed_ = false;
      stop_started_us_ = now_us;
    }
    watchdog_stopped_ = true;
  }
  link_lost_ = !connected_ || now_us - last_sip_us_ > Us(settings_.status_timeout_s);
  comm_fault_ = link_lost_ || now_us < error_until_us_;
  if (link_lost_ && mode_ == Mode::kVelocity) {
    mode_ = Mode::kStop;
    v_m_s_ = w_rad_s_ = 0;
    stop_confirmed_ = false;
    stop_started_us_ = now_us;
  }
  if (connected_) WriteOutputs(now_us);
}

void BaseSerialDriver::WriteOutputs(std::int64_t now_us) {
  if (enable_pending_) {
    Send(protocol_->EncodeEnableMotors(true));
    enable_pending_ = false;
  }
  const bool stopping = watchdog_stopped_ || mode_ == Mode::kStop;
  const bool driving = !estopped_ && enabled_ && !link_lost_ && !stopping;
  if (!driving) residual_v_m_s_ = residual_w_rad_s_ = 0;
  if (estopped_) {
    Send(protocol_->EncodeEStop());
  } else if (!enabled_) {
    Send(state_.motors_enabled ? protocol_->EncodeEnableMotors(false)
                               : protocol_->EncodeKeepAlive());
  } else if (link_lost_ || (stopping && !stop_confirmed_)) {
    Send(protocol_->EncodeStop());
  } else if (stopping) {
    Send(protocol_->EncodeKeepAlive());
  } else {
    // Error diffusion: the wire carries speeds in steps (VEL2: 20 mm/s a
    // track), so a slow request, the controller's last milliradians of a
    // turn (0.006 rad/s is 1.8 mm/s a track), would round to no motion at all,
    // every cycle.
    // What one command could not carry is added to the next, so that the mean
    // of what is sent is what was asked; the error stays within half a step a
    // track, as each command rounds to the nearest.
    double v = v_m_s_ + residual_v_m_s_, w = w_rad_s_ + residual_w_rad_s_;
    arcos::VelocityBytes vel = protocol_->EncodeVelocity(v, w);
    if (vel.limited) {  // the carried part pushed it over a limit: the request alone
      v = v_m_s_;
      w = w_rad_s_;
      vel = protocol_->EncodeVelocity(v, w);
    }
    VSGRASP_DEMAND(!vel.limited);  // OnCommand refused what the wire cannot carry
    residual_v_m_s_ = v - vel.v_sent_m_s;
    residual_w_rad_s_ = w - vel.w_sent_rad_s;
    Send(vel.bytes);
  }
  if (trace_pending_) {
    trace_ = pending_;
    trace_.applied_utime = now_us;
    trace_pending_ = false;
  }
}

void BaseSerialDriver::FillStatus(Status* b) {
  b->utime = status_utime_;
  b->seq = seq_++;
  const double c = std::cos(yaw0_rad_), s = std::sin(yaw0_rad_);
  b->x_m = x0_m_ + c * state_.x_m - s * state_.y_m;
  b->y_m = y0_m_ + s * state_.x_m + c * state_.y_m;
  b->yaw_rad = WrapPi(yaw0_rad_ + state_.yaw_rad);
  b->v_m_s = state_.v_m_s;
  b->w_rad_s = state_.w_rad_s;
  std::int32_t f = 0;
  if (state_.motors_enabled) f |= Status::FLAG_MOTORS_ENABLED;
  if (watchdog_stopped_) f |= Status::FLAG_WATCHDOG_STOPPED;
  if (state_.bumper_front) f |= Status::FLAG_BUMPER_FRONT;
  if (state_.bumper_rear) f |= Status::FLAG_BUMPER_REAR;
  if (state_.battery_v > 0 && state_.battery_v < settings_.battery_low_v) {
    f |= Status::FLAG_BATTERY_LOW;
  }
  if (state_.left_stalled || state_.right_stalled) f |= Status::FLAG_MOTOR_FAULT;
  if (estopped_) f |= Status::FLAG_ESTOPPED;
  if (comm_fault_) f |= Status::FLAG_COMM_FAULT;
  b->flags = f;
  b->battery_v = state_.battery_v;
  b->last_command_utime = trace_.command_utime;
  b->last_command_applied_utime = trace_.applied_utime;
  b->last_command_source_image_utime = trace_.source_image_utime;
}

}  // namespace vsgrasp::drivers
