// vsgrasp-sim: the simulated robot on the vsgrasp LCM protocol (lcmtypes/README.md).
// This file parses the command line; SimProcess (sim_process.h) runs the loop, and
// simulator/README.md documents the tick order and the --sync handshake.
//
//   vsgrasp-sim [--scenario FILE] [--seed N] [--realtime | --fast] [--duration S]
//               [--sync NAME...] [--sync-timeout S] [--sync-startup-timeout S] [--view]
//               [--frame-log FILE] [--rt-priority P] [--clock-every MS]
//               [--hil-arm PATH] [--hil-base PATH]
//
// Exit codes: 0 done, 2 bad arguments or scenario (or --view without a display),
// 3 an internal error, 4 a --sync process stopped acknowledging.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/io/settings.h"
#include "common/runtime/realtime.h"
#include "common/runtime/runtime.h"
#include "simulator/scenario.h"
#include "simulator/sim_process.h"
#include "simulator/sim_settings.h"
#include "simulator/viewer.h"

namespace vsgrasp::sim {
namespace {

using cli::CliError;

// --realtime's default scheduling (simulator/README.md, "Real-time scheduling"):
// SCHED_FIFO below the controller (50) and the latency harness (45), above
// perception (30). The simulator stands for the robot's hardware: its 1 kHz
// loop applies commands and steps the world, and it is the camera, whose frame
// must be out when it is due. llvmpipe splits each frame between its rasterizer
// threads, so a frame waits for the last of them: at normal priority any other
// runnable task on either core delayed it (tools/latency/README.md).
constexpr int kDefaultRtPriority = 40;

struct Options {
  std::string scenario;
  SimOptions sim;
  SimSettings settings;  // the file's (--config), then the flags'
  bool print_config = false;
  std::string write_config;  // "": none
  int rt_priority = -1;  // -1: the default (kDefaultRtPriority in --realtime); 0: normal priority
};

// Raises every thread of this process that runs at normal priority to
// SCHED_FIFO `priority`: the loop, LCM's receive thread and llvmpipe's
// rasterizer threads, which exist once the renderer has drawn its warm-up frame
// (so the scene's compilation and the shaders' never ran at real-time priority).
// Threads that lowered themselves (Mesa's shader-cache queue runs SCHED_BATCH)
// are left as they are; threads created later inherit the creator's policy.
// Memory is locked as it is touched (MCL_ONFAULT: the 100 MB of libLLVM and
// Mesa the process maps but never reads stay unloaded). Refusals are one-line
// warnings: the run goes on at normal priority.
void TryRealtime(int priority) {
  runtime::RealtimeRequest request;
  request.priority = priority;
  request.threads = runtime::ThreadScope::kProcess;
  request.memory = runtime::MemoryLock::kOnFault;
  const runtime::RealtimeStatus status = runtime::EnterRealtimeOrWarn(request, "vsgrasp-sim");
  if (status.sched_errno == 0) {
    std::fprintf(stderr, "vsgrasp-sim: SCHED_FIFO %d for %d threads (--rt-priority)\n", priority,
                 status.threads_raised);
  }
}

double PositiveSeconds(const std::string& text, const std::string& what) {
  const double v = cli::ParseFiniteDouble(text, what);
  if (v <= 0) throw CliError(what + " must be > 0 seconds");
  return v;
}

Options ParseOptions(int argc, char** argv) {
  Options o;
  std::string config;
  std::optional<double> sync_timeout_s, sync_startup_timeout_s;
  std::optional<int> clock_every_ms;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--config") {
      config = args.Value();
    } else if (a == "--print-config") {
      o.print_config = true;
    } else if (a == "--write-config") {
      o.write_config = args.Value();
    } else if (a == "--scenario") {
      o.scenario = args.Value();
    } else if (a == "--seed") {
      const double seed = cli::ParseFiniteDouble(args.Value(), "--seed");
      if (seed < 0 || seed != std::floor(seed) || seed > 9.0e15)
        throw CliError("--seed must be a whole number >= 0");
      o.sim.seed = static_cast<uint64_t>(seed);
    } else if (a == "--fast") {
      o.sim.fast = true;
    } else if (a == "--realtime") {
      o.sim.fast = false;
    } else if (a == "--duration") {
      o.sim.duration_s = PositiveSeconds(args.Value(), "--duration");
    } else if (a == "--sync-timeout") {
      sync_timeout_s = PositiveSeconds(args.Value(), "--sync-timeout");
    } else if (a == "--sync-startup-timeout") {
      sync_startup_timeout_s = PositiveSeconds(args.Value(), "--sync-startup-timeout");
    } else if (a == "--sync") {
      while (args.HasValue()) o.sim.sync.push_back(args.Value());
      if (o.sim.sync.empty()) throw CliError("--sync needs at least one process name");
    } else if (a == "--clock-every") {
      const double ms = cli::ParseFiniteDouble(args.Value(), "--clock-every");
      if (ms < 0 || ms > 1000 || ms != std::floor(ms)) {
        throw CliError("--clock-every must be a whole number of ms in [0, 1000] (0: every tick)");
      }
      clock_every_ms = static_cast<int>(ms);
    } else if (a == "--frame-log") {
      o.sim.frame_log = args.Value();
    } else if (a == "--hil-arm") {
      o.sim.hil_arm = args.Value();
    } else if (a == "--hil-base") {
      o.sim.hil_base = args.Value();
    } else if (a == "--rt-priority") {
      o.rt_priority = cli::ParseRtPriority(args.Value());
    } else if (a == "--view") {
      o.sim.view = true;
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: vsgrasp-sim [--scenario FILE] [--seed N] [--realtime | --fast] [--duration S]\n"
          "                   [--sync NAME...] [--sync-timeout S] [--sync-startup-timeout S] "
          "[--view]\n"
          "                   [--frame-log FILE] [--rt-priority P] [--clock-every MS]\n"
          "                   [--hil-arm PATH] [--hil-base PATH]\n"
          "                   [--config NAME|FILE] [--print-config] [--write-config FILE]\n"
          "  --config NAME|FILE      tuning settings (YAML or JSON) over the defaults; NAME is a\n"
          "                          file of config/simulator/ (default); the flags below override "
          "it\n"
          "  --print-config          print the effective settings as YAML and exit\n"
          "  --write-config FILE     write them to FILE before starting\n"
          "  --fast --sync NAME...   wait for SIM_CLOCK_ACK from each NAME every tick\n"
          "  --sync-startup-timeout  seconds to wait for the first ack of each (default 60)\n"
          "  --sync-timeout          seconds per tick after that (default 10)\n"
          "  --clock-every MS        --fast: SIM_CLOCK (and the --sync wait) only on multiples of "
          "MS ms,\n"
          "                          ticks that publish state or a frame, and the tick after each\n"
          "                          ground truth (default 0: every tick; README, \"Sparse "
          "SIM_CLOCK\")\n"
          "  --view                  a window (needs DISPLAY)\n"
          "  --frame-log FILE        CSV: each published frame's render and publish wall times\n"
          "  --rt-priority P         --realtime: SCHED_FIFO P for every thread (default 40; 0: "
          "normal priority)\n"
          "  --hil-arm PATH          hardware in the loop: the arm's M5 modules and gripper behind "
          "an SLCAN\n"
          "                          adapter on a pseudo-terminal, PATH a symlink to it, for\n"
          "                          vsgrasp-arm-driver --can slcan:PATH (no ARM_/GRIPPER_ "
          "COMMAND/STATUS here)\n"
          "  --hil-base PATH         the base as an ARCOS robot on a pseudo-terminal, for\n"
          "                          vsgrasp-base-driver --port PATH (no BASE_COMMAND/STATUS "
          "here)\n"
          "see simulator/README.md\n");
      std::exit(0);
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  // The file over the defaults, then the flags over the file.
  if (!config.empty()) {
    try {
      settings::ReadFile(settings::SettingsPath(config, "simulator"), SimSettingsTable(),
                         &o.settings);
    } catch (const settings::SettingsError& e) {
      throw CliError(e.what());
    }
  }
  if (sync_timeout_s) o.settings.sync_timeout_s = *sync_timeout_s;
  if (sync_startup_timeout_s) o.settings.sync_startup_timeout_s = *sync_startup_timeout_s;
  if (clock_every_ms) o.settings.clock_every_ms = *clock_every_ms;
  o.sim.sync_timeout_s = o.settings.sync_timeout_s;
  o.sim.sync_startup_timeout_s = o.settings.sync_startup_timeout_s;
  o.sim.late_frame_margin_s = o.settings.late_frame_margin_s;
  o.sim.clock_every_ticks = o.settings.clock_every_ms;
  if (!o.sim.sync.empty() && !o.sim.fast)
    throw CliError("--sync needs --fast (real time is paced by the wall clock)");
  if ((!o.sim.hil_arm.empty() || !o.sim.hil_base.empty()) && o.sim.fast)
    throw CliError("--hil-arm / --hil-base need --realtime (the drivers run on the wall clock)");
  if (!o.sim.hil_arm.empty() && o.sim.hil_arm == o.sim.hil_base)
    throw CliError("--hil-arm and --hil-base must be different paths");
  if (o.sim.clock_every_ticks > 0 && !o.sim.fast)
    throw CliError("--clock-every needs --fast (there is no SIM_CLOCK in real time)");
  // --fast runs flat out: at SCHED_FIFO it would take a core from everything else.
  if (o.sim.fast && o.rt_priority > 0)
    throw CliError("--rt-priority needs --realtime (--fast never sleeps)");
  if (o.rt_priority < 0) o.rt_priority = o.sim.fast ? 0 : kDefaultRtPriority;
  // At SCHED_FIFO the loop must sleep most of the time (SimSettings); at normal
  // priority there is nothing to fall back from.
  if (o.rt_priority > 0) o.sim.rt_overload_busy_fraction = o.settings.rt_overload_busy_fraction;
  if (o.sim.view && !Viewer::DisplayAvailable()) {
    throw CliError(
        "--view needs a display, and DISPLAY is not set (run without --view for headless "
        "rendering, "
        "or under xvfb-run)");
  }
  return o;
}

int Run(int argc, char** argv) {
  const Options opt = ParseOptions(argc, argv);
  if (opt.print_config) {
    std::fputs(SimSettingsYaml(opt.settings).c_str(), stdout);
    return 0;
  }
  if (!opt.write_config.empty()) {
    std::ofstream out(opt.write_config);
    out << SimSettingsYaml(opt.settings);
    if (!out.flush()) throw CliError("--write-config: cannot write " + opt.write_config);
  }
  const nlohmann::json scenario =
      opt.scenario.empty() ? nlohmann::json() : ReadScenarioJson(opt.scenario);
  runtime::InstallStopHandlers();
  const std::string url = runtime::LcmUrl();
  const std::vector<int> inherited_sockets =
      runtime::UdpmReceiveSockets(url);  // a parent's, not ours
  std::unique_ptr<lcm::LCM> lcm = runtime::OpenLcm();
  SimProcess process(opt.sim, scenario, lcm.get());
  // The simulator reads only its few small commands; without this filter the kernel
  // also hands it every message on the bus, its own images and clock ticks
  // included (runtime.h). Its inputs are at most 0.2 KB, so 4 datagrams (about
  // 260 KB) leave room and keep out every image.
  if (url.rfind("udpm://", 0) == 0) {
    const std::string why =
        runtime::FilterUdpmReceive(url, process.subscribed_channels(), 4, inherited_sockets);
    if (!why.empty())
      std::fprintf(stderr, "vsgrasp-sim: receiving every message on the bus: %s\n", why.c_str());
  }
  if (opt.rt_priority > 0)
    TryRealtime(opt.rt_priority);  // after the warm-up frame (SimProcess's constructor)
  const SimSummary summary = process.Run();
  std::fprintf(stderr, "vsgrasp-sim: final state digest %016llx\n",
               static_cast<unsigned long long>(summary.digest));
  if (!opt.sim.fast) {
    std::fprintf(stderr,
                 "vsgrasp-sim: %lld frames published, %lld late (> %.1f ms after their slot), %lld "
                 "skipped\n",
                 static_cast<long long>(summary.frames_published),
                 static_cast<long long>(summary.late_frames), opt.sim.late_frame_margin_s * 1e3,
                 static_cast<long long>(summary.frames_skipped));
  }
  if (opt.sim.duration_s > 0) std::printf("%s\n", summary.ToJson().dump().c_str());
  return summary.exit_code;
}

}  // namespace
}  // namespace vsgrasp::sim

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-sim", vsgrasp::sim::Run, argc, argv);
}
