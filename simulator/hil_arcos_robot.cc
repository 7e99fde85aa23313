#include "simulator/hil_arcos_robot.h"

#include <algorithm>
#include <cmath>

#include "common/arcos/commands.h"
#include "common/arcos/sip.h"
#include "common/base/assert.h"

namespace vsgrasp::sim {
namespace {

namespace cmd = arcos::command;
constexpr double kDeg = M_PI / 180.0;

arcos::Packet OneByte(uint8_t b) {
  arcos::Packet p;
  p.Push(b);
  return p;
}

int16_t Int16Of(double v) {
  const long r = std::lround(v);
  return static_cast<int16_t>(std::clamp<long>(r, -32768, 32767));
}

}  // namespace

const char* ToString(HilArcosRobot::Stage stage) {
  switch (stage) {
    case HilArcosRobot::Stage::kSync0:
      return "waiting for SYNC0";
    case HilArcosRobot::Stage::kSync1:
      return "waiting for SYNC1";
    case HilArcosRobot::Stage::kSync2:
      return "waiting for SYNC2";
    case HilArcosRobot::Stage::kSynced:
      return "synced, waiting for OPEN";
    case HilArcosRobot::Stage::kOpen:
      return "open";
  }
  return "?";
}

HilArcosRobot::HilArcosRobot(BaseDriver* base, const HilArcosOptions& options,
                             HilWireFaults* faults)
    : base_(base), options_(options), faults_(faults) {
  VSGRASP_DEMAND(base_ != nullptr);
  arcos::ValidateArcosGeometry(options.geometry);
  VSGRASP_THROW_UNLESS(options.sip_period_s > 0 && options.watchdog_s > 0 &&
                       options.battery_v >= 0 && options.battery_v <= 25.5);
  arcos::Packet probe;
  VSGRASP_THROW_UNLESS(arcos::EncodeSync2Reply(options.identity, &probe));
}

void HilArcosRobot::Receive(const uint8_t* bytes, size_t n, double now_s, std::string* out) {
  parser_.Feed(bytes, n, [&](const arcos::Packet& p) { OnPacket(p, now_s, out); });
}

void HilArcosRobot::Send(const arcos::Packet& packet, std::string* out) {
  arcos::Frame frame = arcos::FramePacket(packet);
  if (faults_ != nullptr && faults_->CorruptArcosPacket()) {
    frame.bytes[frame.size - 1] ^= 0x01;  // the checksum's low byte: never valid after
    ++stats_.corrupted_sent;
  }
  out->append(reinterpret_cast<const char*>(frame.data()), frame.size);
}

void HilArcosRobot::Hold(double v_m_s, double w_rad_s, double now_s) {
  held_v_m_s_ = v_m_s;
  held_w_rad_s_ = w_rad_s;
  holding_ = true;
  base_->CommandVelocity(v_m_s, w_rad_s, now_s);
}

void HilArcosRobot::StopHolding() {
  holding_ = false;
  held_v_m_s_ = held_w_rad_s_ = 0;
}

void HilArcosRobot::OnPacket(const arcos::Packet& packet, double now_s, std::string* out) {
  ++stats_.packets;
  arcos::ClientCommand c;
  if (arcos::DecodeCommand(packet, &c) != arcos::CommandError::kOk) {
    ++stats_.bad_commands;
    return;
  }
  last_packet_s_ = now_s;
  // The handshake: the numbers 0, 1, 2 in order, each echoed. Until OPEN a SYNC0
  // starts it again (a client whose SYNC2 reply was lost retries from SYNC0).
  const bool restart = stage_ == Stage::kSynced && c.number == cmd::kSync0;
  if (stage_ == Stage::kSync0 || stage_ == Stage::kSync1 || stage_ == Stage::kSync2 || restart) {
    if (c.number == cmd::kSync0) {
      Send(OneByte(cmd::kSync0), out);
      stage_ = Stage::kSync1;
    } else if (c.number == cmd::kSync1 && stage_ == Stage::kSync1) {
      Send(OneByte(cmd::kSync1), out);
      stage_ = Stage::kSync2;
    } else if (c.number == cmd::kSync2 && stage_ == Stage::kSync2) {
      arcos::Packet reply;
      arcos::EncodeSync2Reply(options_.identity, &reply);  // checked in the constructor
      Send(reply, out);
      stage_ = Stage::kSynced;
    } else {
      ++stats_.out_of_sequence;
    }
    return;
  }
  const bool open = stage_ == Stage::kOpen;
  const double divisor_m_s = options_.geometry.vel2_divisor_mm_s * 1e-3;
  switch (c.number) {
    case cmd::kPulse:
      return;
    case cmd::kOpen:
      if (!open) {
        stage_ = Stage::kOpen;
        base_->CommandDisable();  // ARCOS starts with the motors off
        StopHolding();
        next_sip_s_ = now_s;
      }
      return;
    case cmd::kClose:
      base_->CommandStop(now_s);
      base_->CommandDisable();
      StopHolding();
      stage_ = Stage::kSync0;
      return;
    default:
      break;
  }
  if (!open) {
    ++stats_.ignored_closed;
    return;
  }
  switch (c.number) {
    case cmd::kEnable:
      if (c.value == 1) {
        base_->CommandEnable(now_s);
      } else {
        base_->CommandDisable();
      }
      StopHolding();
      return;
    case cmd::kVel:
      Hold(c.value * 1e-3, held_w_rad_s_, now_s);
      return;
    case cmd::kRvel:
    case cmd::kRotate:
      Hold(held_v_m_s_, c.value * kDeg, now_s);
      return;
    case cmd::kVel2: {
      const double right = c.right_units * divisor_m_s, left = c.left_units * divisor_m_s;
      Hold(0.5 * (right + left), (right - left) / options_.geometry.track_width_m, now_s);
      return;
    }
    case cmd::kStop:
      base_->CommandStop(now_s);
      StopHolding();
      return;
    case cmd::kEStop:
      base_->EStop();
      StopHolding();
      return;
    default:
      ++stats_.bad_commands;  // DecodeCommand knows no other numbers
      return;
  }
}

arcos::Sip HilArcosRobot::CurrentSip() const {
  const arcos::ArcosGeometry& g = options_.geometry;
  arcos::Sip sip;
  const double v = base_->track_v_m_s(), w = base_->track_w_rad_s();
  sip.type = (v != 0.0 || w != 0.0) ? arcos::kSipMoving : arcos::kSipStopped;
  // The counts wrap at 2^15 (two's complement keeps the low bits of a negative one).
  const auto counts = [&](double m) {
    return static_cast<uint16_t>(std::llround(m * 1e3 / g.mm_per_count) &
                                 (arcos::kPositionModulus - 1));
  };
  sip.x_count = counts(base_->odom_x_m());
  sip.y_count = counts(base_->odom_y_m());
  sip.heading = Int16Of(base_->odom_yaw_rad() / g.rad_per_angle_unit);
  const double half = 0.5 * w * g.track_width_m;
  sip.left_velocity = Int16Of((v - half) * 1e3 / g.mm_s_per_velocity_unit);
  sip.right_velocity = Int16Of((v + half) * 1e3 / g.mm_s_per_velocity_unit);
  sip.battery_dv = static_cast<uint8_t>(std::lround(options_.battery_v * 10));
  const int32_t flags = base_->flags();
  sip.front_bumpers = (flags & BaseFlags::kBumperFront) ? 1 : 0;
  sip.rear_bumpers = (flags & BaseFlags::kBumperRear) ? 1 : 0;
  sip.control = sip.heading;
  sip.flags = (flags & BaseFlags::kMotorsEnabled) ? arcos::kSipFlagMotorsEnabled : 0;
  sip.timer = static_cast<uint16_t>(stats_.sips & 0xFFFF);
  return sip;
}

void HilArcosRobot::Tick(double now_s, std::string* out) {
  if (stage_ == Stage::kOpen && holding_ && now_s - last_packet_s_ > options_.watchdog_s) {
    base_->CommandStop(now_s);
    StopHolding();
    ++stats_.watchdog_stops;
  }
  // The robot keeps its setpoint until told otherwise: BaseDriver's own watchdog
  // (the LCM protocol's 250 ms) is the driver's, so it is kept fed here.
  if (holding_) base_->CommandVelocity(held_v_m_s_, held_w_rad_s_, now_s);
  if (stage_ == Stage::kOpen && now_s >= next_sip_s_ - 1e-9) {
    Send(arcos::EncodeSip(CurrentSip()), out);
    ++stats_.sips;
    next_sip_s_ += options_.sip_period_s;
  }
  if (faults_ != nullptr) {
    const size_t before = out->size();
    faults_->ArcosGarbage(now_s, out);
    stats_.garbage_bytes_sent += static_cast<int64_t>(out->size() - before);
  }
}

}  // namespace vsgrasp::sim
