#pragma once

// A CanBus from a spec string, so a driver's settings file or command line names its
// transport in one value:
//
//   socketcan:IFACE              SocketCanBus on interface IFACE ("socketcan:can0")
//   slcan:PATH[@BITRATE]         SlcanBus on the serial device PATH at the CAN bit
//                                rate BITRATE in bit/s (default 1000000), e.g.
//                                "slcan:/dev/ttyACM0@500000"
//
// A spec that does not parse is std::invalid_argument whose message quotes the spec
// and says what is expected; a bus that will not open throws as its Open does.

#include <memory>
#include <string>

#include "common/can/can_bus.h"

namespace vsgrasp {

struct CanBusSpec {
  enum class Kind { kSocketCan, kSlcan };
  Kind kind = Kind::kSocketCan;
  std::string device;         // the interface name or the serial device's path
  int bitrate_bps = 1000000;  // slcan only
};

/// Parses a spec without opening anything. Throws std::invalid_argument.
CanBusSpec ParseCanBusSpec(const std::string& spec);

/// Parses `spec` and opens the bus it names.
std::unique_ptr<CanBus> OpenCanBus(const std::string& spec);

}  // namespace vsgrasp
