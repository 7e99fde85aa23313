// vsgrasp-arm-driver: the PowerCube arm and PG70 gripper on an M5 CAN bus, on the
// LCM protocol (drivers/arm/arm_driver_process.h; docs/hardware.md, "The arm
// driver").
//
//   vsgrasp-arm-driver --can SPEC [--modules FILE] [--rate HZ] [--duration S] [--rt-priority P]
//   vsgrasp-arm-driver --can SPEC --probe
//   vsgrasp-arm-driver [--modules FILE] --print-config
//
// Exit: 0 stopped; 1 a configured module did not answer at start-up (the message
// names it), or --probe found none; 2 bad arguments, settings or bus spec; 3 the
// bus or LCM failed.

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "common/can/open_can_bus.h"
#include "common/io/cli.h"
#include "common/io/settings.h"
#include "common/runtime/realtime.h"
#include "common/runtime/runtime.h"
#include "drivers/arm/arm_driver_process.h"
#include "drivers/arm/bus_io.h"

namespace {

using namespace vsgrasp;

// SCHED_FIFO 48: below the controller (50) and its sender (49), so a command
// is out before its driver takes it; above the latency harness (45), the
// simulator (40) and perception (30) (common/runtime/realtime.h).
constexpr int kDefaultRtPriority = 48;

constexpr char kUsage[] =
    "usage: vsgrasp-arm-driver --can SPEC [--modules FILE] [--rate HZ] [--duration S]\n"
    "                          [--rt-priority P]\n"
    "       vsgrasp-arm-driver --can SPEC --probe\n"
    "       vsgrasp-arm-driver [--modules FILE] --print-config\n"
    "  --can SPEC      slcan:/dev/ttyACM0[@BITRATE] or socketcan:can0\n"
    "  --modules NAME|FILE  the modules on the bus (YAML; a NAME is\n"
    "                  config/arm_driver/NAME.yaml; default: the built-in settings,\n"
    "                  which config/arm_driver/default.yaml lists)\n"
    "  --probe         ask ids 1..31 for DEF_VERSION; one JSON line per module found\n"
    "  --rate HZ       cycle rate (default 100)\n"
    "  --rt-priority P  SCHED_FIFO P with memory locked (default 48; 0: normal scheduling)\n"
    "  --print-config  print the effective settings as YAML and exit\n";

int Main(int argc, char** argv) {
  arm_driver::ArmDriverProcessOptions opt;
  std::string can_spec, modules_file;
  bool probe = false, print_config = false;
  int rt_priority = kDefaultRtPriority;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--can") {
      can_spec = args.Value();
    } else if (a == "--modules") {
      modules_file = args.Value();
    } else if (a == "--probe") {
      probe = true;
    } else if (a == "--rate") {
      opt.rate_hz = cli::ParseFiniteDouble(args.Value(), a);
      if (opt.rate_hz < 10 || opt.rate_hz > 1000) throw cli::CliError("--rate: expected 10..1000");
    } else if (a == "--rt-priority") {
      rt_priority = cli::ParseRtPriority(args.Value());
    } else if (a == "--duration") {
      opt.duration_s = cli::ParseFiniteDouble(args.Value(), a);
    } else if (a == "--print-config") {
      print_config = true;
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else {
      throw cli::CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  try {
    // A NAME is config/arm_driver/NAME.yaml of the data folder (settings.h).
    if (!modules_file.empty()) {
      opt.settings =
          arm_driver::LoadArmDriverSettings(settings::SettingsPath(modules_file, "arm_driver"));
    }
  } catch (const settings::SettingsError& e) {
    throw cli::CliError(e.what());
  }
  if (print_config) {
    std::fputs(arm_driver::ArmDriverSettingsYaml(opt.settings).c_str(), stdout);
    return 0;
  }
  if (can_spec.empty()) throw cli::CliError("--can SPEC is needed (see --help)");
  // An slcan spec without a bit rate gets the settings' one.
  if (can_spec.rfind("slcan:", 0) == 0 && can_spec.find('@') == std::string::npos)
    can_spec += "@" + std::to_string(opt.settings.bitrate_bps);
  try {
    const CanBusSpec spec = ParseCanBusSpec(can_spec);
    if (spec.kind == CanBusSpec::Kind::kSlcan) opt.settings.bitrate_bps = spec.bitrate_bps;
  } catch (const std::invalid_argument& e) {
    throw cli::CliError(e.what());
  }
  std::unique_ptr<CanBus> bus;
  try {
    bus = OpenCanBus(can_spec);
  } catch (const std::invalid_argument& e) {
    throw cli::CliError(e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vsgrasp-arm-driver: error: %s\n", e.what());
    return 3;
  }
  if (probe) {
    const auto found = arm_driver::ProbeModules(bus.get(), 0.2);
    for (const auto& m : found) std::printf("{\"id\":%d,\"version\":%u}\n", m.id, m.version);
    if (found.empty())
      std::fprintf(stderr, "vsgrasp-arm-driver: no module answered on %s\n",
                   bus->Describe().c_str());
    return found.empty() ? 1 : 0;
  }
  runtime::InstallStopHandlers();
  // Before LCM: its receive thread inherits the policy. The bus cycle and the
  // modules' watchdog refresh must not wait for perception or the simulator.
  runtime::EnterRealtimeOrWarn({rt_priority, runtime::ThreadScope::kCallingThread},
                               "vsgrasp-arm-driver");
  auto lcm = runtime::OpenLcm();
  arm_driver::ArmDriverProcess process(opt, lcm.get(), bus.get());
  const arm_driver::ArmDriverRunSummary s = process.Run();
  if (s.exit_code != 0) std::fprintf(stderr, "vsgrasp-arm-driver: error: %s\n", s.message.c_str());
  return s.exit_code;
}

}  // namespace

int main(int argc, char** argv) { return cli::RunCli("vsgrasp-arm-driver", Main, argc, argv); }
