#include "common/can/open_can_bus.h"

#include <stdexcept>

#include "common/can/slcan_bus.h"
#include "common/can/slcan_codec.h"
#include "common/can/socketcan_bus.h"

namespace vsgrasp {
namespace {

[[noreturn]] void Bad(const std::string& spec, const std::string& why) {
  throw std::invalid_argument("CAN bus \"" + spec + "\": " + why +
                              " (expected socketcan:IFACE or slcan:PATH[@BITRATE])");
}

}  // namespace

CanBusSpec ParseCanBusSpec(const std::string& spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) Bad(spec, "no transport before ':'");
  const std::string scheme = spec.substr(0, colon);
  std::string rest = spec.substr(colon + 1);
  CanBusSpec out;
  if (scheme == "socketcan") {
    out.kind = CanBusSpec::Kind::kSocketCan;
    if (rest.empty()) Bad(spec, "no interface name");
    if (rest.find_first_of("/@ ") != std::string::npos) Bad(spec, "not an interface name");
    out.device = rest;
    return out;
  }
  if (scheme != "slcan") Bad(spec, "unknown transport \"" + scheme + "\"");
  out.kind = CanBusSpec::Kind::kSlcan;
  const size_t at = rest.rfind('@');
  if (at != std::string::npos) {
    const std::string rate = rest.substr(at + 1);
    rest = rest.substr(0, at);
    if (rate.empty() || rate.size() > 8 ||
        rate.find_first_not_of("0123456789") != std::string::npos) {
      Bad(spec, "bit rate \"" + rate + "\" is not a whole number of bit/s");
    }
    out.bitrate_bps = std::stoi(rate);
    if (SlcanBitrateCode(out.bitrate_bps) == 0) {
      Bad(spec, "SLCAN has no code for the bit rate " + rate +
                    " (10000 20000 50000 100000 125000 250000 500000 800000 1000000)");
    }
  }
  if (rest.empty()) Bad(spec, "no serial device path");
  out.device = rest;
  return out;
}

std::unique_ptr<CanBus> OpenCanBus(const std::string& spec) {
  const CanBusSpec parsed = ParseCanBusSpec(spec);
  if (parsed.kind == CanBusSpec::Kind::kSocketCan) return SocketCanBus::Open(parsed.device);
  SlcanOptions options;
  options.bitrate_bps = parsed.bitrate_bps;
  return SlcanBus::Open(parsed.device, options);
}

}  // namespace vsgrasp
