#pragma once

// The shipped BaseProtocol: ARCOS (Pioneer-style) over a serial line, which the
// project assumes for the Grandar AS-RF (its own protocol is not public;
// docs/hardware.md §4). Framing is PacketStreamParser, the connect sequence
// ArcosConnector, status SIPs go through SipOdometry into a BaseState.
//
// Velocity goes out as VEL2 (the two tracks' speeds), not VEL + RVEL:
//  - one packet carries the whole command, so the base never runs on a new v
//    with an old w (VEL and RVEL are two packets, taken in on different robot
//    cycles, and losing one leaves half a command in force);
//  - the tracks are what a skid-steer base drives; (v, w) maps to them through
//    the track width, v_r,l = v +- w * track / 2, which is also how the SIP's
//    wheel speeds map back, so command and measurement share one model;
//  - the cost: the wire's resolution is the VEL2 divisor (20 mm/s per track by
//    default; speeds are rounded to the nearest step) and at most 126 steps
//    per track. A request beyond that is scaled down on both tracks by one
//    factor, keeping the turn's curvature, and reported (wheel_limited).
//
// ArcosGeometry's defaults are the Pioneer 3-AT's (p2os's robot parameters for
// the p3at), every one [assumed] for the Grandar AS-RF until measured:
//   track width 0.588 m   from p2os's DiffConvFactor 0.0034 (w = (vr - vl) *
//                         0.0034 / 2 rad/s with mm/s speeds: 2 / 0.0034 mm)
//   1 mm per count        DistConvFactor 1
//   1 mm/s per unit       VelConvFactor 1
//   0.001534 rad per unit AngleConvFactor (2 pi / 4096)
//   VEL2 divisor 20 mm/s  Vel2Divisor 20
//   1.2 m/s, 300 deg/s    the P3-AT's top speeds (MaxVelocity, MaxRVelocity)
//
// Ownership: owns its parser, connector and odometry; borrows nothing.

#include <cstdint>
#include <string>

#include "common/arcos/base_protocol.h"
#include "common/arcos/connect_sequence.h"
#include "common/arcos/packet.h"
#include "common/arcos/sip_odometry.h"
#include "common/arcos/stream_parser.h"

namespace vsgrasp::arcos {

/// The base's conversion factors and limits: plain fields, set what differs.
struct ArcosGeometry {
  double track_width_m = 0.588;          // effective track width (skid-steer) [assumed]
  double mm_per_count = 1.0;             // XPOS/YPOS distance factor [assumed]
  double mm_s_per_velocity_unit = 1.0;   // L/R VEL velocity factor [assumed]
  double rad_per_angle_unit = 0.001534;  // THPOS unit [assumed]
  double vel2_divisor_mm_s = 20.0;       // one VEL2 step [assumed]
  double max_v_m_s = 1.2;                // forward speed limit [assumed]
  double max_w_rad_s = 300.0 * 3.14159265358979323846 / 180.0;  // yaw rate limit [assumed]
};

/// The project's Grandar AS-RF, every figure [assumed] (docs/hardware.md §4):
/// the Pioneer factors above with the simulated base's speed limits (0.6 m/s,
/// 1.5 rad/s: simulator BaseLimits, robot.xml). The base driver and the
/// simulator's hardware-in-the-loop base both start from it, so the two ends
/// of the wire agree.
ArcosGeometry AsRfGeometry();

/// Throws std::invalid_argument (VSGRASP_THROW_UNLESS) unless every field is
/// finite and positive: geometry comes from a settings file.
void ValidateArcosGeometry(const ArcosGeometry& geometry);

class ArcosProtocol : public BaseProtocol {
 public:
  /// Validates `geometry` (throws std::invalid_argument).
  explicit ArcosProtocol(ArcosGeometry geometry = {}, ArcosConnectSettings connect = {});

  const char* name() const override { return "ARCOS"; }

  std::size_t Write(const std::uint8_t* bytes, std::size_t n) override;
  bool NextPacket(PacketView* packet) override;
  FramingErrors framing_errors() const override;

  ConnectStep Connect(const PacketView* received, std::int64_t now_us) override;
  void Disconnect() override;
  std::string identity() const override;

  VelocityBytes EncodeVelocity(double v_m_s, double w_rad_s) const override;
  WireBytes EncodeStop() const override;
  WireBytes EncodeEStop() const override;
  /// PULSE.
  WireBytes EncodeKeepAlive() const override;
  WireBytes EncodeEnableMotors(bool on) const override;

  /// SIPs update the state; SYNC echoes and other ARCOS packets are kOther; a
  /// SIP that does not decode is kMalformed.
  PacketResult OnPacket(const PacketView& packet, std::int64_t now_us, BaseState* state) override;

  const ArcosGeometry& geometry() const { return geometry_; }
  const ArcosConnector& connector() const { return connector_; }

 private:
  ArcosGeometry geometry_;
  PacketStreamParser parser_;
  Packet current_;  // the packet NextPacket's view points into
  ArcosConnector connector_;
  SipOdometry odometry_;
};

}  // namespace vsgrasp::arcos
