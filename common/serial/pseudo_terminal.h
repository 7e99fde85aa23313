#pragma once

// A pseudo-terminal pair: a serial line inside one machine, for the tests and the
// simulator's hardware-in-the-loop mode (the simulator holds the master and plays a
// USB-CAN adapter; the driver opens slave_path() as if it were /dev/ttyACM0).
//
// Contract: Open() creates the pair (posix_openpt, grantpt, unlockpt, ptsname),
// puts both ends in raw mode (no echo, no CR/LF translation: bytes pass unchanged)
// and keeps the slave open too, so the master never sees a hang-up while the
// driver reopens the slave. Errors are SerialError naming the failing call.
//
// Ownership: the PseudoTerminal owns both ends (as SerialPorts) and closes them in
// its destructor; it is move-only. Opening slave_path() again gives an independent
// descriptor that its opener owns.

#include <string>
#include <utility>

#include "common/serial/serial_port.h"

namespace vsgrasp {

class PseudoTerminal {
 public:
  static PseudoTerminal Open();

  /// The master end: what is written here is read from the slave, and back.
  SerialPort& master() { return master_; }
  /// The slave end as this object holds it open.
  SerialPort& slave() { return slave_; }
  /// The slave's device path (/dev/pts/N), to open like any serial device.
  const std::string& slave_path() const { return slave_path_; }

 private:
  PseudoTerminal(SerialPort master, SerialPort slave, std::string slave_path)
      : master_(std::move(master)), slave_(std::move(slave)), slave_path_(std::move(slave_path)) {}
  SerialPort master_;
  SerialPort slave_;
  std::string slave_path_;
};

}  // namespace vsgrasp
