#pragma once

// The adapter's end of an SLCAN serial line: what a USB-CAN adapter (CANable,
// USBtin) does with the host's bytes. The simulator's hardware-in-the-loop mode
// holds a pseudo-terminal's master and plays adapter and bus with it, and the tests
// run SlcanBus against it. Pure: it is fed bytes and says what to answer and which
// frame to put on the bus; the caller owns the I/O.
//
// Commands (each ended by '\r'; docs/hardware.md §2):
//   Sn   set the bit rate (n = 0..8); only while closed     -> "\r", else BEL
//   O    open the channel; only while closed, after Sn      -> "\r", else BEL
//   C    close the channel (also when closed: idempotent)   -> "\r"
//   t/T/r/R...  transmit a frame; only while open           -> "z\r" (t, r) or
//                                                              "Z\r" (T, R), else BEL
//   ""   a bare '\r' (hosts send some to flush a partial line) -> "\r"
//   anything else, a malformed frame or an overlong line   -> BEL
// Frames from the bus to the host are lines from EncodeReceived. '\n' is ignored.
// Bounded like SlcanStreamParser: one line of kSlcanMaxLineChars, no heap.

#include <cstddef>
#include <cstdint>

#include "common/can/can_frame.h"
#include "common/can/slcan_codec.h"

namespace vsgrasp {

enum class SlcanHostCommand { kSetBitrate, kOpen, kClose, kTransmit, kFlush, kInvalid };

struct SlcanAdapterStep {
  SlcanHostCommand command = SlcanHostCommand::kInvalid;
  bool accepted = false;  // answered with success (false: BEL)
  char reply[2] = {};     // the answer to write back to the host
  uint8_t reply_length = 0;
  CanFrame frame;       // kTransmit, accepted: the frame to put on the bus
  int bitrate_bps = 0;  // kSetBitrate: the rate asked for (0: no such code)
};

class SlcanAdapter {
 public:
  /// Feeds one byte from the host; returns true and fills *step when it ends a command.
  bool Push(uint8_t byte, SlcanAdapterStep* step);

  bool is_open() const { return open_; }
  /// The bit rate set by the last accepted Sn; 0 before any.
  int bitrate_bps() const { return bitrate_bps_; }

  /// The line (with '\r') that tells the host `frame` arrived from the bus; same
  /// contract as EncodeSlcanFrame.
  static size_t EncodeReceived(const CanFrame& frame, char* out, size_t capacity) {
    return EncodeSlcanFrame(frame, out, capacity);
  }

 private:
  void Answer(SlcanAdapterStep* step, bool accepted, char transmit_ack = 0);

  SlcanLineBuffer line_;
  bool open_ = false;
  int bitrate_bps_ = 0;
};

}  // namespace vsgrasp
