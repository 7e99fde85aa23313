#pragma once

// The byte stream a base driver talks to its base over: a serial line in the
// process (SerialTransport, on common/serial's SerialPort), an in-memory robot
// in the tests (tests/drivers/base/scripted_arcos_robot.h). Two calls, so a
// test's robot needs no file descriptors and no threads.
//
// Contract: Write sends all bytes or throws; Read returns what arrived (at most
// `size` bytes), waiting at most `timeout` for the first one, 0 on timeout.
// Both throw (std::runtime_error, e.g. SerialError) when the line is gone.
//
// Ownership: SerialTransport borrows its port, which outlives it.

#include <chrono>
#include <cstddef>
#include <cstdint>

#include "common/serial/serial_port.h"

namespace vsgrasp::drivers {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  virtual void Write(const std::uint8_t* data, std::size_t size) = 0;
  virtual std::size_t Read(std::uint8_t* data, std::size_t size,
                           std::chrono::milliseconds timeout) = 0;
};

class SerialTransport : public ByteTransport {
 public:
  explicit SerialTransport(SerialPort* port) : port_(port) {}
  void Write(const std::uint8_t* data, std::size_t size) override { port_->Write(data, size); }
  std::size_t Read(std::uint8_t* data, std::size_t size,
                   std::chrono::milliseconds timeout) override {
    return port_->Read(data, size, timeout);
  }

 private:
  SerialPort* port_;
};

}  // namespace vsgrasp::drivers
