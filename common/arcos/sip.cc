#include "common/arcos/sip.h"

#include "common/base/assert.h"

namespace vsgrasp::arcos {

namespace {

void Push16(Packet* p, std::uint16_t v) {
  p->Push(static_cast<std::uint8_t>(v & 0xFF));
  p->Push(static_cast<std::uint8_t>(v >> 8));
}

std::uint16_t Read16(const std::uint8_t* d) {
  return static_cast<std::uint16_t>(d[0] | (d[1] << 8));
}

}  // namespace

Packet EncodeSip(const Sip& sip) {
  VSGRASP_DEMAND(IsSipType(sip.type));
  VSGRASP_DEMAND(sip.sonar_count <= kMaxSonarReadings);
  Packet p;
  p.Push(sip.type);
  Push16(&p, sip.x_count & 0x7FFF);
  Push16(&p, sip.y_count & 0x7FFF);
  Push16(&p, static_cast<std::uint16_t>(sip.heading));
  Push16(&p, static_cast<std::uint16_t>(sip.left_velocity));
  Push16(&p, static_cast<std::uint16_t>(sip.right_velocity));
  p.Push(sip.battery_dv);
  p.Push(static_cast<std::uint8_t>(((sip.rear_bumpers & 0x7F) << 1) | (sip.left_stalled ? 1 : 0)));
  p.Push(
      static_cast<std::uint8_t>(((sip.front_bumpers & 0x7F) << 1) | (sip.right_stalled ? 1 : 0)));
  Push16(&p, static_cast<std::uint16_t>(sip.control));
  Push16(&p, sip.flags);
  p.Push(sip.compass);
  p.Push(sip.sonar_count);
  for (std::size_t i = 0; i < sip.sonar_count; ++i) {
    p.Push(sip.sonars[i].number);
    Push16(&p, sip.sonars[i].range);
  }
  Push16(&p, sip.timer);
  p.Push(sip.analog);
  p.Push(sip.digital_in);
  p.Push(sip.digital_out);
  return p;
}

const char* ToString(SipError error) {
  switch (error) {
    case SipError::kOk:
      return "ok";
    case SipError::kNotSip:
      return "not a SIP (type outside 0x30-0x34)";
    case SipError::kTooShort:
      return "SIP shorter than its layout";
    case SipError::kTooManySonars:
      return "SIP sonar count above 32";
  }
  return "unknown error";
}

SipError DecodeSip(const Packet& packet, Sip* sip) {
  if (packet.size == 0 || !IsSipType(packet.data[0])) return SipError::kNotSip;
  if (packet.size < kSipFixedBytes) return SipError::kTooShort;
  const std::uint8_t* d = packet.data.data();
  const std::uint8_t sonars = d[19];
  if (sonars > kMaxSonarReadings) return SipError::kTooManySonars;
  const std::size_t needed = kSipFixedBytes + 3 * static_cast<std::size_t>(sonars);
  if (packet.size < needed) return SipError::kTooShort;
  Sip s;
  s.type = d[0];
  s.x_count = Read16(d + 1) & 0x7FFF;
  s.y_count = Read16(d + 3) & 0x7FFF;
  s.heading = static_cast<std::int16_t>(Read16(d + 5));
  s.left_velocity = static_cast<std::int16_t>(Read16(d + 7));
  s.right_velocity = static_cast<std::int16_t>(Read16(d + 9));
  s.battery_dv = d[11];
  s.left_stalled = (d[12] & 1) != 0;
  s.rear_bumpers = d[12] >> 1;
  s.right_stalled = (d[13] & 1) != 0;
  s.front_bumpers = d[13] >> 1;
  s.control = static_cast<std::int16_t>(Read16(d + 14));
  s.flags = Read16(d + 16);
  s.compass = d[18];
  s.sonar_count = sonars;
  std::size_t at = 20;
  for (std::size_t i = 0; i < sonars; ++i, at += 3) {
    s.sonars[i].number = d[at];
    s.sonars[i].range = Read16(d + at + 1);
  }
  s.timer = Read16(d + at);
  s.analog = d[at + 2];
  s.digital_in = d[at + 3];
  s.digital_out = d[at + 4];
  s.extra_bytes = packet.size - needed;
  *sip = s;
  return SipError::kOk;
}

}  // namespace vsgrasp::arcos
