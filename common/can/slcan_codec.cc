#include "common/can/slcan_codec.h"

#include "common/base/assert.h"

namespace vsgrasp {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";
constexpr int kBitrates[] = {10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000};

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Reads `digits` hex digits at text[at]; false when one is not hex.
bool ReadHex(std::string_view text, size_t at, size_t digits, uint32_t* value) {
  uint32_t v = 0;
  for (size_t i = 0; i < digits; ++i) {
    const int d = HexValue(text[at + i]);
    if (d < 0) return false;
    v = (v << 4) | static_cast<uint32_t>(d);
  }
  *value = v;
  return true;
}

SlcanFrameParse Fail(SlcanLineError error) {
  SlcanFrameParse r;
  r.error = error;
  return r;
}

}  // namespace

const char* SlcanLineErrorName(SlcanLineError error) {
  switch (error) {
    case SlcanLineError::kNone:
      return "no error";
    case SlcanLineError::kEmpty:
      return "empty line";
    case SlcanLineError::kNotAFrame:
      return "not a frame line (t, T, r, R)";
    case SlcanLineError::kBadLength:
      return "line length does not match its dlc";
    case SlcanLineError::kBadHex:
      return "non-hex character";
    case SlcanLineError::kBadDlc:
      return "length digit not 0..8";
    case SlcanLineError::kIdOutOfRange:
      return "extended id above 1FFFFFFF";
    case SlcanLineError::kOverlong:
      return "line too long";
  }
  return "?";
}

size_t EncodeSlcanFrame(const CanFrame& frame, char* out, size_t capacity) {
  VSGRASP_DEMAND(IsValidCanFrame(frame));
  VSGRASP_DEMAND(capacity > kSlcanMaxFrameChars);
  size_t n = 0;
  out[n++] = frame.rtr ? (frame.extended ? 'R' : 'r') : (frame.extended ? 'T' : 't');
  const int id_digits = frame.extended ? 8 : 3;
  for (int i = id_digits - 1; i >= 0; --i) out[n++] = kHex[(frame.id >> (4 * i)) & 0xF];
  out[n++] = static_cast<char>('0' + frame.dlc);
  if (!frame.rtr) {
    for (int i = 0; i < frame.dlc; ++i) {
      out[n++] = kHex[frame.data[i] >> 4];
      out[n++] = kHex[frame.data[i] & 0xF];
    }
  }
  out[n++] = '\r';
  return n;
}

SlcanFrameParse ParseSlcanFrame(std::string_view line) {
  if (line.empty()) return Fail(SlcanLineError::kEmpty);
  if (line.size() > kSlcanMaxLineChars) return Fail(SlcanLineError::kOverlong);
  CanFrame f;
  switch (line[0]) {
    case 't':
      break;
    case 'T':
      f.extended = true;
      break;
    case 'r':
      f.rtr = true;
      break;
    case 'R':
      f.extended = f.rtr = true;
      break;
    default:
      return Fail(SlcanLineError::kNotAFrame);
  }
  const size_t id_digits = f.extended ? 8 : 3;
  if (line.size() < 1 + id_digits + 1) return Fail(SlcanLineError::kBadLength);
  if (!ReadHex(line, 1, id_digits, &f.id)) return Fail(SlcanLineError::kBadHex);
  if (f.extended && f.id > kCanExtendedIdMax) return Fail(SlcanLineError::kIdOutOfRange);
  // Three hex digits cannot exceed 0xFFF; a standard id is at most 0x7FF.
  if (!f.extended && f.id > kCanStandardIdMax) return Fail(SlcanLineError::kIdOutOfRange);
  const char dlc_char = line[1 + id_digits];
  if (dlc_char < '0' || dlc_char > '8') {
    return Fail(HexValue(dlc_char) < 0 ? SlcanLineError::kBadHex : SlcanLineError::kBadDlc);
  }
  f.dlc = static_cast<uint8_t>(dlc_char - '0');
  const size_t data_at = 2 + id_digits;
  const size_t data_chars = f.rtr ? 0 : 2u * f.dlc;
  const size_t rest = line.size() - data_at;
  if (rest != data_chars && rest != data_chars + 4) return Fail(SlcanLineError::kBadLength);
  for (size_t i = 0; i < f.dlc && !f.rtr; ++i) {
    uint32_t byte;
    if (!ReadHex(line, data_at + 2 * i, 2, &byte)) return Fail(SlcanLineError::kBadHex);
    f.data[i] = static_cast<uint8_t>(byte);
  }
  if (rest == data_chars + 4) {  // timestamp: checked, then dropped
    uint32_t unused;
    if (!ReadHex(line, data_at + data_chars, 4, &unused)) return Fail(SlcanLineError::kBadHex);
  }
  SlcanFrameParse r;
  r.frame = f;
  return r;
}

char SlcanBitrateCode(int bitrate_bps) {
  for (int i = 0; i < 9; ++i) {
    if (kBitrates[i] == bitrate_bps) return static_cast<char>('0' + i);
  }
  return 0;
}

int SlcanBitrateFromCode(char code) {
  if (code < '0' || code > '8') return 0;
  return kBitrates[code - '0'];
}

}  // namespace vsgrasp
