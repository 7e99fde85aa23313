// vsgrasp-base-driver: the tracked base (Grandar AS-RF, ARCOS as assumed;
// docs/hardware.md §4) on the LCM protocol. Parses flags, opens the serial
// port and runs BaseDriverProcess (base_driver_process.h).
//
// Exit codes: 0 stopped by a signal (or --probe connected), 1 the port or the
// base failed (--probe: nothing answered), 2 bad command line or settings.

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/arcos/arcos_protocol.h"
#include "common/io/cli.h"
#include "common/io/settings.h"
#include "common/runtime/realtime.h"
#include "common/runtime/runtime.h"
#include "common/serial/serial_port.h"
#include "drivers/base/base_driver_process.h"
#include "drivers/base/base_driver_settings.h"
#include "drivers/base/byte_transport.h"

namespace {

using vsgrasp::cli::CliError;
namespace drivers = vsgrasp::drivers;
namespace settings = vsgrasp::settings;

// The Pioneer's ARCOS talks at 9600 bit/s after power-up (its HostBaud
// default; ARIA and p2os connect at 9600 unless told otherwise); 19200, 38400,
// 57600 and 115200 are configured in the robot's FLASH. The AS-RF's rate is
// [assumed]. 9600 carries the load: 9 bytes of VEL2 at 50 Hz is 450 B/s of
// the 960 B/s one way, a SIP with 16 sonars every 100 ms 780 B/s the other.
constexpr int kDefaultBaud = 9600;

// SCHED_FIFO 48: below the controller (50) and its sender (49), so a command
// is out before its driver takes it; above the latency harness (45), the
// simulator (40) and perception (30) (common/runtime/realtime.h).
constexpr int kDefaultRtPriority = 48;

struct Options {
  std::string port;
  int baud = kDefaultBaud;
  int rt_priority = kDefaultRtPriority;
  bool probe = false;
  bool print_config = false;
  std::string write_config;
  drivers::BaseDriverProcessOptions process;
};

Options ParseOptions(int argc, char** argv) {
  Options o;
  std::string config;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--port") {
      o.port = args.Value();
    } else if (a == "--baud") {
      const std::string text = args.Value();
      const double baud = vsgrasp::cli::ParseFiniteDouble(text, a);
      if (baud < 1 || baud > 4e6 || baud != static_cast<int>(baud) ||
          !vsgrasp::SerialBaudSupported(static_cast<int>(baud)))
        throw CliError("--baud: " + text + " is not a rate the serial line takes");
      o.baud = static_cast<int>(baud);
    } else if (a == "--rate") {
      o.process.rate_hz = vsgrasp::cli::ParseFiniteDouble(args.Value(), a);
      if (o.process.rate_hz < 1 || o.process.rate_hz > 1000)
        throw CliError("--rate must be in [1, 1000] Hz");
    } else if (a == "--rt-priority") {
      o.rt_priority = vsgrasp::cli::ParseRtPriority(args.Value());
    } else if (a == "--probe") {
      o.probe = true;
    } else if (a == "--config") {
      config = args.Value();
    } else if (a == "--print-config") {
      o.print_config = true;
    } else if (a == "--write-config") {
      o.write_config = args.Value();
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: vsgrasp-base-driver --port PATH [--baud N] [--rate HZ] [--rt-priority P] "
          "[--probe]\n"
          "                           [--config NAME|FILE] [--print-config] [--write-config "
          "FILE]\n"
          "  --port PATH           the base's serial device (/dev/ttyUSB0)\n"
          "  --baud N              bit/s (default 9600, ARCOS's power-up rate)\n"
          "  --rate HZ             the cycle: commands to the base and BASE_STATUS (default 50)\n"
          "  --rt-priority P       SCHED_FIFO P with memory locked (default 48; 0: normal)\n"
          "  --probe               connect, print the base's identity as one JSON line, exit\n"
          "                        (0 connected, 1 nothing answered)\n"
          "  --config NAME|FILE    settings (YAML or JSON) over the defaults; NAME is a file of\n"
          "                        config/base_driver/ (default)\n"
          "  --print-config        print the effective settings as YAML and exit\n"
          "  --write-config FILE   write them to FILE before starting\n"
          "see docs/hardware.md §4\n");
      std::exit(0);
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if (!config.empty()) {
    try {
      settings::ReadFile(settings::SettingsPath(config, "base_driver"),
                         drivers::BaseDriverSettingsTable(), &o.process.settings);
      drivers::ValidateBaseDriverSettings(o.process.settings);
      vsgrasp::arcos::ValidateArcosGeometry(o.process.settings.geometry);
    } catch (const settings::SettingsError& e) {
      throw CliError(e.what());
    }
  }
  if (o.port.empty() && !o.print_config) throw CliError("--port PATH is needed (see --help)");
  o.process.port_name = o.port;
  return o;
}

int Run(int argc, char** argv) {
  const Options o = ParseOptions(argc, argv);
  if (o.print_config) {
    std::fputs(drivers::BaseDriverSettingsYaml(o.process.settings).c_str(), stdout);
    return 0;
  }
  if (!o.write_config.empty()) {
    std::ofstream out(o.write_config);
    out << drivers::BaseDriverSettingsYaml(o.process.settings);
    if (!out.flush()) throw CliError("--write-config: cannot write " + o.write_config);
  }
  std::optional<vsgrasp::SerialPort> port;
  try {
    port.emplace(vsgrasp::SerialPort::Open(o.port, o.baud));
  } catch (const vsgrasp::SerialError& e) {
    std::fprintf(stderr, "vsgrasp-base-driver: error: %s\n", e.what());
    return 1;
  }
  drivers::SerialTransport transport(&*port);
  vsgrasp::arcos::ArcosProtocol protocol(o.process.settings.geometry, o.process.settings.connect);
  if (o.probe) {
    try {
      const drivers::ProbeResult r =
          drivers::ProbeBase(&transport, &protocol, [] { return vsgrasp::runtime::WallUtime(); });
      std::printf("%s\n", drivers::ProbeJson(r, o.port).c_str());
      if (!r.connected) {
        std::fprintf(stderr, "vsgrasp-base-driver: no base answered on %s at %d bit/s: %s\n",
                     o.port.c_str(), o.baud, r.detail.c_str());
      }
      return r.connected ? 0 : 1;
    } catch (const vsgrasp::SerialError& e) {
      std::fprintf(stderr, "vsgrasp-base-driver: error: %s\n", e.what());
      return 1;
    }
  }
  vsgrasp::runtime::InstallStopHandlers();
  // Before LCM: its receive thread inherits the policy.
  vsgrasp::runtime::EnterRealtimeOrWarn(
      {o.rt_priority, vsgrasp::runtime::ThreadScope::kCallingThread}, "vsgrasp-base-driver");
  const std::string url = vsgrasp::runtime::LcmUrl();
  const std::vector<int> inherited = vsgrasp::runtime::UdpmReceiveSockets(url);  // a parent's
  std::unique_ptr<lcm::LCM> lcm = vsgrasp::runtime::OpenLcm();
  drivers::BaseDriverProcess process(o.process, lcm.get(), &transport, &protocol);
  if (url.rfind("udpm://", 0) == 0) {
    // Its inputs are one datagram each: no image is ever copied into it.
    vsgrasp::runtime::FilterUdpmReceive(url, drivers::BaseDriverProcess::SubscribedChannels(), 1,
                                        inherited);
  }
  return process.Run().exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-base-driver", Run, argc, argv);
}
