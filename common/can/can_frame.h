#pragma once

// One classic CAN frame (CAN 2.0A/B, not CAN FD), the unit every transport in this
// folder sends and receives and the M5 codec (common/m5) encodes.
//
// Why here and not in common/m5: the frame belongs to the bus, not to the protocol
// spoken on it. The transports (SocketCAN, SLCAN) must not depend on one protocol,
// and the M5 codec must stay free of I/O, so the frame and its pure helpers
// (candump.h, bus_load.h) form their own small target, vsgrasp_can_frame, that both
// vsgrasp_m5 and vsgrasp_can link; vsgrasp_m5 never links the transports.
//
// A plain value: no heap, trivially copyable, so per-cycle code passes it freely.

#include <cstdint>
#include <cstring>

namespace vsgrasp {

inline constexpr uint32_t kCanStandardIdMax = 0x7FF;       // 11-bit identifier
inline constexpr uint32_t kCanExtendedIdMax = 0x1FFFFFFF;  // 29-bit identifier
inline constexpr int kCanMaxDlc = 8;

struct CanFrame {
  uint32_t id = 0;        // 0..0x7FF, or 0..0x1FFFFFFF when `extended`
  bool extended = false;  // 29-bit identifier (CAN 2.0B)
  bool rtr = false;       // remote frame: no data travels, dlc is the length asked for
  uint8_t dlc = 0;        // 0..8 data bytes
  uint8_t data[8] = {};   // data[0..dlc) is the payload; the rest is ignored (kept 0)
};

/// Whether the identifier fits its format and dlc is 0..8.
constexpr bool IsValidCanFrame(const CanFrame& f) {
  return f.dlc <= kCanMaxDlc && f.id <= (f.extended ? kCanExtendedIdMax : kCanStandardIdMax);
}

/// Equal on the wire: same identifier, format, kind and length, and (for a data
/// frame) the same first `dlc` bytes. Bytes past dlc do not count.
inline bool operator==(const CanFrame& a, const CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.rtr != b.rtr || a.dlc != b.dlc) return false;
  return a.rtr || a.dlc > kCanMaxDlc || std::memcmp(a.data, b.data, a.dlc) == 0;
}
inline bool operator!=(const CanFrame& a, const CanFrame& b) { return !(a == b); }

}  // namespace vsgrasp
