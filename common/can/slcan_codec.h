#pragma once

// The SLCAN (Lawicel) text form of one CAN frame and of the bit-rate command
// (docs/hardware.md §2): pure functions, no I/O, no heap. The byte-stream parsers
// on either side of the serial line are slcan_stream.h (the host's) and
// slcan_adapter.h (the adapter's, which the simulator plays); the serial-line bus is
// slcan_bus.h.
//
//   tIIIL<DD>*   standard data frame: 3 hex digits of id, the length 0..8, 2 hex
//                digits a byte          "t0C220A3C"
//   TIIIIIIIIL<DD>*  extended data frame (8 hex digits of id, at most 1FFFFFFF)
//   rIIIL  RIIIIIIIIL  remote frames (no data; L is the length asked for)
//   each line ends with '\r', which the functions here neither write nor expect
//   except EncodeSlcanFrame, which ends its line with it.
//
// Received lines may carry a 4-hex-digit timestamp after the data (an adapter with
// timestamps on, Lawicel "Z1"); the parser accepts and drops it. Hex is written in
// upper case and read in either case.
//
// No Debian package provides an SLCAN codec for C++ (slcand in can-utils turns an
// adapter into a kernel interface, which this machine's kernel does not have), so
// this is the project's own.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/can/can_frame.h"

namespace vsgrasp {

/// Characters of the longest frame line without its '\r': "T" + 8 + 1 + 16.
inline constexpr size_t kSlcanMaxFrameChars = 26;
/// The longest line a parser accepts: a frame plus a 4-digit timestamp.
inline constexpr size_t kSlcanMaxLineChars = kSlcanMaxFrameChars + 4;

/// Writes `frame`'s line and its '\r' into out[0..capacity); returns the number of
/// characters written. Demands a valid frame and capacity > kSlcanMaxFrameChars.
size_t EncodeSlcanFrame(const CanFrame& frame, char* out, size_t capacity);

enum class SlcanLineError {
  kNone,
  kEmpty,         // nothing before the '\r'
  kNotAFrame,     // the first character is not t, T, r or R
  kBadLength,     // the line is not as long as its dlc says (+ an optional timestamp)
  kBadHex,        // a non-hex character where a digit belongs
  kBadDlc,        // the length digit is not 0..8
  kIdOutOfRange,  // an extended id above 1FFFFFFF
  kOverlong,      // longer than kSlcanMaxLineChars (the stream parsers report it)
};
const char* SlcanLineErrorName(SlcanLineError error);

struct SlcanFrameParse {
  SlcanLineError error = SlcanLineError::kNone;
  CanFrame frame;  // when ok()
  bool ok() const { return error == SlcanLineError::kNone; }
};

/// Parses one frame line, without its '\r'.
SlcanFrameParse ParseSlcanFrame(std::string_view line);

/// One SLCAN line collected byte by byte in a fixed buffer, as both ends of
/// the line read them (the host's SlcanStreamParser, the SlcanAdapter): '\r'
/// ends a line, '\n' is ignored, a line longer than kSlcanMaxLineChars is
/// kept short and reported overlong at its end.
class SlcanLineBuffer {
 public:
  /// Adds `byte`; true at the end of a line, with the line in *line (its
  /// characters valid until the next Push) and whether it was overlong.
  bool Push(uint8_t byte, std::string_view* line, bool* overlong) {
    if (byte == '\n') return false;
    if (byte != '\r') {
      if (length_ < kSlcanMaxLineChars) {
        line_[length_++] = static_cast<char>(byte);
      } else {
        overlong_ = true;
      }
      return false;
    }
    *line = std::string_view(line_, length_);
    *overlong = overlong_;
    length_ = 0;
    overlong_ = false;
    return true;
  }
  /// Drops a partial line; true when there was one.
  bool Clear() {
    const bool partial = length_ > 0 || overlong_;
    length_ = 0;
    overlong_ = false;
    return partial;
  }

 private:
  char line_[kSlcanMaxLineChars];
  size_t length_ = 0;
  bool overlong_ = false;
};

/// The digit n of "Sn" for a bit rate (S0 10k, S1 20k, S2 50k, S3 100k, S4 125k,
/// S5 250k, S6 500k, S7 800k, S8 1M), or 0 when the rate has none.
char SlcanBitrateCode(int bitrate_bps);
/// The bit rate of "Sn"'s digit, or 0 when the digit names none.
int SlcanBitrateFromCode(char code);

}  // namespace vsgrasp
