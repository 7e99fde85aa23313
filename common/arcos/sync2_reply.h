#pragma once

// The robot's reply to SYNC2 (the handshake's last step): the command number 2
// echoed, then three NUL-terminated strings, the robot's name, type and subtype
// (p2os reads them this way: "Pioneer", "Pioneer", "p3at" on a Pioneer 3-AT).
//
//   data: 0x02  name... 0x00  type... 0x00  subtype... 0x00
//
// Pure codec; the strings are copied into the result (connection time only, so
// std::string is fine here).

#include <string>

#include "common/arcos/packet.h"

namespace vsgrasp::arcos {

struct RobotIdentity {
  std::string name, type, subtype;
};

/// Robot side. False when the three strings with their NULs and the command
/// byte exceed a packet (kMaxDataBytes) or a string holds a NUL.
bool EncodeSync2Reply(const RobotIdentity& identity, Packet* packet);

enum class Sync2Error {
  kOk = 0,
  kNotSync2,        // data[0] is not 2
  kMissingStrings,  // fewer than three NUL-terminated strings
};
const char* ToString(Sync2Error error);

/// Client side. A bare SYNC2 echo (just 0x02) is kMissingStrings. Bytes after
/// the third NUL are ignored (p2os ignores them too; firmware may pad).
Sync2Error DecodeSync2Reply(const Packet& packet, RobotIdentity* identity);

}  // namespace vsgrasp::arcos
