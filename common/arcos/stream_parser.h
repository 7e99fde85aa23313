#pragma once

// Finds ARCOS packets in a byte stream (what a serial read returns): packets
// split across reads, garbage before or between them, bad checksums, count
// bytes too small or too large. Memory is bounded: it holds at most one
// packet's worth of bytes (kMaxPacketBytes), never more.
//
// How it resynchronizes: bytes that cannot start a packet (anything but
// 0xFA 0xFB) are skipped. A header whose count byte is outside [3, 197], or
// whose packet fails its checksum, is rejected and counted, and the search for
// the next 0xFA 0xFB starts at the byte after the rejected 0xFA, so a real
// packet hidden inside a corrupt one (a damaged count byte that "swallowed"
// it) is still found. Only whole packets with a matching 16-bit checksum come
// out; nothing with a bad checksum ever does.
//
// Use:
//
//   parser.Feed(buffer, n, [&](const arcos::Packet& p) { ... });
//
// or, without a callback, Write() what fits and take packets with Next().
// Owns its buffer; no allocation, no exceptions.

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/arcos/packet.h"

namespace vsgrasp::arcos {

/// What the parser threw away, by kind, since it was made (or Reset()).
struct StreamErrors {
  std::uint64_t skipped_bytes = 0;  // bytes outside any accepted packet
  std::uint64_t bad_checksum = 0;   // whole candidate packets whose checksum failed
  std::uint64_t bad_count = 0;      // headers with a count byte outside [3, 197]
  std::uint64_t total() const { return bad_checksum + bad_count; }
};

class PacketStreamParser {
 public:
  /// Takes up to `n` bytes (as many as the buffer has room for: at least one
  /// whenever Next() has returned false since the last Write) and returns how
  /// many it took.
  std::size_t Write(const std::uint8_t* bytes, std::size_t n);
  /// The next whole packet in what was written, or false when there is none
  /// yet (the rest is kept for the next Write).
  bool Next(Packet* packet);

  /// Writes all of `bytes` and calls `on_packet(const Packet&)` for each packet.
  template <typename OnPacket>
  std::size_t Feed(const std::uint8_t* bytes, std::size_t n, OnPacket&& on_packet) {
    std::size_t found = 0;
    Packet packet;
    while (true) {
      while (Next(&packet)) {
        on_packet(static_cast<const Packet&>(packet));
        ++found;
      }
      if (n == 0) break;
      const std::size_t taken = Write(bytes, n);
      bytes += taken;
      n -= taken;
    }
    return found;
  }

  const StreamErrors& errors() const { return errors_; }
  /// Bytes held, waiting for the rest of a packet (at most kMaxPacketBytes - 1
  /// after Next() returned false).
  std::size_t buffered() const { return end_ - begin_; }
  /// Drops the buffered bytes and the counts (e.g. after reopening the port).
  void Reset();

 private:
  void Drop(std::size_t n);

  std::array<std::uint8_t, kMaxPacketBytes> buffer_{};
  std::size_t begin_ = 0, end_ = 0;  // the held bytes are buffer_[begin_, end_)
  StreamErrors errors_;
};

}  // namespace vsgrasp::arcos
