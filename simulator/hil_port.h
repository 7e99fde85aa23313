#pragma once

// One hardware-in-the-loop serial line of vsgrasp-sim (--hil-arm PATH, --hil-base
// PATH; simulator/README.md, "Hardware in the loop"): a pseudo-terminal
// (common/serial PseudoTerminal) whose slave device a driver opens through the
// symlink PATH, as it would open /dev/ttyACM0.
//
// Contract:
//  - Open makes PATH a symlink to the slave device. PATH must not exist, or be a
//    stale symlink (one whose target is gone: left by a simulator that was
//    killed), which is replaced. Anything else (a file, a device, a live symlink:
//    maybe another simulator's) is refused with HilPortError naming PATH, so
//    nothing of the user's is ever overwritten.
//  - The destructor removes PATH if it is still the symlink this object made.
//  - ReadAvailable and WriteOrDrop never block: the simulator's tick must not wait
//    for a driver. Bytes that do not fit the line's buffer (no driver reading) are
//    dropped and counted, as a real device's output is lost when nobody listens.
//
// Ownership: owns the pseudo-terminal (both ends) and the symlink.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "common/serial/pseudo_terminal.h"

namespace vsgrasp::sim {

class HilPortError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class HilPort {
 public:
  /// `what` names the line in messages ("--hil-arm").
  HilPort(const std::string& link_path, const std::string& what);
  ~HilPort();
  HilPort(const HilPort&) = delete;
  HilPort& operator=(const HilPort&) = delete;

  /// Reads what the driver sent (at most `size` bytes; 0 when nothing waits).
  size_t ReadAvailable(uint8_t* data, size_t size);
  /// Writes `bytes` as far as the line takes them; the rest is dropped (counted).
  void WriteOrDrop(const std::string& bytes);

  const std::string& link_path() const { return link_path_; }
  const std::string& slave_path() const { return pty_.slave_path(); }
  int64_t dropped_bytes() const { return dropped_bytes_; }

 private:
  std::string link_path_, what_;
  PseudoTerminal pty_;
  int64_t dropped_bytes_ = 0;
};

}  // namespace vsgrasp::sim
