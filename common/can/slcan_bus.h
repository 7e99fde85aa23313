#pragma once

// CanBus over a serial-line CAN adapter speaking SLCAN (CANable, USBtin, or a
// pseudo-terminal with SlcanAdapter behind it), docs/hardware.md §2.
//
// Opening runs the adapter's start sequence and waits for each answer:
//   "C\r"   close whatever a previous user left open (either answer is fine)
//   "Sn\r"  the bit rate (S4 125k, S5 250k, S6 500k, S8 1M; slcan_codec.h)
//   "O\r"   open the channel
// and throws CanBusError when the adapter refuses (BEL) or does not answer within
// SlcanOptions::answer_timeout. The destructor sends "C\r" (without waiting).
//
// Send writes the frame's line and returns without waiting for the adapter's answer
// (a round trip per frame would cost a USB frame time each); the answers ("z\r",
// "\r", BEL) are read by Receive, which returns kError for a BEL (the adapter
// refused a frame: the bus is still usable) and counts the rest (stats()).
//
// Ownership: the bus owns its SerialPort. Bounded: a fixed read buffer and the
// parser's one line; no allocation on the per-frame path except an error's message.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "common/can/can_bus.h"
#include "common/can/slcan_stream.h"
#include "common/serial/serial_port.h"

namespace vsgrasp {

struct SlcanOptions {
  int bitrate_bps = 1000000;  // the CAN bit rate; one of SlcanBitrateCode's
  int serial_baud = 115200;   // the serial line's (USB adapters ignore it)
  std::chrono::milliseconds answer_timeout{500};
};

class SlcanBus : public CanBus {
 public:
  /// Opens the serial device at `path` and the adapter on it. Throws
  /// std::invalid_argument for a bit rate SLCAN has no code for, SerialError when the
  /// device cannot be opened, CanBusError when the adapter does not cooperate.
  static std::unique_ptr<SlcanBus> Open(const std::string& path, const SlcanOptions& options);

  /// The same on an already open port (taken over).
  SlcanBus(SerialPort port, const SlcanOptions& options);
  ~SlcanBus() override;

  CanResult Send(const CanFrame& frame) override;
  CanResult Receive(CanFrame* frame, std::chrono::milliseconds timeout) override;
  std::string Describe() const override;

  const SlcanStreamStats& stats() const { return parser_.stats(); }

 private:
  // Sends `command` (with its '\r') and waits for kOk or kError; frames arriving
  // meanwhile are dropped. Returns false on BEL; throws CanBusError on no answer.
  bool Command(const char* command);
  // Waits at most `timeout` for the next event.
  bool NextEvent(SlcanEvent* event, std::chrono::milliseconds timeout, std::string* error);

  SerialPort port_;
  SlcanOptions options_;
  SlcanStreamParser parser_;
  uint8_t rx_[256];
  size_t rx_begin_ = 0;
  size_t rx_end_ = 0;
};

}  // namespace vsgrasp
