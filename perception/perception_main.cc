// vsgrasp-perception: finds marks in every camera frame it processes and
// publishes them on MARK_DETECTIONS. This file parses the command line into
// PerceptionProcessOptions; PerceptionProcess (perception_process.h) runs the
// loop and documents it.
//
//   vsgrasp-perception [--config NAME|FILE] [--print-config] [--write-config FILE]
//                      [--camera FILE] [--registry FILE] [--sim-clock] [--no-cache]
//                      [--rt-priority P]
//
// The detector's tuning knobs come from a settings file (YAML or JSON, read
// over the built-in defaults; perception_settings.h): --config FILE, or a name
// of config/perception/ ("default"). --print-config prints the effective
// settings and exits; --write-config FILE keeps them (a run folder's record).
//
// Real-time scheduling: on the wall clock SCHED_FIFO 30 for every thread with
// its memory locked, the lowest of the pipeline's real-time processes
// (controller 50, latency harness 45, simulator 40, which stands for the
// robot's hardware): a frame is 1-5 ms of work every 33 ms, which at normal
// priority waited for whatever else ran (tools/latency/README.md, "Real-time
// scheduling"). On SIM_CLOCK the pace is the simulator's --fast, flat out:
// normal scheduling, and --rt-priority above 0 is refused.

#include <cstdio>
#include <fstream>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/cli.h"
#include "common/io/settings.h"
#include "common/mark/registry.h"
#include "common/runtime/runtime.h"
#include "perception/perception_process.h"
#include "perception/perception_settings.h"

namespace vsgrasp {
namespace {

constexpr char kUsage[] =
    "usage: vsgrasp-perception [--config NAME|FILE] [--print-config] [--write-config FILE]\n"
    "                          [--camera FILE] [--registry FILE] [--sim-clock] [--no-cache]\n"
    "                          [--rt-priority P]\n"
    "  --config NAME|FILE  the detector's settings (YAML or JSON) over the built-in\n"
    "                   defaults; NAME is a file of config/perception/ (default)\n"
    "  --print-config   print the effective settings as YAML and exit\n"
    "  --write-config FILE  write them to FILE before starting\n"
    "  --camera FILE    intrinsics until CAMERA_INFO arrives (OpenCV YAML)\n"
    "  --registry FILE  AprilTag id -> payload registry, for tag36h11 marks\n"
    "  --sim-clock      run on the simulator's SIM_CLOCK and acknowledge its ticks\n"
    "  --no-cache       decode every frame's codes afresh\n"
    "  --rt-priority P  SCHED_FIFO P for every thread, memory locked, on the wall clock\n"
    "                   (default 30; 0: normal scheduling)\n";

constexpr int kDefaultRtPriority = 30;

int Run(int argc, char** argv) {
  PerceptionProcessOptions opt;
  int rt_priority = -1;  // -1: the default
  std::string config, write_config;
  bool print_config = false, no_cache = false;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--config") {
      config = args.Value();
    } else if (a == "--print-config") {
      print_config = true;
    } else if (a == "--write-config") {
      write_config = args.Value();
    } else if (a == "--camera") {
      try {
        opt.camera = LoadCameraFile(args.Value());
      } catch (const std::runtime_error& e) {
        throw cli::CliError(e.what());
      }
    } else if (a == "--registry") {
      opt.registry = TagRegistry::Load(args.Value());
    } else if (a == "--sim-clock") {
      opt.sim_clock = true;
    } else if (a == "--no-cache") {
      no_cache = true;
    } else if (a == "--rt-priority") {
      rt_priority = cli::ParseRtPriority(args.Value());
    } else {
      throw cli::CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if (opt.sim_clock && rt_priority > 0)
    throw cli::CliError("--rt-priority needs the wall clock (not --sim-clock)");
  // The file over the defaults, then the flags over the file.
  if (!config.empty()) {
    try {
      settings::ReadFile(settings::SettingsPath(config, "perception"), MarkDetectorSettings(),
                         &opt.detector);
    } catch (const settings::SettingsError& e) {
      throw cli::CliError(e.what());
    }
  }
  if (no_cache) opt.detector.cache_codes = false;
  const std::string effective = MarkDetectorSettingsYaml(opt.detector);
  if (print_config) {
    std::fputs(effective.c_str(), stdout);
    return 0;
  }
  if (!write_config.empty()) {
    std::ofstream out(write_config);
    out << effective;
    if (!out.flush()) throw cli::CliError("--write-config: cannot write " + write_config);
  }
  opt.rt_priority = rt_priority >= 0 ? rt_priority : (opt.sim_clock ? 0 : kDefaultRtPriority);
  runtime::InstallStopHandlers();
  const std::string url = runtime::LcmUrl();
  const std::vector<int> inherited_sockets =
      runtime::UdpmReceiveSockets(url);  // a parent's, not ours
  auto lcm = runtime::OpenLcm();
  PerceptionProcess process(opt, lcm.get());
  // Only its inputs reach this process (the images, the intrinsics, SIM_CLOCK):
  // the kernel drops the bus's other one-datagram messages (statuses, commands,
  // heartbeats: hundreds a second, each a wake-up of LCM's receive thread).
  // Fragmented messages all pass (65535 datagrams): a camera's image may have
  // any size.
  if (url.rfind("udpm://", 0) == 0) {
    const std::string why = runtime::FilterUdpmReceive(url, PerceptionProcess::SubscribedChannels(),
                                                       65535, inherited_sockets);
    if (!why.empty())
      std::fprintf(stderr, "vsgrasp-perception: receiving every message on the bus: %s\n",
                   why.c_str());
  }
  return process.Run().exit_code;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  // One frame at a time on one core: the detector's OpenCV calls work on
  // mark-sized regions, where OpenCV's worker threads cost more in wake-ups
  // than they save (measured: 4.5 -> 3.5 ms a frame in thread CPU time), and
  // the machine's cores belong to the simulator and the controller too.
  cv::setNumThreads(1);
  return vsgrasp::cli::RunCli("vsgrasp-perception", vsgrasp::Run, argc, argv);
}
