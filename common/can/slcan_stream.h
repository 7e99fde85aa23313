#pragma once

// The host's SLCAN stream parser: turns the bytes an adapter sends into events,
// one byte at a time, so it does not care how reads split the stream.
//
//   "\r"            kOk           the adapter accepted a command
//   "z\r" / "Z\r"   kTransmitted  the adapter accepted a frame to send
//   BEL (0x07)      kError        the adapter refused a command or a frame
//   "t...\r" etc.   kFrame        a frame received from the bus
//   anything else   kBadLine      counted, then dropped; the parser resynchronises
//                                 at the next '\r' (or BEL)
//
// Bounded: a line longer than kSlcanMaxLineChars is dropped whole (kBadLine with
// kOverlong at its '\r'); the parser holds one line and nothing else. '\n' is
// ignored (adapters that end lines with "\r\n"). No heap, no exceptions.

#include <cstddef>
#include <cstdint>

#include "common/can/can_frame.h"
#include "common/can/slcan_codec.h"

namespace vsgrasp {

enum class SlcanEventKind { kFrame, kOk, kTransmitted, kError, kBadLine };

struct SlcanEvent {
  SlcanEventKind kind = SlcanEventKind::kOk;
  CanFrame frame;                                     // kFrame
  SlcanLineError line_error = SlcanLineError::kNone;  // kBadLine
};

struct SlcanStreamStats {
  uint64_t frames = 0;
  uint64_t oks = 0;
  uint64_t transmitted = 0;
  uint64_t errors = 0;     // BELs
  uint64_t bad_lines = 0;  // malformed, unknown, overlong, or cut by a BEL
};

class SlcanStreamParser {
 public:
  /// Feeds one byte; returns true and fills *event when the byte completes one.
  bool Push(uint8_t byte, SlcanEvent* event);
  const SlcanStreamStats& stats() const { return stats_; }

 private:
  SlcanLineBuffer line_;
  SlcanStreamStats stats_;
};

}  // namespace vsgrasp
