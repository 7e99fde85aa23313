#include "common/can/bus_load.h"

#include "common/base/assert.h"

namespace vsgrasp {

int CanFrameBits(const CanFrame& frame, CanStuffing stuffing) {
  VSGRASP_DEMAND(IsValidCanFrame(frame));
  const int data_bytes = frame.rtr ? 0 : frame.dlc;
  return frame.extended ? CanExtendedFrameBits(data_bytes, stuffing)
                        : CanStandardFrameBits(data_bytes, stuffing);
}

}  // namespace vsgrasp
