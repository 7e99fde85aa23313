#pragma once

// A scripted ARCOS robot for the base driver's tests: it decodes what the
// client sends (common/arcos DecodeCommand), answers the SYNC0/1/2 handshake,
// opens on OPEN and then sends a SIP every sip_period_us of the time it is
// given (no sleeps: time is passed in), integrates the VEL2 track speeds into
// its own encoder odometry (the truth the driver's odometry must match), and
// can be told to go quiet, stop its SIPs, stall, touch a bumper, or put
// garbage, bad checksums and bad counts on the line.
//
// InMemoryLine is the driver's ByteTransport onto it: Write hands the bytes to
// the robot at the shared clock's time; Read returns what the robot sent and,
// when nothing is waiting and the caller would wait, advances the clock by the
// timeout (so ProbeBase runs on simulated time).
//
// Ownership: plain objects; the line borrows the robot and the clock.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "common/arcos/commands.h"
#include "common/arcos/packet.h"
#include "common/arcos/sip.h"
#include "common/arcos/stream_parser.h"
#include "common/arcos/sync2_reply.h"
#include "drivers/base/byte_transport.h"

namespace vsgrasp::test {

class ScriptedArcosRobot {
 public:
  struct Received {
    std::int64_t t_us = 0;
    std::string name;  // "SYNC0", "OPEN", "VEL2", "PULSE", ...
    arcos::ClientCommand command;
    std::vector<std::uint8_t> wire;  // the whole packet as received
  };

  // ---- Knobs.
  bool mute = false;      // answers and sends nothing
  bool send_sips = true;  // false: the SIPs stop (the controller stays open)
  arcos::RobotIdentity identity{"Grandar", "AS-RF", "scripted"};
  std::int64_t sip_period_us = 100000;
  double track_width_m = 0.588;   // ArcosGeometry's
  double vel2_divisor_mm_s = 20;  // arcos::AsRfGeometry()
  double rad_per_angle_unit = 0.001534;
  bool left_stalled = false, right_stalled = false;
  std::uint8_t front_bumpers = 0, rear_bumpers = 0;
  std::uint8_t battery_dv = 252;

  // ---- State (read by the tests).
  bool open = false;
  bool motors_enabled = false;
  bool estopped = false;                     // since the last E_STOP, until a VEL2 after ENABLE
  int right_units = 0, left_units = 0;       // the VEL2 in force
  double x_mm = 0, y_mm = 0, theta_rad = 0;  // encoder odometry, the robot's frame
  std::int64_t sips_sent = 0;
  std::vector<Received> received;
  std::int64_t decode_errors = 0;  // client packets that did not decode (must stay 0)

  /// Client bytes arriving at `now_us`.
  void Receive(const std::uint8_t* data, std::size_t n, std::int64_t now_us) {
    Advance(now_us);
    parser_.Feed(data, n, [&](const arcos::Packet& p) { OnCommand(p, now_us); });
  }

  /// Time passes: the tracks move, SIPs go out every period while open.
  void Advance(std::int64_t now_us) {
    if (last_us_ < 0) last_us_ = now_us;
    while (open && next_sip_us_ <= now_us) {
      Integrate(next_sip_us_);
      if (send_sips && !mute) {
        Append(arcos::FramePacket(arcos::EncodeSip(MakeSip())));
        ++sips_sent;
      }
      next_sip_us_ += sip_period_us;
    }
    Integrate(now_us);
  }

  /// What the robot has sent and the client not yet read.
  std::size_t Take(std::uint8_t* data, std::size_t size) {
    const std::size_t n = std::min(size, out_.size());
    std::copy(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n), data);
    out_.erase(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n));
    return n;
  }
  bool has_output() const { return !out_.empty(); }

  // ---- Line faults.
  void SendRaw(const std::vector<std::uint8_t>& bytes) {
    out_.insert(out_.end(), bytes.begin(), bytes.end());
  }
  /// Noise without a packet header in it.
  void SendGarbage(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) out_.push_back(static_cast<std::uint8_t>(0x11 + i % 7));
  }
  /// A whole SIP whose last checksum byte is wrong.
  void SendBadChecksumSip() {
    arcos::Frame f = arcos::FramePacket(arcos::EncodeSip(MakeSip()));
    f.bytes[f.size - 1] ^= 0x5A;
    out_.insert(out_.end(), f.data(), f.data() + f.size);
  }
  /// A header whose count byte is outside [3, 197] (2), then its would-be data.
  void SendBadCount() { SendRaw({0xFA, 0xFB, 0x02, 0x32, 0x00}); }
  /// A well-framed packet of SIP type too short to be a SIP (7 data bytes, odd).
  void SendTruncatedSip() {
    arcos::Packet p;
    for (std::uint8_t b : {0x32, 1, 2, 3, 4, 5, 6}) p.Push(b);
    const arcos::Frame f = arcos::FramePacket(p);
    out_.insert(out_.end(), f.data(), f.data() + f.size);
  }

  /// Puts the encoder odometry at a raw position (near a wrap, say).
  void SetPose(double x_mm_in, double y_mm_in, double theta_in) {
    x_mm = x_mm_in;
    y_mm = y_mm_in;
    theta_rad = theta_in;
  }

  /// The names of the commands received since index `from`.
  std::vector<std::string> NamesSince(std::size_t from) const {
    std::vector<std::string> names;
    for (std::size_t i = from; i < received.size(); ++i) names.push_back(received[i].name);
    return names;
  }
  std::size_t Count(const std::string& name, std::size_t from = 0) const {
    std::size_t n = 0;
    for (std::size_t i = from; i < received.size(); ++i) n += received[i].name == name;
    return n;
  }

  double v_m_s() const { return 0.5 * (right_units + left_units) * vel2_divisor_mm_s * 1e-3; }
  double w_rad_s() const {
    return (right_units - left_units) * vel2_divisor_mm_s * 1e-3 / track_width_m;
  }

 private:
  void Append(const arcos::Frame& f) { out_.insert(out_.end(), f.data(), f.data() + f.size); }

  void Integrate(std::int64_t to_us) {
    if (last_us_ < 0) last_us_ = to_us;
    // 1 ms steps, midpoint heading: the encoder odometry of constant track speeds.
    const double v_mm_s = v_m_s() * 1e3, w = w_rad_s();
    while (last_us_ < to_us) {
      const std::int64_t step = std::min<std::int64_t>(1000, to_us - last_us_);
      const double dt = step * 1e-6;
      const double mid = theta_rad + 0.5 * w * dt;
      x_mm += v_mm_s * std::cos(mid) * dt;
      y_mm += v_mm_s * std::sin(mid) * dt;
      theta_rad += w * dt;
      last_us_ += step;
    }
  }

  arcos::Sip MakeSip() const {
    arcos::Sip s;
    const bool moving = right_units != 0 || left_units != 0;
    s.type = moving ? arcos::kSipMoving : arcos::kSipStopped;
    const auto count = [](double mm) {
      long c = std::lround(mm) % arcos::kPositionModulus;
      if (c < 0) c += arcos::kPositionModulus;
      return static_cast<std::uint16_t>(c);
    };
    s.x_count = count(x_mm);
    s.y_count = count(y_mm);
    long h = std::lround(theta_rad / rad_per_angle_unit) % 4096;  // THPOS: 0..4095
    if (h < 0) h += 4096;
    s.heading = static_cast<std::int16_t>(h);
    s.left_velocity = static_cast<std::int16_t>(std::lround(left_units * vel2_divisor_mm_s));
    s.right_velocity = static_cast<std::int16_t>(std::lround(right_units * vel2_divisor_mm_s));
    s.battery_dv = battery_dv;
    s.left_stalled = left_stalled;
    s.right_stalled = right_stalled;
    s.front_bumpers = front_bumpers;
    s.rear_bumpers = rear_bumpers;
    s.flags = motors_enabled ? arcos::kSipFlagMotorsEnabled : 0;
    return s;
  }

  void OnCommand(const arcos::Packet& p, std::int64_t now_us) {
    Received r;
    r.t_us = now_us;
    const arcos::Frame wire = arcos::FramePacket(p);
    r.wire.assign(wire.data(), wire.data() + wire.size);
    if (arcos::DecodeCommand(p, &r.command) != arcos::CommandError::kOk) {
      ++decode_errors;
      return;
    }
    const arcos::ClientCommand& c = r.command;
    r.name = arcos::CommandName(c.number);
    if (mute) {
      received.push_back(r);
      return;
    }
    if (!open) {
      if (c.number == 0) {
        r.name = "SYNC0";
        synced_ = 1;
        Append(arcos::EncodeSync(0));
      } else if (c.number == 1 && synced_ == 3) {
        r.name = "OPEN";
        open = true;
        next_sip_us_ = now_us + sip_period_us;
      } else if (c.number == 1) {
        r.name = "SYNC1";
        if (synced_ == 1) synced_ = 2;
        Append(arcos::EncodeSync(1));
      } else if (c.number == 2) {
        r.name = "SYNC2";
        synced_ = 3;
        arcos::Packet id;
        arcos::EncodeSync2Reply(identity, &id);
        Append(arcos::FramePacket(id));
      }
      received.push_back(r);
      return;
    }
    switch (c.number) {
      case arcos::command::kPulse:
        r.name = "PULSE";
        break;
      case arcos::command::kClose:
        r.name = "CLOSE";
        open = false;
        synced_ = 0;
        motors_enabled = false;
        right_units = left_units = 0;
        break;
      case arcos::command::kEnable:
        motors_enabled = c.value == 1;
        if (!motors_enabled) right_units = left_units = 0;
        break;
      case arcos::command::kVel2:
        if (motors_enabled) {
          right_units = c.right_units;
          left_units = c.left_units;
          estopped = false;
        }
        break;
      case arcos::command::kStop:
        right_units = left_units = 0;
        break;
      case arcos::command::kEStop:
        right_units = left_units = 0;
        estopped = true;
        break;
      default:
        break;
    }
    received.push_back(r);
  }

  arcos::PacketStreamParser parser_;
  std::deque<std::uint8_t> out_;
  int synced_ = 0;
  std::int64_t last_us_ = -1;
  std::int64_t next_sip_us_ = 0;
};

/// The driver's transport onto a ScriptedArcosRobot, on a shared simulated clock.
class InMemoryLine : public drivers::ByteTransport {
 public:
  InMemoryLine(ScriptedArcosRobot* robot, std::int64_t* now_us) : robot_(robot), now_(now_us) {}
  /// At most this many bytes per Read (packets split across reads).
  std::size_t max_read = 4096;

  void Write(const std::uint8_t* data, std::size_t size) override {
    robot_->Receive(data, size, *now_);
  }
  std::size_t Read(std::uint8_t* data, std::size_t size,
                   std::chrono::milliseconds timeout) override {
    robot_->Advance(*now_);
    if (!robot_->has_output() && timeout.count() > 0) {
      *now_ += timeout.count() * 1000;
      robot_->Advance(*now_);
    }
    return robot_->Take(data, std::min(size, max_read));
  }

 private:
  ScriptedArcosRobot* robot_;
  std::int64_t* now_;
};

}  // namespace vsgrasp::test
