#include "common/can/socketcan_frame.h"

#include <cstring>

#include "common/base/assert.h"

namespace vsgrasp {

struct can_frame ToSocketCanFrame(const CanFrame& frame) {
  VSGRASP_DEMAND(IsValidCanFrame(frame));
  struct can_frame out;
  std::memset(&out, 0, sizeof(out));
  out.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0u) | (frame.rtr ? CAN_RTR_FLAG : 0u);
  out.len = frame.dlc;
  if (!frame.rtr) std::memcpy(out.data, frame.data, frame.dlc);
  return out;
}

const char* SocketCanFrameErrorName(SocketCanFrameError error) {
  switch (error) {
    case SocketCanFrameError::kNone:
      return "no error";
    case SocketCanFrameError::kErrorFrame:
      return "an error frame (CAN_ERR_FLAG)";
    case SocketCanFrameError::kBadDlc:
      return "length above 8";
  }
  return "?";
}

SocketCanFrameError FromSocketCanFrame(const struct can_frame& in, CanFrame* out) {
  if (in.can_id & CAN_ERR_FLAG) return SocketCanFrameError::kErrorFrame;
  if (in.len > kCanMaxDlc) return SocketCanFrameError::kBadDlc;
  CanFrame f;
  f.extended = (in.can_id & CAN_EFF_FLAG) != 0;
  f.rtr = (in.can_id & CAN_RTR_FLAG) != 0;
  f.id = in.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  f.dlc = in.len;
  if (!f.rtr) std::memcpy(f.data, in.data, f.dlc);
  *out = f;
  return SocketCanFrameError::kNone;
}

}  // namespace vsgrasp
