#include "common/can/candump.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/base/assert.h"

namespace vsgrasp {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

CandumpParse Fail(std::string_view input, const std::string& why) {
  CandumpParse r;
  r.error = "candump frame \"" + std::string(input) + "\": " + why;
  return r;
}

}  // namespace

std::string FormatCandumpFrame(const CanFrame& frame) {
  VSGRASP_DEMAND(IsValidCanFrame(frame));
  std::string s;
  const int id_digits = frame.extended ? 8 : 3;
  for (int i = id_digits - 1; i >= 0; --i) s += kHex[(frame.id >> (4 * i)) & 0xF];
  s += '#';
  if (frame.rtr) {
    s += 'R';
    if (frame.dlc > 0) s += static_cast<char>('0' + frame.dlc);
    return s;
  }
  for (int i = 0; i < frame.dlc; ++i) {
    s += kHex[frame.data[i] >> 4];
    s += kHex[frame.data[i] & 0xF];
  }
  return s;
}

std::string FormatCandumpLine(double time_s, std::string_view interface, const CanFrame& frame) {
  char stamp[48];
  std::snprintf(stamp, sizeof(stamp), "(%.6f) ", time_s);
  return stamp + std::string(interface) + " " + FormatCandumpFrame(frame);
}

CandumpParse ParseCandumpFrame(std::string_view text) {
  const size_t hash = text.find('#');
  if (hash == std::string_view::npos) return Fail(text, "no '#' between id and data");
  const std::string_view id_text = text.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return Fail(text, "the id must be 3 hex digits (standard) or 8 (extended)");
  }
  CanFrame f;
  f.extended = id_text.size() == 8;
  for (char c : id_text) {
    const int v = HexValue(c);
    if (v < 0) return Fail(text, "the id is not hexadecimal");
    f.id = (f.id << 4) | static_cast<uint32_t>(v);
  }
  if (f.id > (f.extended ? kCanExtendedIdMax : kCanStandardIdMax)) {
    return Fail(text,
                f.extended ? "an extended id is at most 1FFFFFFF" : "a standard id is at most 7FF");
  }
  std::string_view data = text.substr(hash + 1);
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    f.rtr = true;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8') {
      f.dlc = static_cast<uint8_t>(data[1] - '0');
    } else if (data.size() != 1) {
      return Fail(text, "a remote frame is ID#R or ID#R0..ID#R8");
    }
  } else {
    size_t i = 0;
    while (i < data.size()) {
      if (data[i] == '.') {
        ++i;
        continue;
      }
      if (i + 1 >= data.size()) return Fail(text, "the data has an odd number of hex digits");
      const int hi = HexValue(data[i]), lo = HexValue(data[i + 1]);
      if (hi < 0 || lo < 0) return Fail(text, "the data is not hexadecimal");
      if (f.dlc == kCanMaxDlc) return Fail(text, "more than 8 data bytes");
      f.data[f.dlc++] = static_cast<uint8_t>(hi * 16 + lo);
      i += 2;
    }
  }
  CandumpParse r;
  r.ok = true;
  r.frame = f;
  return r;
}

CandumpParse ParseCandumpLine(std::string_view line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || line.back() == ' ')) {
    line.remove_suffix(1);
  }
  auto fail = [&](const char* why) {
    CandumpParse r;
    r.error = "candump line \"" + std::string(line) + "\": " + why;
    return r;
  };
  if (line.empty() || line[0] != '(') return fail("expected \"(TIME) IFACE ID#DATA\"");
  const size_t close = line.find(')');
  if (close == std::string_view::npos) return fail("no ')' after the time");
  const std::string stamp(line.substr(1, close - 1));
  char* end = nullptr;
  const double time_s = std::strtod(stamp.c_str(), &end);
  if (stamp.empty() || end != stamp.c_str() + stamp.size() || !std::isfinite(time_s)) {
    return fail("the time is not a number");
  }
  if (close + 1 >= line.size() || line[close + 1] != ' ') return fail("no space after the time");
  const std::string_view rest = line.substr(close + 2);
  const size_t space = rest.find(' ');
  if (space == 0 || space == std::string_view::npos) return fail("expected an interface name");
  CandumpParse r = ParseCandumpFrame(rest.substr(space + 1));
  if (!r.ok) return r;
  r.time_s = time_s;
  r.interface = std::string(rest.substr(0, space));
  return r;
}

}  // namespace vsgrasp
