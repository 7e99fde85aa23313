// vsgrasp-controller: the fixed-rate shell around ServoController (issue 5).
//
//   vsgrasp-controller [--rate HZ] [--sim-clock] [--camera FILE] [--handeye FILE]
//                      [--config default|paper] [--depth-guess-scale F]
//
//   --rate HZ       control rate, default 100.
//   --sim-clock     pace on SIM_CLOCK (vsgrasp-sim --fast): a cycle runs when the
//                   simulated time passes its deadline, and every tick is
//                   acknowledged on SIM_CLOCK_ACK as "CONTROLLER" (start the
//                   simulator with --sync CONTROLLER). Default: the wall clock,
//                   absolute deadlines with clock_nanosleep(TIMER_ABSTIME).
//   --camera FILE   OpenCV YAML with camera_matrix (image_width/height); default
//                   METHOD §5's K at 640 x 480, which the simulator reproduces.
//                   CAMERA_INFO, when it arrives, takes precedence.
//   --handeye FILE  JSON as printed by vsgrasp-handeye ({"ee_T_cam": POSE}); default
//                   the simulated camera mount (DefaultEeTCam, robot.xml).
//   --config paper  the reference's settings: RANSAC over the correspondences,
//                   Z* = 25 cm for the depth estimate (default: the project's
//                   best: id correspondences, Z* from the desired grasp). The
//                   search (survey turn, slip-corrected odometry, oblique
//                   rings, bumper back-off) is the same in both, so the two
//                   compare the servo, not the search.
//   --depth-guess-scale F  multiply that Z* by F in [0.5, 2] (default 1): a wrong
//                   depth guess on purpose, as campaigns draw it.
//
// Each cycle: drain LCM without blocking (on the simulated clock: the messages
// taken one at a time up to the cycle's SIM_CLOCK tick), Step, publish BASE_COMMAND and
// ARM_COMMAND (every cycle, also when zero: the drivers' watchdogs), and
// GRIPPER_COMMAND (on change, repeated at 10 Hz), SERVO_STATUS with the loop
// statistics; heartbeats at 5 Hz. Malformed messages are logged, counted in the
// heartbeat and ignored. SIGINT/SIGTERM: a final zero command, then exit 0.
//
// Publishing: on the wall clock the cycle encodes every message it sends
// (commands, status, heartbeat) into a slot of a preallocated lock-free ring
// (runtime::PublishQueue) and a sender thread, one real-time priority below the
// cycle, makes the lcm_publish calls (sendmsg to loopback multicast, which
// delivers to every subscriber inside the call: most of a cycle's time before),
// on an lcm::LCM of its own. A full ring blocks nothing and loses no channel's
// newest message: the newest of each channel waits and older ones of that
// channel are dropped, counted and logged (publish_queue.h); the counts are in
// the exit line. On the simulated clock the cycle publishes synchronously, as
// before: the lockstep needs the commands of tick N out before the tick's
// SIM_CLOCK_ACK, on one socket, and an episode stays reproducible bit for bit.
//
// Compute time (servo status, overruns) is from the cycle's start to its last
// command enqueued: the drain, Step, the encoding and the enqueueing (on the
// simulated clock, the publishing). The exit line gives it exactly (p50 / p99 /
// p99.9 / max) and its parts: drain, Step, encode and enqueue (or send).
//
// Allocation: Step allocates nothing; messages are encoded into preallocated
// slots or buffers. Decoding received messages (lcm-gen's code) does allocate,
// in the drain.

#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "controller/lcm_convert.h"
#include "controller/servo_controller.h"
#include "lcmtypes/channels.h"
#include "lcmtypes/runtime/publish_queue.h"
#include "lcmtypes/runtime/runtime.h"
#include "tools/common/cli.h"

namespace vsgrasp {
namespace {

using namespace controller_lcm;
namespace ch = channels;

struct Options {
  double rate_hz = 100.0;
  bool sim_clock = false;
  std::string camera_file, handeye_file, config = "default";
  double depth_guess_scale = 1.0;
};

Options ParseOptions(int argc, char** argv) {
  Options o;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--rate") {
      o.rate_hz = cli::ParseFiniteDouble(args.Value(), "--rate");
      if (!(o.rate_hz >= 1.0 && o.rate_hz <= 2000.0)) throw cli::CliError("--rate must be in [1, 2000] Hz");
    } else if (a == "--sim-clock") {
      o.sim_clock = true;
    } else if (a == "--camera") {
      o.camera_file = args.Value();
    } else if (a == "--handeye") {
      o.handeye_file = args.Value();
    } else if (a == "--config") {
      o.config = args.Value();
      if (o.config != "default" && o.config != "paper")
        throw cli::CliError("--config must be default or paper");
    } else if (a == "--depth-guess-scale") {
      o.depth_guess_scale = cli::ParseFiniteDouble(args.Value(), "--depth-guess-scale");
      if (!(o.depth_guess_scale >= 0.5 && o.depth_guess_scale <= 2.0))
        throw cli::CliError("--depth-guess-scale must be in [0.5, 2]");
    } else if (a == "-h" || a == "--help") {
      std::printf("usage: vsgrasp-controller [--rate HZ] [--sim-clock] [--camera FILE] "
                  "[--handeye FILE] [--config default|paper] [--depth-guess-scale F]\n");
      std::exit(0);
    } else {
      throw cli::CliError("unknown argument '" + a + "'");
    }
  }
  return o;
}

// Receives every input channel into the plain structs; rejects malformed ones.
class Inputs {
 public:
  Inputs(lcm::LCM* lcm, runtime::HeartbeatPublisher* hb, CameraIntrinsics* K)
      : hb_(hb), K_(K) {
    lcm->subscribe(ch::kMarkDetections, &Inputs::OnDetections, this);
    lcm->subscribe(ch::kBaseStatus, &Inputs::OnBase, this);
    lcm->subscribe(ch::kArmStatus, &Inputs::OnArm, this);
    lcm->subscribe(ch::kGripperStatus, &Inputs::OnGripper, this);
    lcm->subscribe(ch::kTaskRequest, &Inputs::OnTask, this);
    lcm->subscribe(ch::kEstop, &Inputs::OnEstop, this);
    lcm->subscribe(ch::kCameraInfo, &Inputs::OnCameraInfo, this);
  }
  /// Every channel this process subscribes to: the above and runtime::Clock's.
  static std::vector<std::string> Channels() {
    return {ch::kMarkDetections, ch::kBaseStatus, ch::kArmStatus,  ch::kGripperStatus,
            ch::kTaskRequest,    ch::kEstop,      ch::kCameraInfo, ch::kSimClock};
  }
  ControllerInputs in;

 private:
  void Reject(const char* why) {
    hb_->CountError();
    // Log the first few and then every 100th, so a flood cannot stall the loop.
    if (hb_->errors() <= 5 || hb_->errors() % 100 == 0)
      std::fprintf(stderr, "vsgrasp-controller: rejected (%lld so far): %s\n",
                   static_cast<long long>(hb_->errors()), why);
  }
  void OnDetections(const lcm::ReceiveBuffer*, const std::string&,
                    const vsgrasp_lcm::mark_detections_t* m) {
    if (!DetectionsFromLcm(*m, *K_, &in.detections, why_)) Reject(why_);
  }
  void OnBase(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::base_status_t* m) {
    if (!BaseStatusFromLcm(*m, &in.base, why_)) Reject(why_);
  }
  void OnArm(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::arm_status_t* m) {
    if (!ArmStatusFromLcm(*m, &in.arm, why_)) Reject(why_);
  }
  void OnGripper(const lcm::ReceiveBuffer*, const std::string&,
                 const vsgrasp_lcm::gripper_status_t* m) {
    if (!GripperStatusFromLcm(*m, &in.gripper, why_)) Reject(why_);
  }
  void OnTask(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::task_request_t* m) {
    TaskFromLcm(*m, &in.task);  // validated by the controller, answered on SERVO_STATUS
  }
  void OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* m) {
    EstopFromLcm(*m, &in.estop);
    std::fprintf(stderr, "vsgrasp-controller: e-stop %s by '%s': %s\n",
                 m->engaged ? "ENGAGED" : "released", m->source.c_str(), m->reason.c_str());
  }
  void OnCameraInfo(const lcm::ReceiveBuffer*, const std::string&,
                    const vsgrasp_lcm::camera_info_t* m) {
    if (!CameraFromLcm(*m, K_, why_)) Reject(why_);
  }

  runtime::HeartbeatPublisher* hb_;
  CameraIntrinsics* K_;
  char why_[kReasonCapacity] = {};
};

// What the cycle sends. Wall clock: through a PublishQueue to its sender thread,
// which publishes on an lcm::LCM of its own (publish-only: no receive socket),
// so the cycle makes no system call to send. Simulated clock: encoded into a
// preallocated buffer and published at once on the process's lcm::LCM, the
// socket SIM_CLOCK_ACK leaves on, so commands precede the tick's ack.
class Publisher {
 public:
  enum Channel { kBase, kArm, kGripper, kStatus, kHeartbeat, kChannels };

  Publisher(lcm::LCM* lcm, bool threaded, const std::string& heartbeat_channel)
      : lcm_(lcm), buffer_(1 << 16) {
    names_[kBase] = ch::kBaseCommand;
    names_[kArm] = ch::kArmCommand;
    names_[kGripper] = ch::kGripperCommand;
    names_[kStatus] = ch::kServoStatus;
    names_[kHeartbeat] = heartbeat_channel;
    if (!threaded) return;
    send_lcm_ = runtime::OpenLcm();
    runtime::PublishQueue::Options o;
    // 5 messages a cycle at most: 64 slots ride out 120 ms of a starved sender
    // at 100 Hz before a channel's older messages give way to its newest.
    o.slots = 64;
    o.slot_bytes = 4096;  // servo_status_t with a full reason: under 600 bytes
    o.log_name = "vsgrasp-controller";
    queue_ = std::make_unique<runtime::PublishQueue>(send_lcm_.get(), o);
    for (int c = 0; c < kChannels; ++c) ids_[c] = queue_->AddChannel(names_[c]);
  }
  /// Starts the sender, after the process took its real-time priority (the
  /// sender runs one below it).
  void Start() {
    if (queue_ == nullptr) return;
    queue_->Start();
  }
  template <typename Msg>
  void Publish(Channel c, const Msg& msg) {
    if (queue_ != nullptr) {
      queue_->Publish(ids_[c], msg);  // false: larger than a slot, counted in too_large
      return;
    }
    const int n = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    if (n > 0) lcm_->publish(names_[c], buffer_.data(), static_cast<unsigned>(n));
  }
  /// Sends what is queued and stops the sender (at exit).
  void Close() {
    if (queue_ != nullptr) queue_->Close();
  }
  /// For the exit line: "" on the simulated clock.
  std::string Describe() const {
    if (queue_ == nullptr) return "";
    const runtime::PublishQueue::Counters k = queue_->counters();
    char line[256];
    std::snprintf(line, sizeof(line),
                  "; sender thread (%s %d): %lld sent, %lld failed, %lld held (queue full), %lld "
                  "superseded, %lld too large",
                  queue_->sender_policy() == SCHED_FIFO ? "SCHED_FIFO" : "normal",
                  queue_->sender_priority(), static_cast<long long>(k.published),
                  static_cast<long long>(k.failed), static_cast<long long>(k.held),
                  static_cast<long long>(k.superseded), static_cast<long long>(k.too_large));
    return line;
  }

 private:
  lcm::LCM* lcm_;
  std::vector<std::uint8_t> buffer_;
  std::string names_[kChannels];
  std::unique_ptr<lcm::LCM> send_lcm_;
  std::unique_ptr<runtime::PublishQueue> queue_;
  int ids_[kChannels] = {};
};

// The cycle's compute time and its parts, kept for the exit line: preallocated,
// the newest kCapacity cycles (exact, where SERVO_STATUS has windows' top 2).
class CycleParts {
 public:
  static constexpr int kCapacity = 1 << 16;  // 11 minutes at 100 Hz
  enum Part { kTotal, kDrain, kStep, kSend, kParts };
  CycleParts() {
    for (std::vector<float>& v : ms_) v.resize(kCapacity);
  }
  void Record(double total_ms, double drain_ms, double step_ms, double send_ms) {
    const size_t i = static_cast<size_t>(n_ % kCapacity);
    ms_[kTotal][i] = static_cast<float>(total_ms);
    ms_[kDrain][i] = static_cast<float>(drain_ms);
    ms_[kStep][i] = static_cast<float>(step_ms);
    ms_[kSend][i] = static_cast<float>(send_ms);
    ++n_;
  }
  std::string Describe() const {
    const size_t n = static_cast<size_t>(std::min<long long>(n_, kCapacity));
    if (n == 0) return "no cycle";
    auto quantiles = [n](std::vector<float> v) {
      v.resize(n);
      std::sort(v.begin(), v.end());
      auto at = [&v, n](double p) {  // nearest rank, as LoopStats
        const size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(n)));
        return v[std::min(n - 1, k == 0 ? 0 : k - 1)];
      };
      char s[96];
      std::snprintf(s, sizeof(s), "%.3f / %.3f / %.3f / %.3f", at(0.5), at(0.99), at(0.999), v[n - 1]);
      return std::string(s);
    };
    return "compute ms p50 / p99 / p99.9 / max over the last " + std::to_string(n) + " cycles: " +
           quantiles(ms_[kTotal]) + "; drain " + quantiles(ms_[kDrain]) + ", step " +
           quantiles(ms_[kStep]) + ", encode+send " + quantiles(ms_[kSend]);
  }

 private:
  std::vector<float> ms_[kParts];
  long long n_ = 0;
};

void TryRealtime() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    std::fprintf(stderr, "vsgrasp-controller: warning: mlockall not allowed (%s); memory may page\n",
                 std::strerror(errno));
  sched_param sp{};
  sp.sched_priority = 50;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
    std::fprintf(stderr,
                 "vsgrasp-controller: warning: SCHED_FIFO not allowed (%s); running at normal "
                 "priority\n",
                 std::strerror(errno));
}

double MonoMs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

timespec FromUtime(std::int64_t utime) {
  timespec ts;
  ts.tv_sec = utime / 1000000;
  ts.tv_nsec = (utime % 1000000) * 1000;
  return ts;
}

int Run(int argc, char** argv) {
  const Options opt = ParseOptions(argc, argv);
  ServoConfig config;
  config.rate_hz = opt.rate_hz;
  try {
    if (!opt.camera_file.empty()) config.camera = CameraFromYamlFile(opt.camera_file);
    if (!opt.handeye_file.empty()) config.ee_T_cam = EeTCamFromJsonFile(opt.handeye_file);
  } catch (const std::invalid_argument& e) {
    throw cli::CliError(e.what());
  }
  if (opt.config == "paper") {
    config.look_and_move.use_ransac = true;
    config.depth_from_desired_grasp = false;  // Z* = 25 cm, the reference's guess
  }
  config.depth_guess_scale = opt.depth_guess_scale;

  runtime::InstallStopHandlers();
  const std::vector<int> inherited_sockets = runtime::UdpmReceiveSockets(runtime::LcmUrl());
  std::unique_ptr<lcm::LCM> lcm = runtime::OpenLcm();
  runtime::HeartbeatPublisher heartbeat(lcm.get(), "CONTROLLER");
  runtime::Clock clock(lcm.get(), opt.sim_clock, "CONTROLLER");
  Publisher pub(lcm.get(), !opt.sim_clock, heartbeat.channel());
  TryRealtime();
  pub.Start();

  Inputs inputs(lcm.get(), &heartbeat, &config.camera);
  // Only the inputs reach this process: on udpm the kernel otherwise hands it every
  // camera image (921 KB at 30 Hz, copied twice by LCM's receive thread, which runs
  // at this process's real-time priority and so preempts the renderer) for LCM to
  // drop. Detections are 2-3 KB; 8 datagrams (520 KB) keep every image out.
  if (runtime::LcmUrl().rfind("udpm://", 0) == 0) {
    const std::string why = runtime::FilterUdpmReceive(runtime::LcmUrl(), Inputs::Channels(), 8, inherited_sockets);
    if (!why.empty()) std::fprintf(stderr, "vsgrasp-controller: receiving every message on the bus: %s\n", why.c_str());
  }
  ServoController controller(config);  // copies config: CAMERA_INFO updates reach the shell only
  LoopStats stats;
  CycleParts parts;
  vsgrasp_lcm::base_command_t base_msg{};
  vsgrasp_lcm::arm_command_t arm_msg{};
  vsgrasp_lcm::gripper_command_t gripper_msg{};
  vsgrasp_lcm::servo_status_t status_msg{};
  status_msg.failure_reason.reserve(kReasonCapacity);
  status_msg.phase_name.reserve(16);
  std::int64_t seq = 0, gripper_seq = 0;
  std::int64_t traced_image_utime = 0, traced_consumed_utime = 0;  // 0: no image yet

  const std::int64_t period_us = static_cast<std::int64_t>(std::llround(1e6 / opt.rate_hz));
  heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
  std::fprintf(stderr, "vsgrasp-controller: %.0f Hz on the %s clock, LCM %s\n", opt.rate_hz,
               opt.sim_clock ? "simulated" : "wall", runtime::LcmUrl().c_str());

  std::int64_t deadline = -1;
  while (!runtime::StopRequested()) {
    double lateness_ms = 0.0;
    if (opt.sim_clock) {
      // Wait for SIM_CLOCK, one message at a time, and compute at the tick
      // without draining further: a cycle then sees exactly the messages that
      // arrived before SIM_CLOCK N (simulator/README.md, "Reproducibility"), so
      // perception's detections published during tick N never land in tick N on
      // one run and N+10 on another. Ticks that carry no deadline are
      // acknowledged at once.
      if (runtime::HandleOne(*lcm, 20) < 0) break;
      const std::int64_t now = clock.NowUtime();
      if (now < 0) continue;
      if (deadline < 0) deadline = now;
      if (now < deadline) {
        clock.Acknowledge();
        heartbeat.Tick(now);
        continue;
      }
      lateness_ms = (now - deadline) * 1e-3;
    } else {
      if (deadline < 0) deadline = runtime::WallUtime() + period_us;
      const timespec ts = FromUtime(deadline);
      while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        if (runtime::StopRequested()) break;
      }
      lateness_ms = (runtime::WallUtime() - deadline) * 1e-3;
    }
    const double t0 = MonoMs();
    if (!opt.sim_clock && runtime::DrainLcm(*lcm) < 0) {
      std::fprintf(stderr, "vsgrasp-controller: LCM error\n");
      break;
    }
    const double t_drained = MonoMs();
    ControllerInputs& in = inputs.in;
    in.now_utime = clock.NowUtime();
    const ControllerOutputs& out = controller.Step(in);
    const double t_stepped = MonoMs();
    in.task.fresh = false;
    // Tracing (lcmtypes/README.md): the image behind the detections this cycle
    // was given, and the cycle that first took them in (traced_*).
    const bool traced_new = in.detections.image_utime > 0 && in.detections.image_utime != traced_image_utime;
    if (traced_new) {
      traced_consumed_utime = in.now_utime;
      traced_image_utime = in.detections.image_utime;
    }
    BaseCommandToLcm(out.base, in.now_utime, seq, &base_msg);
    base_msg.source_image_utime = traced_image_utime;
    pub.Publish(Publisher::kBase, base_msg);
    ArmCommandToLcm(out.arm, in.now_utime, seq, &arm_msg);
    arm_msg.source_image_utime = traced_image_utime;
    pub.Publish(Publisher::kArm, arm_msg);
    if (out.gripper.active) {
      GripperCommandToLcm(out.gripper, in.now_utime, gripper_seq++, &gripper_msg);
      pub.Publish(Publisher::kGripper, gripper_msg);
    }
    const double t_end = MonoMs();
    const double compute_ms = t_end - t0;
    parts.Record(compute_ms, t_drained - t0, t_stepped - t_drained, t_end - t_stepped);
    // An overrun: this cycle finished after the next deadline was due.
    const bool overrun = lateness_ms + compute_ms > period_us * 1e-3;
    stats.Record(compute_ms, lateness_ms, overrun, in.now_utime);
    const LoopStats::Summary summary = stats.Summarize();
    ServoStatusToLcm(out.status, summary, in.now_utime, &status_msg);
    status_msg.detection_image_utime = traced_image_utime;
    status_msg.detection_consumed_utime = traced_consumed_utime;
    pub.Publish(Publisher::kStatus, status_msg);
    heartbeat.SetLoopStats(summary.rate_hz, summary.overruns);
    if (const vsgrasp_lcm::heartbeat_t* hb = heartbeat.Due(in.now_utime)) pub.Publish(Publisher::kHeartbeat, *hb);
    ++seq;
    if (opt.sim_clock) clock.Acknowledge();
    // Next deadline on the grid; after a long stall skip the missed ones
    // rather than running a burst of late cycles.
    deadline += period_us;
    const std::int64_t now = clock.NowUtime();
    if (now - deadline > period_us) deadline = now + period_us - (now - deadline) % period_us;
  }

  // A final zero command: base stopped, arm modules at zero velocity.
  const std::int64_t now = clock.NowUtime();
  BaseCommandToLcm(BaseCommandOutput{BaseMode::kStop, 0.0, 0.0}, now, seq, &base_msg);
  pub.Publish(Publisher::kBase, base_msg);
  std::array<ArmModuleCommandOutput, 3> zero{};
  ArmCommandToLcm(zero, now, seq, &arm_msg);
  pub.Publish(Publisher::kArm, arm_msg);
  heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_STOPPING);
  pub.Publish(Publisher::kHeartbeat, *heartbeat.Due(now, true));
  pub.Close();  // the zero command is out before the ack and the exit
  if (opt.sim_clock) clock.Acknowledge();
  std::fprintf(stderr, "vsgrasp-controller: stopped after %lld cycles, %lld overruns%s\n",
               static_cast<long long>(stats.Summarize().cycles),
               static_cast<long long>(stats.Summarize().overruns), pub.Describe().c_str());
  std::fprintf(stderr, "vsgrasp-controller: %s\n", parts.Describe().c_str());
  return 0;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-controller", vsgrasp::Run, argc, argv); }
