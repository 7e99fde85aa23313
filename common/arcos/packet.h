#pragma once

// ARCOS packet framing (docs/hardware.md §4, "The ARCOS protocol"): the bytes on
// the serial line between a Pioneer-style base (ARCOS, and the Grandar AS-RF as
// the project assumes it) and its client.
//
//   0xFA 0xFB  N  data[0] .. data[N-3]  checksum_hi checksum_lo
//   N = number of data bytes + 2 (the checksum); data[0] is the command number
//   (client to robot) or the packet type (robot to client).
//
// A whole packet is at most kMaxPacketBytes (200) bytes, so there are at most
// kMaxDataBytes (195) data bytes and N is in [3, 197].
//
// Checksum (written from the protocol's definition, not from p2os, whose own
// check `(chksum == (packet[size - 2] << 8)) | packet[size - 1]` accepts any
// packet with a non-zero low checksum byte): add the data bytes as big-endian
// 16-bit words (first byte high), keep 16 bits, and when the number of data
// bytes is odd XOR the last byte into the sum. Sent high byte first.
//
// Pure codec: no I/O, no allocation. Packet and Frame are plain values with a
// fixed capacity; they own their bytes.

#include <array>
#include <cstddef>
#include <cstdint>

namespace vsgrasp::arcos {

inline constexpr std::uint8_t kHeader0 = 0xFA;
inline constexpr std::uint8_t kHeader1 = 0xFB;
/// Header (2) + count (1) + data + checksum (2), at most.
inline constexpr std::size_t kMaxPacketBytes = 200;
/// Data bytes of a packet: at least 1 (the command or type), at most 195.
inline constexpr std::size_t kMaxDataBytes = kMaxPacketBytes - 5;
/// The count byte N: data bytes + 2, so in [3, 197].
inline constexpr std::uint8_t kMinCount = 3;
inline constexpr std::uint8_t kMaxCount = kMaxDataBytes + 2;

/// The data bytes of one packet (command or type byte first, no header, count
/// or checksum). Owns its bytes; `size` <= kMaxDataBytes.
struct Packet {
  std::array<std::uint8_t, kMaxDataBytes> data{};
  std::size_t size = 0;

  /// Appends a byte; false (and nothing appended) when the packet is full.
  bool Push(std::uint8_t byte) {
    if (size >= data.size()) return false;
    data[size++] = byte;
    return true;
  }
  /// The command number or packet type (data[0]); 0 for an empty packet.
  std::uint8_t type() const { return size > 0 ? data[0] : 0; }
};

/// The wire bytes of one packet (header to checksum), ready to write to the
/// port. Owns its bytes; `size` <= kMaxPacketBytes, 0 for "nothing to send".
struct Frame {
  std::array<std::uint8_t, kMaxPacketBytes> bytes{};
  std::size_t size = 0;

  bool empty() const { return size == 0; }
  const std::uint8_t* data() const { return bytes.data(); }
};

/// The checksum of `n` data bytes, as defined above.
std::uint16_t Checksum(const std::uint8_t* data, std::size_t n);
inline std::uint16_t Checksum(const Packet& packet) {
  return Checksum(packet.data.data(), packet.size);
}

/// Frames `packet` for the wire: header, count, data, checksum. The packet
/// must hold 1 to kMaxDataBytes bytes (VSGRASP_DEMAND: a packet the codec
/// itself built; callers never hand it user input unchecked).
Frame FramePacket(const Packet& packet);

/// Why UnframePacket refused a buffer.
enum class UnframeError {
  kOk = 0,
  kTooShort,     // fewer than 6 bytes, or fewer than the count byte says
  kBadHeader,    // not 0xFA 0xFB
  kBadCount,     // count byte outside [3, 197]
  kTrailing,     // more bytes than the count byte says
  kBadChecksum,  // the two checksum bytes are not the checksum of the data
};
const char* ToString(UnframeError error);

/// Checks one whole wire packet (exactly header to checksum) and copies its
/// data bytes to `*packet`. For a byte stream use PacketStreamParser.
UnframeError UnframePacket(const std::uint8_t* bytes, std::size_t n, Packet* packet);

}  // namespace vsgrasp::arcos
