#include "common/arcos/stream_parser.h"

#include <algorithm>
#include <cstring>

namespace vsgrasp::arcos {

std::size_t PacketStreamParser::Write(const std::uint8_t* bytes, std::size_t n) {
  if (begin_ > 0) {  // compact: the held bytes to the front
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  const std::size_t taken = std::min(n, buffer_.size() - end_);
  std::memcpy(buffer_.data() + end_, bytes, taken);
  end_ += taken;
  return taken;
}

void PacketStreamParser::Drop(std::size_t n) {
  begin_ += n;
  if (begin_ == end_) begin_ = end_ = 0;
}

bool PacketStreamParser::Next(Packet* packet) {
  while (end_ > begin_) {
    const std::uint8_t* b = buffer_.data() + begin_;
    const std::size_t held = end_ - begin_;
    if (b[0] != kHeader0) {
      ++errors_.skipped_bytes;
      Drop(1);
      continue;
    }
    if (held < 2) return false;
    if (b[1] != kHeader1) {
      ++errors_.skipped_bytes;
      Drop(1);
      continue;
    }
    if (held < 3) return false;
    const std::uint8_t count = b[2];
    if (count < kMinCount || count > kMaxCount) {
      ++errors_.bad_count;
      ++errors_.skipped_bytes;
      Drop(1);  // resync from the byte after this 0xFA
      continue;
    }
    const std::size_t total = 3 + static_cast<std::size_t>(count);
    if (held < total) return false;  // total <= kMaxPacketBytes: the rest fits
    if (UnframePacket(b, total, packet) == UnframeError::kOk) {
      Drop(total);
      return true;
    }
    ++errors_.bad_checksum;
    ++errors_.skipped_bytes;
    Drop(1);
  }
  return false;
}

void PacketStreamParser::Reset() {
  begin_ = end_ = 0;
  errors_ = StreamErrors{};
}

}  // namespace vsgrasp::arcos
