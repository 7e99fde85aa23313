// vsgrasp-episode: one reproducible simulated fetch-and-deliver episode.
//
// It writes a launch file (simulator --fast, synchronous with perception,
// controller and this program in --judge mode), runs it with vsgrasp-launch
// (so the run is recorded like any other), and prints the judge's verdict.
// --realtime runs the same system on the wall clock instead (as
// config/sim.launch does; not reproducible tick for tick), and --hil in real
// time with the real drivers between the simulator and the controller, the
// simulator answering them on the wire (config/sim-hil.launch). The verdict:
//   {"success": bool, "phase_reached": TEXT, "time_s": sim seconds, "grasped": bool,
//    "delivered": bool, "final_cam_error": {"cm": float, "deg": float}, "reason": TEXT or null}
// plus extra keys: "time_to_grasp_s" (the judge's), "run_folder" (the launch's
// run folder with lcm.log), "randomized" (what the simulator's scenario
// randomization drew, from its stderr line; null when nothing was randomized)
// and "sim_digest" (the simulator's final-state digest, to compare two runs of
// one seed; null when it did not print one).
// Exit status: 0 success, 1 the episode failed, 2 bad arguments, 3 the system
// did not run (see the launch log named in the reason).

#include <limits.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/io/install_layout.h"
#include "common/runtime/runtime.h"
#include "common/runtime/udp_ports.h"
#include "lcmtypes/channels.h"
#include "tools/episode/episode_judge.h"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace {

using vsgrasp::cli::CliError;

constexpr char kUsage[] =
    "usage: vsgrasp-episode [--scenario FILE] [--seed N] [--object ID] [options]\n"
    "  --object ID          payload name + serial to fetch (default Wb1, the home\n"
    "                       scene's bottle)\n"
    "  --deliver X,Y,YAW    delivery pose in the odometry frame, m and rad (default 0,0,0:\n"
    "                       back where the robot started)\n"
    "  --timeout S          simulated seconds before the episode counts as failed (240)\n"
    "  --config NAME        controller configuration: default | paper\n"
    "  --depth-guess-scale F  passed to the controller: its depth guess Z* times F, in [0.5, 2]\n"
    "  --run-dir DIR        where the run folder goes (default runs/episodes)\n"
    "  --every-tick         SIM_CLOCK on every 1 ms tick (the full protocol; the default\n"
    "                       publishes it only on the ticks a process acts on: the same run)\n"
    "  --lcm-port P         the episode's own udpm port (default: the first free one from\n"
    "                       7700 + pid % 1000 on; an episode never shares a bus)\n"
    "  --realtime           run on the wall clock (the simulator --realtime), not --fast\n"
    "  --hil                hardware in the loop, in real time: vsgrasp-arm-driver and\n"
    "                       vsgrasp-base-driver between the simulator and the controller,\n"
    "                       the simulator answering M5 and ARCOS on pseudo-terminals\n";

struct Options {
  std::string scenario, object = "Wb1", config = "default", run_dir = "runs/episodes";
  long long seed = 1;
  double deliver[3] = {0, 0, 0};
  double timeout_s = 240;
  double depth_guess_scale = 1.0;
  bool judge = false;
  std::string result_path;
  int lcm_port = 0;  // 0: chosen (FreeUdpPort)
  bool every_tick = false;
  bool realtime = false;  // the wall clock; implied by hil
  bool hil = false;
};

Options Parse(int argc, char** argv) {
  Options o;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--scenario") {
      o.scenario = args.Value();
    } else if (a == "--seed") {
      const double s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--seed");
      if (s < 0 || s != static_cast<long long>(s))
        throw CliError("--seed: expected a whole number >= 0");
      o.seed = static_cast<long long>(s);
    } else if (a == "--object") {
      o.object = args.Value();
      if (o.object.size() != 3) throw CliError("--object: expected name + serial, e.g. Cu1");
    } else if (a == "--deliver") {
      std::stringstream ss(args.Value());
      std::string part;
      for (int k = 0; k < 3; ++k) {
        if (!std::getline(ss, part, ',')) throw CliError("--deliver: expected X,Y,YAW");
        o.deliver[k] = vsgrasp::cli::ParseFiniteDouble(part, "--deliver");
      }
    } else if (a == "--timeout") {
      o.timeout_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--timeout");
      if (o.timeout_s <= 0) throw CliError("--timeout must be > 0");
    } else if (a == "--config") {
      o.config = args.Value();
      if (o.config != "default" && o.config != "paper")
        throw CliError("--config: default or paper");
    } else if (a == "--depth-guess-scale") {
      o.depth_guess_scale = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--depth-guess-scale");
      if (!(o.depth_guess_scale >= 0.5 && o.depth_guess_scale <= 2.0)) {
        throw CliError("--depth-guess-scale must be in [0.5, 2]");
      }
    } else if (a == "--run-dir") {
      o.run_dir = args.Value();
    } else if (a == "--lcm-port") {
      const double port = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--lcm-port");
      if (port < 1024 || port > 65535 || port != static_cast<int>(port)) {
        throw CliError("--lcm-port: expected a whole number in [1024, 65535]");
      }
      o.lcm_port = static_cast<int>(port);
    } else if (a == "--every-tick") {
      o.every_tick = true;
    } else if (a == "--realtime") {
      o.realtime = true;
    } else if (a == "--hil") {
      o.hil = o.realtime = true;
    } else if (a == "--judge") {
      o.judge = true;
    } else if (a == "--result") {
      o.result_path = args.Value();
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if (o.realtime && o.every_tick) throw CliError("--every-tick is for --fast runs only");
  if (!o.scenario.empty() && access(o.scenario.c_str(), R_OK) != 0) {
    throw CliError("--scenario: cannot read " + o.scenario);
  }
  return o;
}

// --judge: sends the task, watches ground truth and the controller, writes
// the verdict to --result.
class Judge {
 public:
  Judge(const Options& o, lcm::LCM* lcm)
      : options_(o),
        lcm_(lcm),
        clock_(lcm, /*use_sim_clock=*/!o.realtime, "JUDGE"),
        judge_(o.object, o.deliver[0], o.deliver[1], o.deliver[2], Criteria(o)) {
    lcm_->subscribe(vsgrasp::channels::kSimGroundTruth, &Judge::OnTruth, this);
    lcm_->subscribe(vsgrasp::channels::kServoStatus, &Judge::OnStatus, this);
  }

  /// Every channel the judge subscribes to (its own and its Clock's).
  static std::vector<std::string> Channels() {
    return {vsgrasp::channels::kSimGroundTruth, vsgrasp::channels::kServoStatus,
            vsgrasp::channels::kSimClock};
  }

  static vsgrasp::EpisodeCriteria Criteria(const Options& o) {
    vsgrasp::EpisodeCriteria c;
    c.timeout_s = o.timeout_s;
    return c;
  }

  int Run() { return options_.realtime ? RunOnWallClock() : RunOnSimClock(); }

 private:
  // On the wall clock nothing is synchronous: the task goes out once ground
  // truth has placed the object, and the judge ends with its verdict.
  int RunOnWallClock() {
    const auto wall_start = std::time(nullptr);
    while (!vsgrasp::runtime::StopRequested() && !judge_.Finished()) {
      if (vsgrasp::runtime::HandleFor(*lcm_, 20) < 0) break;
      if (seen_truth_) MaybeSendTask(clock_.NowUtime());
      if (std::time(nullptr) - wall_start > 3 * 3600) break;
    }
    return WriteResult();
  }

  int RunOnSimClock() {
    const auto wall_start = std::time(nullptr);
    // Finished on the ground truth of tick N, the judge acknowledges SIM_CLOCK N
    // and then waits, without acknowledging, for SIM_CLOCK N + 1: the simulator
    // has then taken every acknowledgement of tick N and stepped to N + 1, where
    // it waits, so the launcher's SIGTERM finds it on the same tick on every run
    // and its final-state digest compares between runs of one seed. (Leaving
    // right after the acknowledgement would race the simulator's handling of it.)
    int64_t verdict_tick = -1;
    std::time_t verdict_wall = 0;
    while (!vsgrasp::runtime::StopRequested()) {
      if (vsgrasp::runtime::HandleFor(*lcm_, 100) < 0) break;
      if (verdict_tick >= 0) {
        // A simulator that died with the verdict must not hold the judge.
        if (clock_.tick() > verdict_tick || std::time(nullptr) - verdict_wall > 5) break;
        continue;
      }
      // The judge is a --sync process: the task goes out in response to a
      // SIM_CLOCK tick, before that tick's acknowledgement, so it reaches the
      // controller after the tick on every run (sent on ground truth, it could
      // land on either side of a controller cycle and the episode would not be
      // reproducible from its seed).
      if (seen_truth_ && clock_.tick() >= 0) MaybeSendTask(clock_.NowUtime());
      clock_.Acknowledge();
      if (judge_.Finished() && clock_.NowUtime() >= last_truth_utime_) {
        verdict_tick = clock_.tick();
        verdict_wall = std::time(nullptr);
      }
      // A guard on wall time too, in case simulated time stops altogether.
      if (std::time(nullptr) - wall_start > 3 * 3600) break;
    }
    return WriteResult();
  }

  int WriteResult() {
    std::ofstream out(options_.result_path);
    out << vsgrasp::EpisodeResultJson(judge_.Result()) << "\n";
    return out ? 0 : 1;
  }

  void OnTruth(const lcm::ReceiveBuffer*, const std::string&,
               const vsgrasp_lcm::ground_truth_t* gt) {
    if (judge_.Finished()) return;  // the verdict stands
    judge_.OnGroundTruth(*gt);
    last_truth_utime_ = gt->utime;
    seen_truth_ = true;  // the judge can place the object: the task may go out
  }

  void MaybeSendTask(int64_t now_utime) {
    // Send (and resend every 0.5 s of sim time) until the controller echoes it.
    if (!acknowledged_ && (last_sent_utime_ < 0 || now_utime - last_sent_utime_ >= 500000)) {
      vsgrasp_lcm::task_request_t task{};
      task.utime = now_utime;
      task.task_id = 1;
      task.action = vsgrasp_lcm::task_request_t::ACTION_FETCH;
      task.object_name = options_.object.substr(0, 2);
      task.object_serial = options_.object[2];
      task.deliver_x_m = options_.deliver[0];
      task.deliver_y_m = options_.deliver[1];
      task.deliver_yaw_rad = options_.deliver[2];
      lcm_->publish(vsgrasp::channels::kTaskRequest, &task);
      if (last_sent_utime_ < 0) judge_.TaskSent(now_utime);
      last_sent_utime_ = now_utime;
    }
  }

  void OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                const vsgrasp_lcm::servo_status_t* s) {
    if (s->task_id == 1) acknowledged_ = true;
    if (acknowledged_) judge_.OnServoStatus(*s);
  }

  const Options& options_;
  lcm::LCM* lcm_;
  vsgrasp::runtime::Clock clock_;
  vsgrasp::EpisodeJudge judge_;
  int64_t last_sent_utime_ = -1;
  bool seen_truth_ = false;
  int64_t last_truth_utime_ = 0;
  bool acknowledged_ = false;
};

std::string Quote(const std::string& s) { return "'" + s + "'"; }

// The episode's udpm port: the first one in [7700, 8700) from 7700 + pid % 1000
// on that no socket is bound to, so an episode never joins a running system's
// or another episode's bus (on Linux a udpm socket hears every group on its
// port, so the port, not the group address, is what separates buses).
int FreeUdpPort() {
  const std::set<int> bound = vsgrasp::runtime::BoundUdpPorts();
  const int first = static_cast<int>(getpid() % 1000);
  for (int k = 0; k < 1000; ++k) {
    const int port = 7700 + (first + k) % 1000;
    if (!bound.count(port)) return port;
  }
  throw std::runtime_error("no free UDP port in [7700, 8700) for the episode's LCM bus");
}

// Shortest text that reads back as the same double.
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  for (int precision = 1; precision <= 17; ++precision) {
    char trial[32];
    std::snprintf(trial, sizeof trial, "%.*g", precision, v);
    if (std::strtod(trial, nullptr) == v) return trial;
  }
  return buf;
}

// What the launch log says about the run: the simulator's randomization line
// ("[sim] vsgrasp-sim: randomized (seed N): {...}") and its final digest.
void AddLaunchLogFacts(const std::string& log_path, nlohmann::json* out) {
  (*out)["randomized"] = nullptr;
  (*out)["sim_digest"] = nullptr;
  std::ifstream in(log_path);
  std::string line;
  const std::string randomized = "vsgrasp-sim: randomized (seed ";
  const std::string digest = "vsgrasp-sim: final state digest ";
  while (std::getline(in, line)) {
    if (line.rfind("[sim] ", 0) != 0) continue;
    const std::string text = line.substr(6);
    if (text.rfind(randomized, 0) == 0) {
      const size_t brace = text.find('{');
      if (brace != std::string::npos) {
        const auto drawn = nlohmann::json::parse(text.substr(brace), nullptr, false);
        if (!drawn.is_discarded()) (*out)["randomized"] = drawn;
      }
    } else if (text.rfind(digest, 0) == 0) {
      (*out)["sim_digest"] = text.substr(digest.size());
    }
  }
}

int RunEpisode(const Options& o) {
  namespace fs = std::filesystem;
  const std::string self = vsgrasp::io::ExecutablePath("vsgrasp-episode");
  const std::string bin = fs::path(self).parent_path().string();
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  const fs::path folder =
      fs::absolute(o.run_dir) / ("episode-" + std::string(stamp) + "-seed" +
                                 std::to_string(o.seed) + "-" + std::to_string(getpid()));
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw CliError("cannot create " + folder.string() + ": " + ec.message());

  // The simulator publishes SIM_CLOCK only on the ticks a synced process acts
  // on (simulator/README.md, "Sparse SIM_CLOCK"): the controller's 100 Hz cycle
  // (--clock-every 10: its default rate, which the episode never changes),
  // perception's frames, the judge's tick after each ground truth. The episode
  // is the same tick for tick as with every 1 ms tick, at a sixth of the
  // round trips.
  //
  // --realtime and --hil: everything on the wall clock, no --sync; with --hil
  // the drivers of config/sim-hil.launch sit between the simulator and the
  // controller.
  const std::string sim_clock = o.realtime ? "" : " --sim-clock";
  std::ostringstream launch;
  launch << "# written by vsgrasp-episode\n[launch]\nrecord = true\nrecord_exclude = CAMERA_IMAGE\n"
         << "status_interval_s = 0\n\n"
         << "[process sim]\ncommand = vsgrasp-sim";
  if (o.realtime) {
    launch << " --realtime"
           << (o.hil ? " --hil-arm ${RUN_DIR}/arm.pty --hil-base ${RUN_DIR}/base.pty" : "");
  } else {
    launch << " --fast --sync PERCEPTION CONTROLLER JUDGE --clock-every "
           << (o.every_tick ? 0 : 10);
  }
  launch << " --seed " << o.seed
         << (o.scenario.empty() ? "" : " --scenario " + Quote(fs::absolute(o.scenario).string()))
         << " --write-config ${RUN_DIR}/sim.settings.yaml"
         << "\nheartbeat = SIM\nstartup_timeout_s = 60\n\n";
  if (o.hil) {
    launch << "[process arm_driver]\ncommand = vsgrasp-arm-driver --can slcan:${RUN_DIR}/arm.pty"
           << "\nheartbeat = ARM_DRIVER\nafter = sim\n\n"
           << "[process base_driver]\ncommand = vsgrasp-base-driver --port ${RUN_DIR}/base.pty"
           << "\nheartbeat = BASE_DRIVER\nafter = sim\n\n";
  }
  launch << "[process perception]\ncommand = vsgrasp-perception" << sim_clock
         << " --write-config ${RUN_DIR}/perception.settings.yaml\nafter = sim\n\n"
         << "[process controller]\ncommand = vsgrasp-controller" << sim_clock << " --config "
         << o.config
         << (o.depth_guess_scale != 1.0 ? " --depth-guess-scale " + Num(o.depth_guess_scale) : "")
         << " --write-config ${RUN_DIR}/controller.settings.yaml"
         << "\nafter = perception" << (o.hil ? ", arm_driver, base_driver" : "") << "\n\n"
         << "[process judge]\ncommand = " << Quote(self) << " --judge --object " << o.object
         << " --deliver " << o.deliver[0] << "," << o.deliver[1] << "," << o.deliver[2]
         << " --timeout " << o.timeout_s << (o.realtime ? " --realtime" : "")
         << " --result ${RUN_DIR}/result.json\n"
         << "heartbeat = none\nafter = controller\nexit_with = true\n";
  const fs::path launch_file = folder / "episode.launch";
  std::ofstream(launch_file) << launch.str();

  // Its own LCM port, so an episode never mixes with a running system or
  // another episode (FreeUdpPort; vsgrasp-campaign --jobs passes one per job).
  if (o.lcm_port > 0 && vsgrasp::runtime::BoundUdpPorts().count(o.lcm_port)) {
    throw CliError("--lcm-port " + std::to_string(o.lcm_port) +
                   ": a socket is already bound to it (another LCM bus?)");
  }
  const int port = o.lcm_port > 0 ? o.lcm_port : FreeUdpPort();
  const std::string url =
      "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0&recv_buf_size=4194304";
  const fs::path log = folder / "launch.log";
  const std::string cmd = "LCM_DEFAULT_URL=" + Quote(url) + " " + Quote(bin + "/vsgrasp-launch") +
                          " " + Quote(launch_file.string()) + " --run-dir " +
                          Quote(folder.string()) + " > " + Quote(log.string()) + " 2>&1";
  const int status = std::system(cmd.c_str());
  (void)status;

  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const fs::path result = entry.path() / "result.json";
    if (entry.is_directory() && fs::exists(result)) {
      std::ifstream in(result);
      std::string line;
      std::getline(in, line);
      auto verdict = nlohmann::json::parse(line, nullptr, false);
      if (!verdict.is_object()) {
        vsgrasp::EpisodeResult failed;
        failed.reason = "the judge wrote an unreadable verdict to " + result.string();
        verdict = nlohmann::json::parse(vsgrasp::EpisodeResultJson(failed));
      }
      verdict["run_folder"] = entry.path().string();
      AddLaunchLogFacts(log.string(), &verdict);
      std::printf("%s\n", verdict.dump().c_str());
      return verdict.value("success", false) ? 0 : 1;
    }
  }
  vsgrasp::EpisodeResult failed;
  failed.reason = "the system did not run to a verdict; see " + log.string();
  auto verdict = nlohmann::json::parse(vsgrasp::EpisodeResultJson(failed));
  verdict["run_folder"] = nullptr;
  AddLaunchLogFacts(log.string(), &verdict);
  std::printf("%s\n", verdict.dump().c_str());
  return 3;
}

int Main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  if (o.judge) {
    if (o.result_path.empty()) throw CliError("--judge needs --result FILE");
    vsgrasp::runtime::InstallStopHandlers();
    const std::string url = vsgrasp::runtime::LcmUrl();
    const std::vector<int> inherited = vsgrasp::runtime::UdpmReceiveSockets(url);
    auto lcm = vsgrasp::runtime::OpenLcm();
    Judge judge(o, lcm.get());
    // Only its inputs reach the judge: on udpm the kernel otherwise hands it
    // every camera image and every process's SIM_CLOCK_ACK, three a tick.
    if (url.rfind("udpm://", 0) == 0) {
      const std::string why =
          vsgrasp::runtime::FilterUdpmReceive(url, Judge::Channels(), 4, inherited);
      if (!why.empty())
        std::fprintf(stderr, "vsgrasp-episode --judge: receiving every message: %s\n", why.c_str());
    }
    return judge.Run();
  }
  return RunEpisode(o);
}

}  // namespace

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-episode", Main, argc, argv);
}
