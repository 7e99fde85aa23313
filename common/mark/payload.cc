#include "common/mark/payload.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <stdexcept>

namespace vsgrasp {
namespace {

// The code tables, indexed by the enum's value. One place defines each mapping,
// used by both directions.
constexpr std::array<char, 6> kMaterialCodes = {'p', 'g', 'z', 'w', 's', 't'};
constexpr std::array<const char*, 6> kMaterialNames = {"plastic", "glass", "paper",
                                                       "wood",    "metal", "textile"};
constexpr std::array<char, 5> kForceCodes = {'H', 'L', 'M', 'S', 'T'};
constexpr std::array<const char*, 5> kForceNames = {"huge", "large", "middle", "small", "tiny"};
constexpr std::array<char, 3> kPositionCodes = {'u', 'm', 'b'};
constexpr std::array<const char*, 3> kPositionNames = {"upper", "middle", "bottom"};
constexpr std::array<char, 5> kOrientationCodes = {'a', 'f', 'b', 'l', 'r'};
constexpr std::array<const char*, 5> kOrientationNames = {"above", "front", "back", "left",
                                                          "right"};

bool IsAsciiLetter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool IsDigit(char c) { return c >= '0' && c <= '9'; }
bool IsSerial(char c) { return (c >= '1' && c <= '9') || IsAsciiLetter(c); }

// Printable form of one byte for error messages (a control byte shows as \xNN).
std::string Show(char c) {
  const unsigned char u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7f) return std::string("'") + c + "'";
  static const char* hex = "0123456789abcdef";
  return std::string("byte \\x") + hex[u >> 4] + hex[u & 15];
}

template <size_t N>
int IndexOf(const std::array<char, N>& codes, char c) {
  for (size_t i = 0; i < N; ++i) {
    if (codes[i] == c) return static_cast<int>(i);
  }
  return -1;
}

PayloadDecodeResult Fail(const std::string& field, const std::string& reason) {
  PayloadDecodeResult r;
  r.ok = false;
  r.field = field;
  r.error = field + ": " + reason;
  return r;
}

// Two decimal digits at text[at], 01..99.
bool ParseSize(std::string_view text, size_t at, const char* field, int* value,
               PayloadDecodeResult* failure) {
  const char a = text[at], b = text[at + 1];
  if (!IsDigit(a) || !IsDigit(b)) {
    *failure = Fail(field, std::string("expected two digits (cm) at bytes ") + std::to_string(at) +
                               "-" + std::to_string(at + 1) + ", got " + Show(a) + " " + Show(b));
    return false;
  }
  *value = (a - '0') * 10 + (b - '0');
  if (*value == 0) {
    *failure = Fail(field, "size 00 cm is not allowed (01..99)");
    return false;
  }
  return true;
}

void ThrowField(const std::string& field, const std::string& reason) {
  throw std::invalid_argument("payload " + field + ": " + reason);
}

void ValidateForEncode(const Payload& p) {
  if (p.name.size() != 2 || !IsAsciiLetter(p.name[0]) || !IsAsciiLetter(p.name[1])) {
    ThrowField("name", "must be exactly two letters [A-Za-z], got \"" + p.name + "\"");
  }
  if (!IsSerial(p.serial))
    ThrowField("serial", "must be one of [1-9A-Za-z], got " + Show(p.serial));
  const std::pair<const char*, int> sizes[] = {
      {"length", p.length_cm}, {"width", p.width_cm}, {"height", p.height_cm}};
  for (const auto& [field, v] : sizes) {
    if (v < 1 || v > 99) ThrowField(field, "must be 1..99 cm, got " + std::to_string(v));
  }
  if (static_cast<size_t>(p.material) >= kMaterialCodes.size())
    ThrowField("material", "out of range");
  if (static_cast<size_t>(p.force) >= kForceCodes.size()) ThrowField("force", "out of range");
  if (static_cast<size_t>(p.position) >= kPositionCodes.size())
    ThrowField("position", "out of range");
  if (static_cast<size_t>(p.orientation) >= kOrientationCodes.size()) {
    ThrowField("orientation", "out of range");
  }
  if (p.diameter_mm && (*p.diameter_mm < 1 || *p.diameter_mm > 999)) {
    ThrowField("diameter_mm", "must be 1..999 mm, got " + std::to_string(*p.diameter_mm));
  }
  if (p.diameter_mm && !p.unknown_extension.empty()) {
    ThrowField("version",
               "a payload carries either a v1 diameter or an unknown extension, not both");
  }
  if (!p.unknown_extension.empty()) {
    const PayloadDecodeResult check = DecodePayload(
        "Aa1"
        "01*01*01"
        "pHua" +
        p.unknown_extension);
    if (!check.ok) ThrowField(check.field, check.error);
    if (check.payload.unknown_extension != p.unknown_extension) {
      ThrowField("version",
                 "unknown_extension must be of version 2 or later; use diameter_mm for v1");
    }
  }
}

}  // namespace

bool Payload::operator==(const Payload& o) const {
  return name == o.name && serial == o.serial && length_cm == o.length_cm &&
         width_cm == o.width_cm && height_cm == o.height_cm && material == o.material &&
         force == o.force && position == o.position && orientation == o.orientation &&
         diameter_mm == o.diameter_mm && unknown_extension == o.unknown_extension;
}

PayloadDecodeResult DecodePayload(std::string_view text) {
  if (text.size() < static_cast<size_t>(kCanonicalPayloadBytes)) {
    return Fail("length_total", "expected at least 15 bytes, got " + std::to_string(text.size()));
  }
  Payload p;
  if (!IsAsciiLetter(text[0]) || !IsAsciiLetter(text[1])) {
    return Fail("name", "bytes 0-1 must be two letters [A-Za-z], got " + Show(text[0]) + " " +
                            Show(text[1]));
  }
  p.name = std::string(text.substr(0, 2));
  if (!IsSerial(text[2])) return Fail("serial", "byte 2 must be [1-9A-Za-z], got " + Show(text[2]));
  p.serial = text[2];
  PayloadDecodeResult failure;
  if (!ParseSize(text, 3, "length", &p.length_cm, &failure)) return failure;
  if (text[5] != '*')
    return Fail("sizes", "byte 5 must be '*' between length and width, got " + Show(text[5]));
  if (!ParseSize(text, 6, "width", &p.width_cm, &failure)) return failure;
  if (text[8] != '*')
    return Fail("sizes", "byte 8 must be '*' between width and height, got " + Show(text[8]));
  if (!ParseSize(text, 9, "height", &p.height_cm, &failure)) return failure;
  int i = IndexOf(kMaterialCodes, text[11]);
  if (i < 0) return Fail("material", "byte 11 must be one of p g z w s t, got " + Show(text[11]));
  p.material = static_cast<Material>(i);
  i = IndexOf(kForceCodes, text[12]);
  if (i < 0) return Fail("force", "byte 12 must be one of H L M S T, got " + Show(text[12]));
  p.force = static_cast<Force>(i);
  i = IndexOf(kPositionCodes, text[13]);
  if (i < 0) return Fail("position", "byte 13 must be one of u m b, got " + Show(text[13]));
  p.position = static_cast<GraspPosition>(i);
  i = IndexOf(kOrientationCodes, text[14]);
  if (i < 0) return Fail("orientation", "byte 14 must be one of a f b l r, got " + Show(text[14]));
  p.orientation = static_cast<GraspOrientation>(i);

  const std::string_view rest = text.substr(kCanonicalPayloadBytes);
  if (!rest.empty()) {
    // ";v<N>;" with N a decimal number without leading zero.
    if (rest.size() < 4 || rest[0] != ';' || rest[1] != 'v') {
      return Fail("version", "after the 15 canonical bytes expected \";v<N>;\"");
    }
    size_t k = 2;
    int version = 0;
    while (k < rest.size() && IsDigit(rest[k]) && k < 6) version = version * 10 + (rest[k++] - '0');
    if (k == 2 || rest[2] == '0' || k >= rest.size() || rest[k] != ';') {
      return Fail("version", "malformed version tag, expected \";v<N>;\" with N >= 1");
    }
    const std::string_view body = rest.substr(k + 1);
    if (version == 1) {
      if (body.size() != 4 || body[0] != 'D' || !IsDigit(body[1]) || !IsDigit(body[2]) ||
          !IsDigit(body[3])) {
        return Fail("diameter_mm", "v1 expects exactly \"D\" and three digits (mm), e.g. D080");
      }
      const int d = (body[1] - '0') * 100 + (body[2] - '0') * 10 + (body[3] - '0');
      if (d == 0) return Fail("diameter_mm", "diameter 000 mm is not allowed (001..999)");
      p.diameter_mm = d;
    } else {
      p.unknown_extension = std::string(rest);
    }
  }
  PayloadDecodeResult ok;
  ok.ok = true;
  ok.payload = std::move(p);
  return ok;
}

std::string EncodeCanonicalPayload(const Payload& p) {
  ValidateForEncode(p);
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%c%c%c%02d*%02d*%02d%c%c%c%c", p.name[0], p.name[1], p.serial,
                p.length_cm, p.width_cm, p.height_cm, MaterialCode(p.material), ForceCode(p.force),
                PositionCode(p.position), OrientationCode(p.orientation));
  return std::string(buf, kCanonicalPayloadBytes);
}

std::string EncodePayload(const Payload& p) {
  std::string text = EncodeCanonicalPayload(p);
  if (p.diameter_mm) {
    char buf[16];
    std::snprintf(buf, sizeof(buf), ";v1;D%03d", *p.diameter_mm);
    text += buf;
  } else {
    text += p.unknown_extension;
  }
  return text;
}

char MaterialCode(Material m) { return kMaterialCodes.at(static_cast<size_t>(m)); }
char ForceCode(Force f) { return kForceCodes.at(static_cast<size_t>(f)); }
char PositionCode(GraspPosition p) { return kPositionCodes.at(static_cast<size_t>(p)); }
char OrientationCode(GraspOrientation o) { return kOrientationCodes.at(static_cast<size_t>(o)); }
const char* MaterialName(Material m) { return kMaterialNames.at(static_cast<size_t>(m)); }
const char* ForceName(Force f) { return kForceNames.at(static_cast<size_t>(f)); }
const char* PositionName(GraspPosition p) { return kPositionNames.at(static_cast<size_t>(p)); }
const char* OrientationName(GraspOrientation o) {
  return kOrientationNames.at(static_cast<size_t>(o));
}

std::array<std::array<std::uint8_t, 2>, kCanonicalPayloadBytes> CanonicalPayloadKnownBits() {
  // Per byte, the bits every allowed character shares: mask = the bits on
  // which no two allowed characters differ, value = those bits.
  auto common = [](auto allowed) {
    int first = -1, differ = 0;
    for (int c = 0; c < 256; ++c) {
      if (!allowed(char(c))) continue;
      if (first < 0) first = c;
      differ |= c ^ first;
    }
    const int mask = ~differ & 0xFF;
    return std::array<std::uint8_t, 2>{std::uint8_t(mask), std::uint8_t(first & mask)};
  };
  auto in = [](const auto& codes) {
    return [&codes](char c) { return std::find(codes.begin(), codes.end(), c) != codes.end(); };
  };
  std::array<std::array<std::uint8_t, 2>, kCanonicalPayloadBytes> bits{};
  bits[0] = bits[1] = common(IsAsciiLetter);
  bits[2] = common(IsSerial);
  for (int i : {3, 4, 6, 7, 9, 10}) bits[size_t(i)] = common(IsDigit);
  bits[5] = bits[8] = common([](char c) { return c == '*'; });
  bits[11] = common(in(kMaterialCodes));
  bits[12] = common(in(kForceCodes));
  bits[13] = common(in(kPositionCodes));
  bits[14] = common(in(kOrientationCodes));
  return bits;
}

}  // namespace vsgrasp
