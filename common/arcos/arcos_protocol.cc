#include "common/arcos/arcos_protocol.h"

#include <algorithm>
#include <cmath>

#include "common/arcos/commands.h"
#include "common/arcos/sip.h"
#include "common/base/assert.h"

namespace vsgrasp::arcos {

namespace {

Packet FromView(const PacketView& view) {
  Packet p;
  for (std::size_t i = 0; i < view.size && i < kMaxDataBytes; ++i) p.Push(view.data[i]);
  return p;
}

bool PositiveFinite(double x) { return std::isfinite(x) && x > 0; }

}  // namespace

ArcosGeometry AsRfGeometry() {
  ArcosGeometry g;
  g.max_v_m_s = 0.6;
  g.max_w_rad_s = 1.5;
  return g;
}

void ValidateArcosGeometry(const ArcosGeometry& g) {
  VSGRASP_THROW_UNLESS(PositiveFinite(g.track_width_m));
  VSGRASP_THROW_UNLESS(PositiveFinite(g.mm_per_count));
  VSGRASP_THROW_UNLESS(PositiveFinite(g.mm_s_per_velocity_unit));
  VSGRASP_THROW_UNLESS(PositiveFinite(g.rad_per_angle_unit));
  VSGRASP_THROW_UNLESS(PositiveFinite(g.vel2_divisor_mm_s));
  VSGRASP_THROW_UNLESS(PositiveFinite(g.max_v_m_s));
  VSGRASP_THROW_UNLESS(PositiveFinite(g.max_w_rad_s));
}

ArcosProtocol::ArcosProtocol(ArcosGeometry geometry, ArcosConnectSettings connect)
    : geometry_((ValidateArcosGeometry(geometry), geometry)),
      connector_(connect),
      odometry_(geometry.mm_per_count, geometry.rad_per_angle_unit) {}

std::size_t ArcosProtocol::Write(const std::uint8_t* bytes, std::size_t n) {
  return parser_.Write(bytes, n);
}

bool ArcosProtocol::NextPacket(PacketView* packet) {
  if (!parser_.Next(&current_)) return false;
  packet->data = current_.data.data();
  packet->size = current_.size;
  return true;
}

FramingErrors ArcosProtocol::framing_errors() const {
  FramingErrors e;
  e.skipped_bytes = parser_.errors().skipped_bytes;
  e.bad_checksum = parser_.errors().bad_checksum;
  e.bad_length = parser_.errors().bad_count;
  return e;
}

ConnectStep ArcosProtocol::Connect(const PacketView* received, std::int64_t now_us) {
  if (received == nullptr) return connector_.Step(nullptr, now_us);
  const Packet p = FromView(*received);
  return connector_.Step(&p, now_us);
}

void ArcosProtocol::Disconnect() {
  connector_.Reset();
  odometry_.Reset();
}

std::string ArcosProtocol::identity() const {
  const RobotIdentity& id = connector_.identity();
  if (id.name.empty() && id.type.empty() && id.subtype.empty()) return "";
  return id.name + " " + id.type + " " + id.subtype;
}

VelocityBytes ArcosProtocol::EncodeVelocity(double v_m_s, double w_rad_s) const {
  VelocityBytes out;
  if (!std::isfinite(v_m_s) || !std::isfinite(w_rad_s)) {
    out.not_finite = true;
    v_m_s = w_rad_s = 0;
  }
  const double v = std::clamp(v_m_s, -geometry_.max_v_m_s, geometry_.max_v_m_s);
  const double w = std::clamp(w_rad_s, -geometry_.max_w_rad_s, geometry_.max_w_rad_s);
  out.speed_limited = v != v_m_s;
  out.turn_limited = w != w_rad_s;
  // Track speeds in VEL2 steps; one factor scales both into the wire's range.
  const double half_track_m = 0.5 * geometry_.track_width_m;
  const double step_m_s = geometry_.vel2_divisor_mm_s * 1e-3;
  double right = (v + w * half_track_m) / step_m_s;
  double left = (v - w * half_track_m) / step_m_s;
  const double largest = std::max(std::abs(right), std::abs(left));
  if (largest > kMaxVel2Units) {
    out.wheel_limited = true;
    right *= kMaxVel2Units / largest;
    left *= kMaxVel2Units / largest;
  }
  const Vel2Frame frame =
      EncodeVel2(static_cast<int>(std::lround(right)), static_cast<int>(std::lround(left)));
  out.wheel_limited = out.wheel_limited || frame.clamped();
  out.limited = out.not_finite || out.speed_limited || out.turn_limited || out.wheel_limited;
  out.bytes = ToWire(frame.frame);
  const double right_m_s = frame.right_sent * step_m_s, left_m_s = frame.left_sent * step_m_s;
  out.v_sent_m_s = 0.5 * (right_m_s + left_m_s);
  out.w_sent_rad_s = (right_m_s - left_m_s) / geometry_.track_width_m;
  return out;
}

WireBytes ArcosProtocol::EncodeStop() const { return ToWire(arcos::EncodeStop()); }
WireBytes ArcosProtocol::EncodeEStop() const { return ToWire(arcos::EncodeEStop()); }
WireBytes ArcosProtocol::EncodeKeepAlive() const { return ToWire(EncodePulse()); }
WireBytes ArcosProtocol::EncodeEnableMotors(bool on) const { return ToWire(EncodeEnable(on)); }

PacketResult ArcosProtocol::OnPacket(const PacketView& view, std::int64_t /*now_us*/,
                                     BaseState* state) {
  PacketResult result;
  if (view.size == 0 || !IsSipType(view.data[0])) return result;  // kOther
  Sip sip;
  const SipError error = DecodeSip(FromView(view), &sip);
  if (error != SipError::kOk) {
    result.kind = PacketKind::kMalformed;
    result.error = ToString(error);
    return result;
  }
  const OdometryPose& pose = odometry_.Update(sip.x_count, sip.y_count, sip.heading);
  state->x_m = pose.x_m;
  state->y_m = pose.y_m;
  state->yaw_rad = pose.yaw_rad;
  const double left_m_s = sip.left_velocity * geometry_.mm_s_per_velocity_unit * 1e-3;
  const double right_m_s = sip.right_velocity * geometry_.mm_s_per_velocity_unit * 1e-3;
  state->v_m_s = 0.5 * (left_m_s + right_m_s);
  state->w_rad_s = (right_m_s - left_m_s) / geometry_.track_width_m;
  state->motors_enabled = sip.motors_enabled();
  state->left_stalled = sip.left_stalled;
  state->right_stalled = sip.right_stalled;
  state->front_bumpers = sip.front_bumpers;
  state->rear_bumpers = sip.rear_bumpers;
  state->bumper_front = sip.front_bumpers != 0;
  state->bumper_rear = sip.rear_bumpers != 0;
  state->battery_v = 0.1 * sip.battery_dv;
  ++state->status_count;
  result.kind = PacketKind::kStatus;
  return result;
}

}  // namespace vsgrasp::arcos
