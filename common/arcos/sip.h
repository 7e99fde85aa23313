#pragma once

// ARCOS server information packets (SIP): the status the robot sends every
// cycle (about 100 ms on a Pioneer), in the standard layout p2os parses
// (`SIP::ParseStandard`). Offsets are into the packet's data bytes (after
// 0xFA 0xFB N); every 2-byte field is little-endian (low byte first):
//
//   offset  size  field
//    0       1    type: 0x30-0x34 (0x32 stopped, 0x33 moving)
//    1       2    XPOS   x position in counts; only the low 15 bits count, and
//                        they wrap (count * distance factor = mm)
//    3       2    YPOS   the same for y
//    5       2    THPOS  heading, int16, in angle units (0.001534 rad each)
//    7       2    L VEL  left wheel velocity, int16 (* velocity factor = mm/s)
//    9       2    R VEL  right wheel velocity, int16
//   11       1    BATTERY  tenths of a volt
//   12       1    STALL_BUMPERS lo: bit 0 left wheel stalled, bits 1-7 rear bumpers
//   13       1    STALL_BUMPERS hi: bit 0 right wheel stalled, bits 1-7 front bumpers
//   14       2    CONTROL  heading setpoint, int16, angle units
//   16       2    FLAGS  bit 0 motors enabled, bit 1 sonars on (others: firmware)
//   18       1    COMPASS  heading in 2-degree units (0 or 255: no compass)
//   19       1    SONAR COUNT n, the readings that follow (may be 0)
//   20      3n    n times: sonar number (1 byte), range (2 bytes, sonar units)
//   20+3n    2    TIMER   (firmware-defined; e.g. a server timer)
//   22+3n    1    ANALOG  the selected A/D port's reading
//   23+3n    1    DIGIN   digital inputs
//   24+3n    1    DIGOUT  digital outputs
//
// So a SIP has 25 + 3n data bytes. Newer firmware appends fields after DIGOUT;
// the decoder accepts and ignores them (`extra_bytes` says how many).
//
// Raw values only: the conversion to SI is ArcosProtocol's (its geometry), and
// the 15-bit unwrap is SipOdometry's. Pure codec: no I/O, no allocation.

#include <array>
#include <cstdint>

#include "common/arcos/packet.h"

namespace vsgrasp::arcos {

inline constexpr std::uint8_t kSipTypeFirst = 0x30;
inline constexpr std::uint8_t kSipTypeLast = 0x34;
inline constexpr std::uint8_t kSipStopped = 0x32;
inline constexpr std::uint8_t kSipMoving = 0x33;
/// Bytes of a SIP without sonar readings.
inline constexpr std::size_t kSipFixedBytes = 25;
/// Sonar readings a SIP holds here (a Pioneer has up to 32 sonars; 32 readings
/// take 96 bytes, well inside a packet).
inline constexpr std::size_t kMaxSonarReadings = 32;
/// The positions' counts wrap at 2^15.
inline constexpr int kPositionModulus = 1 << 15;

inline constexpr std::uint16_t kSipFlagMotorsEnabled = 0x0001;
inline constexpr std::uint16_t kSipFlagSonarsOn = 0x0002;

struct SonarReading {
  std::uint8_t number = 0;
  std::uint16_t range = 0;  // sonar units (times a range factor = mm)
};

/// One SIP's fields, raw.
struct Sip {
  std::uint8_t type = kSipStopped;
  std::uint16_t x_count = 0;  // 15 bits, wrapping
  std::uint16_t y_count = 0;  // 15 bits, wrapping
  std::int16_t heading = 0;   // angle units
  std::int16_t left_velocity = 0;
  std::int16_t right_velocity = 0;
  std::uint8_t battery_dv = 0;  // tenths of a volt
  bool left_stalled = false;
  bool right_stalled = false;
  std::uint8_t rear_bumpers = 0;   // 7 bits, one per bumper
  std::uint8_t front_bumpers = 0;  // 7 bits
  std::int16_t control = 0;
  std::uint16_t flags = 0;  // kSipFlag*
  std::uint8_t compass = 0;
  std::uint8_t sonar_count = 0;
  std::array<SonarReading, kMaxSonarReadings> sonars{};
  std::uint16_t timer = 0;
  std::uint8_t analog = 0;
  std::uint8_t digital_in = 0;
  std::uint8_t digital_out = 0;
  std::size_t extra_bytes = 0;  // decoded only: bytes after DIGOUT, ignored

  bool motors_enabled() const { return (flags & kSipFlagMotorsEnabled) != 0; }
  bool moving() const { return type == kSipMoving; }
};

/// True for the SIP types 0x30-0x34.
inline bool IsSipType(std::uint8_t type) { return type >= kSipTypeFirst && type <= kSipTypeLast; }

/// Robot side: the SIP's data bytes. The counts are masked to 15 bits, the
/// bumpers to 7; `sonar_count` must be <= kMaxSonarReadings and `type` a SIP
/// type (VSGRASP_DEMAND: the caller builds the Sip).
Packet EncodeSip(const Sip& sip);

enum class SipError {
  kOk = 0,
  kNotSip,         // data[0] not in 0x30-0x34
  kTooShort,       // fewer bytes than the layout (with its sonar count) needs
  kTooManySonars,  // sonar count above kMaxSonarReadings
};
const char* ToString(SipError error);

/// Client side: decodes a SIP packet's data bytes.
SipError DecodeSip(const Packet& packet, Sip* sip);

}  // namespace vsgrasp::arcos
