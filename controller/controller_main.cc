// vsgrasp-controller: the switching servo (ServoController) as a fixed-rate
// process on the LCM protocol. This file parses the command line into
// ControllerProcessOptions; ControllerProcess (controller_process.h) runs the
// loop and documents it: the two clocks, wake-up on detections, the sender
// thread, the accounting.
//
//   vsgrasp-controller [--rate HZ] [--sim-clock] [--no-wake-on-detection]
//                      [--cycle-log FILE] [--camera FILE] [--handeye FILE]
//                      [--config default|paper] [--depth-guess-scale F]
//                      [--rt-priority P]
//
//   --rate HZ       control rate, default 100.
//   --sim-clock     pace on SIM_CLOCK (vsgrasp-sim --fast): a cycle runs when the
//                   simulated time passes its deadline, and every tick is
//                   acknowledged on SIM_CLOCK_ACK as "CONTROLLER" (start the
//                   simulator with --sync CONTROLLER). Default: the wall clock,
//                   absolute deadlines on CLOCK_REALTIME (TIMER_ABSTIME).
//   --no-wake-on-detection  on the wall clock, run every cycle at its deadline
//                   (clock_nanosleep). Default: a period's cycle runs as soon as
//                   a fresh MARK_DETECTIONS arrives in it. No effect with
//                   --sim-clock.
//   --cycle-log FILE  wall clock: write the newest 65536 cycles' accounting
//                   (period, trigger, scheduled / start / end times, detection
//                   taken in) as CSV at exit; for tests and diagnosis.
//   --camera FILE   OpenCV YAML with camera_matrix (image_width/height); default
//                   docs/method.md §5's K at 640 x 480, which the simulator reproduces.
//                   CAMERA_INFO, when it arrives, takes precedence.
//   --handeye FILE  JSON as printed by vsgrasp-handeye ({"ee_T_cam": POSE}); default
//                   the simulated camera mount (DefaultEeTCam, robot.xml).
//   --config paper  the reference's settings: RANSAC over the correspondences,
//                   Z* = 25 cm for the depth estimate, LOOK's plane from its
//                   two views (default: the project's best: id
//                   correspondences, Z* from the desired grasp). The search is
//                   the same in both, so the two compare the servo, not the
//                   search.
//   --depth-guess-scale F  multiply that Z* by F in [0.5, 2] (default 1): a wrong
//                   depth guess on purpose, as campaigns draw it.
//   --rt-priority P  SCHED_FIFO P for the cycle's thread, with memory locked
//                   (default 50, the pipeline's highest: 100 Hz is its shortest
//                   period; tools/latency/README.md, "Real-time scheduling"); the
//                   sender thread runs at P - 1. 0: normal scheduling. A
//                   refusal is a one-line warning and the loop runs at normal
//                   priority.
//
// SIGINT/SIGTERM: a final zero command, then exit 0 (1 if --cycle-log could
// not be written).

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/runtime/runtime.h"
#include "controller/controller_process.h"
#include "controller/lcm_convert.h"

namespace vsgrasp {
namespace {

constexpr int kDefaultRtPriority = 50;

ControllerProcessOptions ParseOptions(int argc, char** argv) {
  ControllerProcessOptions o;
  o.rt_priority = kDefaultRtPriority;
  std::string camera_file, handeye_file;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--rate") {
      o.rate_hz = cli::ParseFiniteDouble(args.Value(), "--rate");
      if (!(o.rate_hz >= 1.0 && o.rate_hz <= 2000.0)) throw cli::CliError("--rate must be in [1, 2000] Hz");
    } else if (a == "--sim-clock") {
      o.clock = ClockMode::kSim;
    } else if (a == "--no-wake-on-detection") {
      o.wake_on_detection = false;
    } else if (a == "--cycle-log") {
      o.cycle_log = args.Value();
    } else if (a == "--camera") {
      camera_file = args.Value();
    } else if (a == "--handeye") {
      handeye_file = args.Value();
    } else if (a == "--config") {
      const std::string config = args.Value();
      if (config != "default" && config != "paper") throw cli::CliError("--config must be default or paper");
      o.config = config == "paper" ? ServoSettings::kPaper : ServoSettings::kDefault;
    } else if (a == "--depth-guess-scale") {
      o.depth_guess_scale = cli::ParseFiniteDouble(args.Value(), "--depth-guess-scale");
      if (!(o.depth_guess_scale >= 0.5 && o.depth_guess_scale <= 2.0))
        throw cli::CliError("--depth-guess-scale must be in [0.5, 2]");
    } else if (a == "--rt-priority") {
      o.rt_priority = cli::ParseRtPriority(args.Value());
    } else if (a == "-h" || a == "--help") {
      std::printf(
          "usage: vsgrasp-controller [--rate HZ] [--sim-clock] [--no-wake-on-detection]\n"
          "                          [--cycle-log FILE] [--camera FILE] [--handeye FILE]\n"
          "                          [--config default|paper] [--depth-guess-scale F]\n"
          "                          [--rt-priority P]\n"
          "  --rate HZ        control rate (default 100), absolute deadlines on a fixed grid\n"
          "  --sim-clock      pace on SIM_CLOCK (vsgrasp-sim --fast), acknowledging every tick\n"
          "  --no-wake-on-detection  wall clock: every cycle at its deadline. Default: a\n"
          "                   period's one cycle runs as soon as a fresh MARK_DETECTIONS\n"
          "                   arrives in it, else at the deadline (still one per period)\n"
          "  --cycle-log FILE wall clock: per-cycle accounting as CSV at exit\n"
          "  --camera FILE    OpenCV YAML intrinsics; --handeye FILE: ee_T_cam JSON\n"
          "  --config paper   the reference's settings; --depth-guess-scale F in [0.5, 2]\n"
          "  --rt-priority P  SCHED_FIFO P for the cycle, its sender at P - 1, memory locked\n"
          "                   (default 50; 0: normal scheduling)\n");
      std::exit(0);
    } else {
      throw cli::CliError("unknown argument '" + a + "'");
    }
  }
  if (o.clock == ClockMode::kSim && !o.cycle_log.empty())
    throw cli::CliError("--cycle-log is for the wall clock, not --sim-clock");
  try {
    if (!camera_file.empty()) o.camera = controller_lcm::CameraFromYamlFile(camera_file);
    if (!handeye_file.empty()) o.ee_T_cam = controller_lcm::EeTCamFromJsonFile(handeye_file);
  } catch (const std::invalid_argument& e) {
    throw cli::CliError(e.what());
  }
  return o;
}

int Run(int argc, char** argv) {
  const ControllerProcessOptions opt = ParseOptions(argc, argv);
  runtime::InstallStopHandlers();
  const std::string url = runtime::LcmUrl();
  const std::vector<int> inherited_sockets = runtime::UdpmReceiveSockets(url);  // a parent's, not ours
  std::unique_ptr<lcm::LCM> lcm = runtime::OpenLcm();
  // The sender thread's: publish-only (no receive socket), so its sendmsg calls
  // never share a socket with the receive side.
  std::unique_ptr<lcm::LCM> send_lcm = opt.clock == ClockMode::kWall ? runtime::OpenLcm() : nullptr;
  ControllerProcess process(opt, lcm.get(), send_lcm.get());
  // Only the inputs reach this process: on udpm the kernel otherwise hands it every
  // camera image (921 KB at 30 Hz, copied twice by LCM's receive thread, which runs
  // at this process's real-time priority and so preempts the renderer) for LCM to
  // drop. Detections are 2-3 KB; 8 datagrams (520 KB) keep every image out.
  if (url.rfind("udpm://", 0) == 0) {
    const std::string why =
        runtime::FilterUdpmReceive(url, ControllerProcess::SubscribedChannels(), 8, inherited_sockets);
    if (!why.empty()) std::fprintf(stderr, "vsgrasp-controller: receiving every message on the bus: %s\n", why.c_str());
  }
  std::fprintf(stderr, "vsgrasp-controller: %.0f Hz on the %s clock, LCM %s\n", opt.rate_hz,
               opt.clock == ClockMode::kSim ? "simulated" : "wall", url.c_str());
  return process.Run().exit_code;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-controller", vsgrasp::Run, argc, argv); }
