#pragma once

// A serial device (a tty or one end of a pseudo-terminal) in raw mode, for the
// drivers' byte protocols: SLCAN (common/can/slcan_bus.h) and the base's ARCOS.
//
// Contract:
//  - Open() puts the line in raw mode (cfmakeraw: no echo, no line editing, no
//    CR/LF translation, 8 data bits), sets the baud rate both ways, ignores the
//    modem lines (CLOCAL) and opens with O_NOCTTY | O_CLOEXEC, so a device never
//    becomes the process's controlling terminal nor leaks into a child.
//  - The descriptor is non-blocking; Read waits with poll() instead, so a timeout
//    is exact and a read never hangs on a silent device.
//  - Errors are SerialError (a std::runtime_error whose message names the path,
//    the operation and strerror(errno)); an unsupported baud rate, which is a
//    user's input, is std::invalid_argument naming the rate and the supported ones.
//
// Ownership: a SerialPort owns its descriptor and closes it in the destructor. It
// is move-only; a moved-from port holds no descriptor (fd() == -1).
//
// Hand-written on termios and poll. bookworm has libserial-dev (1.0), but its read
// timeout is an exception (LibSerial::ReadTimeout), which a 100 Hz loop must not pay
// for every quiet cycle, and it cannot adopt a pseudo-terminal's master descriptor;
// what is needed here is about a hundred lines of termios.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

namespace vsgrasp {

class SerialError : public std::runtime_error {
 public:
  SerialError(const std::string& message, int error_number)
      : std::runtime_error(message), error_number_(error_number) {}
  /// The errno that caused it (0 when it was no system call's error, e.g. a hang-up).
  int error_number() const { return error_number_; }

 private:
  int error_number_;
};

class SerialPort {
 public:
  /// Opens `path` at `baud` (bit/s, e.g. 115200). Throws std::invalid_argument for a
  /// rate termios has no constant for, SerialError when the device cannot be opened
  /// or configured (the message names `path`).
  static SerialPort Open(const std::string& path, int baud);

  /// Takes ownership of an open descriptor (e.g. a pseudo-terminal's master) and
  /// makes it non-blocking; `name` is used in error messages. The line settings are
  /// left as they are.
  static SerialPort Adopt(int fd, const std::string& name);

  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  /// The descriptor, for poll() by a caller; -1 when closed. Still owned by this.
  int fd() const { return fd_; }
  /// The path (or name) it was opened with.
  const std::string& path() const { return path_; }

  /// Reads up to `size` bytes, waiting at most `timeout` for the first one. Returns
  /// the number read, 0 on timeout. Throws SerialError on an error or when the other
  /// side hung up (a pty whose other end closed, a USB adapter unplugged).
  size_t Read(uint8_t* data, size_t size, std::chrono::milliseconds timeout);

  /// Writes all `size` bytes, retrying on EINTR and waiting (poll, at most 1 s per
  /// stall) when the device's buffer is full. Throws SerialError on an error or stall.
  void Write(const uint8_t* data, size_t size);

  /// Closes now (the destructor does it otherwise). Idempotent.
  void Close();

 private:
  SerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::string path_;
};

/// The termios speed constant for `baud`, or false when there is none.
bool SerialBaudSupported(int baud);

}  // namespace vsgrasp
