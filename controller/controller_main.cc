// vsgrasp-controller: the switching servo (ServoController) as a fixed-rate
// process on the LCM protocol. This file parses the command line into
// ControllerProcessOptions; ControllerProcess (controller_process.h) runs the
// loop and documents it: the two clocks, wake-up on detections, the sender
// thread, the accounting.
//
//   vsgrasp-controller [--config NAME|FILE] [--print-config] [--write-config FILE]
//                      [--rate HZ] [--sim-clock] [--no-wake-on-detection]
//                      [--cycle-log FILE] [--camera FILE] [--handeye FILE]
//                      [--depth-guess-scale F] [--rt-priority P]
//
//   --config NAME|FILE  the servo's settings (servo_settings.h): a YAML or JSON
//                   file read over the built-in defaults, or a name of
//                   config/controller/: "default" (the built-in defaults, every
//                   key), "paper" (the reference's settings: RANSAC over the
//                   correspondences, Z* = 25 cm for the depth estimate, LOOK's
//                   plane from its two views; the search is the same, so the
//                   two compare the servo, not the search). Without it: the
//                   built-in defaults. An unknown key or a bad value exits 2
//                   naming the file and the key.
//   --print-config  print the effective settings (the file, then the flags
//                   below) as YAML and exit.
//   --write-config FILE  write them to FILE before the loop starts (a run
//                   folder's record of what the controller ran with).
//   --rate HZ       control rate (default: the settings' rate_hz, 100).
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
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/runtime/runtime.h"
#include "controller/controller_process.h"
#include "controller/lcm_convert.h"
#include "controller/servo_settings.h"

namespace vsgrasp {
namespace {

constexpr int kDefaultRtPriority = 50;

struct Command {
  ControllerProcessOptions options;
  bool print_config = false;
  std::string write_config;  // "": none
};

Command ParseCommand(int argc, char** argv) {
  Command c;
  ControllerProcessOptions& o = c.options;
  o.rt_priority = kDefaultRtPriority;
  std::string config, camera_file, handeye_file;
  std::optional<double> rate_hz, depth_guess_scale;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--config") {
      config = args.Value();
    } else if (a == "--print-config") {
      c.print_config = true;
    } else if (a == "--write-config") {
      c.write_config = args.Value();
    } else if (a == "--rate") {
      rate_hz = cli::ParseFiniteDouble(args.Value(), "--rate");
      if (!(*rate_hz >= 1.0 && *rate_hz <= 2000.0))
        throw cli::CliError("--rate must be in [1, 2000] Hz");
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
    } else if (a == "--depth-guess-scale") {
      depth_guess_scale = cli::ParseFiniteDouble(args.Value(), "--depth-guess-scale");
      if (!(*depth_guess_scale >= 0.5 && *depth_guess_scale <= 2.0))
        throw cli::CliError("--depth-guess-scale must be in [0.5, 2]");
    } else if (a == "--rt-priority") {
      o.rt_priority = cli::ParseRtPriority(args.Value());
    } else if (a == "-h" || a == "--help") {
      std::printf(
          "usage: vsgrasp-controller [--config NAME|FILE] [--print-config] [--write-config FILE]\n"
          "                          [--rate HZ] [--sim-clock] [--no-wake-on-detection]\n"
          "                          [--cycle-log FILE] [--camera FILE] [--handeye FILE]\n"
          "                          [--depth-guess-scale F] [--rt-priority P]\n"
          "  --config NAME|FILE  settings (YAML or JSON) over the built-in defaults; NAME is\n"
          "                   a file of config/controller/: default, paper (the reference's)\n"
          "  --print-config   print the effective settings as YAML and exit\n"
          "  --write-config FILE  write them to FILE before starting\n"
          "  --rate HZ        control rate (default 100), absolute deadlines on a fixed grid\n"
          "  --sim-clock      pace on SIM_CLOCK (vsgrasp-sim --fast), acknowledging every tick\n"
          "  --no-wake-on-detection  wall clock: every cycle at its deadline. Default: a\n"
          "                   period's one cycle runs as soon as a fresh MARK_DETECTIONS\n"
          "                   arrives in it, else at the deadline (still one per period)\n"
          "  --cycle-log FILE wall clock: per-cycle accounting as CSV at exit\n"
          "  --camera FILE    OpenCV YAML intrinsics; --handeye FILE: ee_T_cam JSON\n"
          "  --depth-guess-scale F  the depth guess Z* times F, in [0.5, 2]\n"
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
    // The file over the defaults, then the flags over the file.
    if (!config.empty()) o.servo = LoadServoConfig(config);
    if (rate_hz) o.servo.rate_hz = *rate_hz;
    if (depth_guess_scale) o.servo.depth_guess_scale = *depth_guess_scale;
    if (!camera_file.empty()) o.servo.camera = controller_lcm::CameraFromYamlFile(camera_file);
    if (!handeye_file.empty()) o.servo.ee_T_cam = controller_lcm::EeTCamFromJsonFile(handeye_file);
  } catch (const std::invalid_argument& e) {
    throw cli::CliError(e.what());
  } catch (const settings::SettingsError& e) {
    throw cli::CliError(e.what());
  }
  return c;
}

std::string EffectiveSettings(const ServoConfig& servo) {
  return ServoConfigYaml(servo,
                         "vsgrasp-controller: effective settings (controller/servo_settings.h)");
}

int Run(int argc, char** argv) {
  const Command command = ParseCommand(argc, argv);
  const ControllerProcessOptions& opt = command.options;
  if (command.print_config) {
    std::fputs(EffectiveSettings(opt.servo).c_str(), stdout);
    return 0;
  }
  if (!command.write_config.empty()) {
    std::ofstream out(command.write_config);
    out << EffectiveSettings(opt.servo);
    if (!out.flush()) throw cli::CliError("--write-config: cannot write " + command.write_config);
  }
  runtime::InstallStopHandlers();
  const std::string url = runtime::LcmUrl();
  const std::vector<int> inherited_sockets =
      runtime::UdpmReceiveSockets(url);  // a parent's, not ours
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
    const std::string why = runtime::FilterUdpmReceive(url, ControllerProcess::SubscribedChannels(),
                                                       8, inherited_sockets);
    if (!why.empty())
      std::fprintf(stderr, "vsgrasp-controller: receiving every message on the bus: %s\n",
                   why.c_str());
  }
  std::fprintf(stderr, "vsgrasp-controller: %.0f Hz on the %s clock, LCM %s\n", opt.servo.rate_hz,
               opt.clock == ClockMode::kSim ? "simulated" : "wall", url.c_str());
  return process.Run().exit_code;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-controller", vsgrasp::Run, argc, argv);
}
