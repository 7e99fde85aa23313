#pragma once

// Bits on the wire of a classic CAN frame, so a scheduler can state how many frames
// fit in a cycle and what load they put on the bus (docs/hardware.md §1, "Timing").
//
// A standard (CAN 2.0A, 11-bit id) data frame with n data bytes is
//
//   SOF 1 + id 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + data 8n + CRC 15     = 34 + 8n
//   + CRC delimiter 1 + ACK slot 1 + ACK delimiter 1 + EOF 7 + IFS 3   = 13
//                                                                      = 47 + 8n bits
//
// (an extended, 29-bit frame: 67 + 8n, of which 54 + 8n are stuffed). Bit stuffing
// adds one bit after five equal bits, only in SOF..CRC; the worst case is one stuff
// bit every four bits after the first, floor((34 + 8n - 1) / 4) for a standard frame
// (Davis, Burns, Bril, Lukkien: "Controller Area Network (CAN) schedulability
// analysis: refuted, revisited and revised", 2007). So an 8-byte standard frame is
// 111 bits without stuffing and 135 in the worst case: 0.111-0.135 ms at 1 Mbit/s.
// The interframe space (IFS) is counted, so back-to-back frames add up exactly.
//
// A remote frame carries no data: it costs what a data frame of dlc 0 costs.

#include "common/can/can_frame.h"

namespace vsgrasp {

enum class CanStuffing {
  kNone,       // no stuff bits: the minimum, what a frame of alternating bits costs
  kWorstCase,  // the most stuff bits the frame's length allows: use this for a schedule
};

/// Bits of a standard (11-bit) data frame with `dlc` (0..8) bytes, IFS included.
constexpr int CanStandardFrameBits(int dlc, CanStuffing stuffing) {
  const int stuffable = 34 + 8 * dlc;
  return 47 + 8 * dlc + (stuffing == CanStuffing::kWorstCase ? (stuffable - 1) / 4 : 0);
}

/// Bits of an extended (29-bit) data frame with `dlc` (0..8) bytes, IFS included.
constexpr int CanExtendedFrameBits(int dlc, CanStuffing stuffing) {
  const int stuffable = 54 + 8 * dlc;
  return 67 + 8 * dlc + (stuffing == CanStuffing::kWorstCase ? (stuffable - 1) / 4 : 0);
}

/// Bits of `frame` on the wire (a remote frame as dlc 0). Demands a valid frame.
int CanFrameBits(const CanFrame& frame, CanStuffing stuffing);

/// Time on the wire of `bits` at `bitrate_bps` (e.g. 500000, 1000000), in seconds.
constexpr double CanBitsTime_s(int bits, int bitrate_bps) {
  return static_cast<double>(bits) / bitrate_bps;
}

/// Fraction (0..; above 1 means it does not fit) of the bus that `bits_per_cycle`
/// repeated at `cycle_hz` take at `bitrate_bps`.
constexpr double CanBusLoad(int bits_per_cycle, double cycle_hz, int bitrate_bps) {
  return bits_per_cycle * cycle_hz / bitrate_bps;
}

}  // namespace vsgrasp
