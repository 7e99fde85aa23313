#pragma once

// CanFrame <-> Linux SocketCAN's struct can_frame (linux/can.h), both ways. Pure,
// so it is tested on machines whose kernel has no CAN support (this project's
// development and CI machines, docs/hardware.md §2).
//
// struct can_frame keeps the flags in the id word: CAN_EFF_FLAG (29-bit id),
// CAN_RTR_FLAG (remote), CAN_ERR_FLAG (an error frame the controller reports, not a
// frame on the bus); the id is masked by CAN_SFF_MASK or CAN_EFF_MASK.

#include <linux/can.h>

#include "common/can/can_frame.h"

namespace vsgrasp {

/// Demands a valid frame. Data past dlc is zero.
struct can_frame ToSocketCanFrame(const CanFrame& frame);

enum class SocketCanFrameError {
  kNone,
  kErrorFrame,  // CAN_ERR_FLAG: a controller error report
  kBadDlc,      // len above 8
};
const char* SocketCanFrameErrorName(SocketCanFrameError error);

/// Converts a frame read from a socket; *out is written only when kNone.
SocketCanFrameError FromSocketCanFrame(const struct can_frame& in, CanFrame* out);

}  // namespace vsgrasp
