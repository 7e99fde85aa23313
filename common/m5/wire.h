#pragma once

// Little-endian packing of the M5 frame's value fields (bytes 2-5, 6-7), written
// with shifts so the result does not depend on the host's byte order, and the
// float's bits moved with memcpy (no type punning). Shared by host_codec.cc and
// module_codec.cc only; not part of the codec's interface.

#include <cstdint>
#include <cstring>

namespace vsgrasp {
namespace m5 {
namespace wire {

inline void PutUint16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline uint16_t GetUint16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
inline void PutUint32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline uint32_t GetUint32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
inline void PutFloat(uint8_t* p, float v) {
  static_assert(sizeof(float) == 4, "IEEE-754 single precision expected");
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  PutUint32(p, bits);
}
inline float GetFloat(const uint8_t* p) {
  const uint32_t bits = GetUint32(p);
  float v;
  std::memcpy(&v, &bits, 4);
  return v;
}
inline void PutInt32(uint8_t* p, int32_t v) { PutUint32(p, static_cast<uint32_t>(v)); }
inline int32_t GetInt32(const uint8_t* p) { return static_cast<int32_t>(GetUint32(p)); }

}  // namespace wire
}  // namespace m5
}  // namespace vsgrasp
