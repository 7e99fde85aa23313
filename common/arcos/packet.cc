#include "common/arcos/packet.h"

#include "common/base/assert.h"

namespace vsgrasp::arcos {

std::uint16_t Checksum(const std::uint8_t* data, std::size_t n) {
  std::uint32_t sum = 0;
  std::size_t i = 0;
  for (; i + 1 < n; i += 2) {
    sum += (static_cast<std::uint32_t>(data[i]) << 8) | data[i + 1];
    sum &= 0xFFFF;
  }
  if (n % 2 == 1) sum ^= data[n - 1];
  return static_cast<std::uint16_t>(sum & 0xFFFF);
}

Frame FramePacket(const Packet& packet) {
  VSGRASP_DEMAND(packet.size >= 1 && packet.size <= kMaxDataBytes);
  Frame frame;
  frame.bytes[0] = kHeader0;
  frame.bytes[1] = kHeader1;
  frame.bytes[2] = static_cast<std::uint8_t>(packet.size + 2);
  for (std::size_t i = 0; i < packet.size; ++i) frame.bytes[3 + i] = packet.data[i];
  const std::uint16_t sum = Checksum(packet);
  frame.bytes[3 + packet.size] = static_cast<std::uint8_t>(sum >> 8);
  frame.bytes[4 + packet.size] = static_cast<std::uint8_t>(sum & 0xFF);
  frame.size = packet.size + 5;
  return frame;
}

const char* ToString(UnframeError error) {
  switch (error) {
    case UnframeError::kOk:
      return "ok";
    case UnframeError::kTooShort:
      return "packet shorter than its count byte says";
    case UnframeError::kBadHeader:
      return "packet does not start with 0xFA 0xFB";
    case UnframeError::kBadCount:
      return "count byte outside [3, 197]";
    case UnframeError::kTrailing:
      return "bytes after the checksum";
    case UnframeError::kBadChecksum:
      return "checksum mismatch";
  }
  return "unknown error";
}

UnframeError UnframePacket(const std::uint8_t* bytes, std::size_t n, Packet* packet) {
  if (n < 3) return UnframeError::kTooShort;
  if (bytes[0] != kHeader0 || bytes[1] != kHeader1) return UnframeError::kBadHeader;
  const std::uint8_t count = bytes[2];
  if (count < kMinCount || count > kMaxCount) return UnframeError::kBadCount;
  const std::size_t total = 3 + static_cast<std::size_t>(count);
  if (n < total) return UnframeError::kTooShort;
  if (n > total) return UnframeError::kTrailing;
  const std::size_t data_size = count - 2;
  const std::uint16_t received =
      static_cast<std::uint16_t>((bytes[3 + data_size] << 8) | bytes[4 + data_size]);
  // The whole 16-bit checksum against both received bytes.
  if (Checksum(bytes + 3, data_size) != received) return UnframeError::kBadChecksum;
  packet->size = 0;
  for (std::size_t i = 0; i < data_size; ++i) packet->Push(bytes[3 + i]);
  return UnframeError::kOk;
}

}  // namespace vsgrasp::arcos
