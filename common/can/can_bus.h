#pragma once

// One interface for every CAN transport, so a driver (and the simulator's
// hardware-in-the-loop mode) does not care whether frames go through the kernel
// (SocketCAN, socketcan_bus.h) or a serial-line adapter (SLCAN, slcan_bus.h).
// open_can_bus.h makes one from a spec string ("socketcan:can0", "slcan:/dev/ttyACM0").
//
// Contract: Send and Receive are per-cycle calls and never throw; they return a
// CanResult whose message says what went wrong. Opening a bus (the constructors and
// factories) throws CanBusError (or std::invalid_argument for a bad argument).
// One thread uses a bus at a time. The bus owns its descriptor and closes it when
// destroyed.

#include <chrono>
#include <stdexcept>
#include <string>
#include <utility>

#include "common/can/can_frame.h"

namespace vsgrasp {

class CanBusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class CanStatus {
  kOk,       // sent, or a frame received
  kTimeout,  // Receive only: no frame within the timeout
  kError,    // see message; the bus may still be usable (an adapter's BEL) or not
};

struct CanResult {
  CanStatus status = CanStatus::kOk;
  std::string message;  // empty unless kError
  bool ok() const { return status == CanStatus::kOk; }
  static CanResult Ok() { return CanResult(); }
  static CanResult Timeout() { return CanResult{CanStatus::kTimeout, {}}; }
  static CanResult Error(std::string message) {
    return CanResult{CanStatus::kError, std::move(message)};
  }
};

class CanBus {
 public:
  virtual ~CanBus() = default;

  /// Queues `frame` for transmission (does not wait for the bus). An invalid frame
  /// (IsValidCanFrame) is an error, not sent.
  virtual CanResult Send(const CanFrame& frame) = 0;

  /// Waits at most `timeout` for the next frame from the bus and stores it in
  /// *frame: kOk with a frame, kTimeout, or kError.
  virtual CanResult Receive(CanFrame* frame, std::chrono::milliseconds timeout) = 0;

  /// What it is, for logs: "socketcan:can0", "slcan:/dev/ttyACM0@1000000".
  virtual std::string Describe() const = 0;
};

}  // namespace vsgrasp
