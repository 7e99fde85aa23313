#include "common/arcos/sync2_reply.h"

#include "common/arcos/commands.h"

namespace vsgrasp::arcos {

bool EncodeSync2Reply(const RobotIdentity& identity, Packet* packet) {
  const std::string* parts[] = {&identity.name, &identity.type, &identity.subtype};
  std::size_t total = 1;
  for (const std::string* s : parts) {
    if (s->find('\0') != std::string::npos) return false;
    total += s->size() + 1;
  }
  if (total > kMaxDataBytes) return false;
  Packet p;
  p.Push(command::kSync2);
  for (const std::string* s : parts) {
    for (char c : *s) p.Push(static_cast<std::uint8_t>(c));
    p.Push(0);
  }
  *packet = p;
  return true;
}

const char* ToString(Sync2Error error) {
  switch (error) {
    case Sync2Error::kOk:
      return "ok";
    case Sync2Error::kNotSync2:
      return "not a SYNC2 reply";
    case Sync2Error::kMissingStrings:
      return "SYNC2 reply without its name, type and subtype";
  }
  return "unknown error";
}

Sync2Error DecodeSync2Reply(const Packet& packet, RobotIdentity* identity) {
  if (packet.size == 0 || packet.data[0] != command::kSync2) return Sync2Error::kNotSync2;
  std::string parts[3];
  std::size_t at = 1;
  for (std::string& part : parts) {
    std::size_t end = at;
    while (end < packet.size && packet.data[end] != 0) ++end;
    if (end >= packet.size) return Sync2Error::kMissingStrings;
    part.assign(reinterpret_cast<const char*>(packet.data.data() + at), end - at);
    at = end + 1;
  }
  identity->name = parts[0];
  identity->type = parts[1];
  identity->subtype = parts[2];
  return Sync2Error::kOk;
}

}  // namespace vsgrasp::arcos
