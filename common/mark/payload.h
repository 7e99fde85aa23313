#pragma once

// The mark's payload (docs/method.md §1): what the QR code (or the registry entry of an
// AprilTag mark) says about the object.
//
// Canonical text, exactly 15 ASCII bytes, fields in this order:
//
//   bytes  field        values
//   0-1    name         two letters [A-Za-z] (first letters of the name's first two words)
//   2      serial       one character [1-9A-Za-z]; name + serial identify the object
//   3-10   sizes        "LL*WW*HH": length, width, height in whole centimetres,
//                       two decimal digits each, 01..99 (00 is rejected: a zero
//                       size would tell the gripper to close on nothing)
//   11     material     p plastic, g glass, z paper, w wood, s metal, t textile
//   12     force        H huge, L large, M middle, S small, T tiny
//   13     position     u upper, m middle, b bottom
//   14     orientation  a above, f front, b back, l left, r right
//
// Example: "Cu108*08*12gMmf" (a cup, serial 1, 8 x 8 x 12 cm, glass, middle force,
// grasp at the middle, from the front).
//
// Versioned longer form (this project's design): the canonical 15 bytes, then
// ";v<N>;" and version-specific fields. Version 1 carries the printed outer ring
// diameter D in millimetres, three digits 001..999:
//
//   "Cu108*08*12gMmf;v1;D080"   (23 bytes, D = 80 mm)
//
// Decoding rules: the first 15 bytes are always decoded by the canonical rules,
// so every reader understands every mark. A v1 suffix is validated strictly. A
// suffix of a later version (";v2;..." and up) is kept raw in
// `Payload::unknown_extension` and not interpreted, so old readers still read new
// marks. Anything else after byte 15 is an error. The price of the longer form:
// it needs a QR version 2 symbol (25 modules) instead of version 1 (21 modules),
// so it decodes from about 16% less far.
//
// Errors: DecodePayload never throws (perception calls it on every decoded
// code); it returns a PayloadDecodeResult whose `field` names the bad field and
// whose `error` is a one-line reason. EncodePayload throws std::invalid_argument
// naming the bad field (a bad struct is a caller's input error).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace vsgrasp {

enum class Material { kPlastic, kGlass, kPaper, kWood, kMetal, kTextile };
enum class Force { kHuge, kLarge, kMiddle, kSmall, kTiny };
enum class GraspPosition { kUpper, kMiddle, kBottom };
enum class GraspOrientation { kAbove, kFront, kBack, kLeft, kRight };

struct Payload {
  std::string name;  // exactly two letters
  char serial = '1';
  int length_cm = 0;
  int width_cm = 0;
  int height_cm = 0;
  Material material = Material::kPlastic;
  Force force = Force::kMiddle;
  GraspPosition position = GraspPosition::kMiddle;
  GraspOrientation orientation = GraspOrientation::kFront;
  /// Printed outer ring diameter D (mm); only in the v1 form.
  std::optional<int> diameter_mm;
  /// Raw suffix of a later, unknown version (e.g. ";v2;..."), kept so it can be
  /// re-encoded unchanged; empty otherwise.
  std::string unknown_extension;

  bool operator==(const Payload& other) const;
};

struct PayloadDecodeResult {
  bool ok = false;
  Payload payload;    // valid when ok
  std::string field;  // when !ok: the offending field ("name", "serial", "length",
                      // "width", "height", "sizes", "material", "force", "position",
                      // "orientation", "length_total", "version", "diameter_mm")
  std::string error;  // when !ok: one-line reason, naming the field
};

/// Number of bytes of the canonical form.
inline constexpr int kCanonicalPayloadBytes = 15;

/// The bits of each canonical byte that every valid payload shares, {mask,
/// value} (e.g. byte 5 is '*': mask 0xFF; a digit's high nibble is 3: mask
/// 0xF0, value 0x30), for a decoder that fixes what it knows (the code
/// reader's payload-aware grid decoding, perception/qr_decode.h).
std::array<std::array<std::uint8_t, 2>, kCanonicalPayloadBytes> CanonicalPayloadKnownBits();

/// Decodes canonical or versioned text. Never throws.
PayloadDecodeResult DecodePayload(std::string_view text);

/// Encodes `payload`: the canonical 15 bytes, plus ";v1;Dddd" when diameter_mm is
/// set (and the raw unknown_extension otherwise, if any). Throws
/// std::invalid_argument naming the bad field.
std::string EncodePayload(const Payload& payload);

/// Only the canonical 15 bytes (drops diameter and extensions). Throws like
/// EncodePayload.
std::string EncodeCanonicalPayload(const Payload& payload);

/// One-letter codes and readable names of the enums ("glass", "middle", ...).
char MaterialCode(Material m);
char ForceCode(Force f);
char PositionCode(GraspPosition p);
char OrientationCode(GraspOrientation o);
const char* MaterialName(Material m);
const char* ForceName(Force f);
const char* PositionName(GraspPosition p);
const char* OrientationName(GraspOrientation o);

}  // namespace vsgrasp
