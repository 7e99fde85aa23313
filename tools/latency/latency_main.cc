// vsgrasp-latency: runs the pipeline in real time and measures where its time
// goes (tools/latency/README.md explains every figure).
//
//   vsgrasp-latency [--seconds S] [--stress] [--json] [--out DIR] [--rate HZ]
//                   [--warmup S] [--object ID] [--normal-priority]
//                   [--sim-rt-priority P] [--perception-rt-priority P] [--hil]
//
//   --seconds S   measurement length after the warm-up (default 30).
//   --stress      a busy child process pinned to the last CPU, writing through a
//                 32 MiB buffer (CPU and memory-bandwidth load beside the pipeline).
//   --json        print only the JSON summary on stdout (progress goes to stderr).
//   --out DIR     where the CSVs, PNG and process logs go (default
//                 runs/latency/<UTC time>).
//   --rate HZ     controller rate (default 100, the shipped launch file's).
//   --warmup S    seconds of pipeline running before the measurement (default 3).
//   --object ID   the payload the controller is asked to fetch (default Wb1, the home
//                 scene's bottle; it must be an object of the scene, or the
//                 controller only searches), so it servos rather than idles.
//   --normal-priority  start the simulator and perception with --rt-priority 0
//                 (normal priority) instead of their default SCHED_FIFO 40 and
//                 30: for side-by-side comparisons.
//   --sim-rt-priority P, --perception-rt-priority P  pass --rt-priority P to
//                 that process instead (0: normal priority; keep P below 45,
//                 the harness's, or its stamps wait for that process).
//   --hil         hardware in the loop: the simulator answers M5 and ARCOS on two
//                 pseudo-terminals (--hil-arm, --hil-base) and vsgrasp-arm-driver
//                 and vsgrasp-base-driver stand between it and the controller;
//                 the base's command_published_to_applied then ends when the base
//                 driver wrote the command's bytes to the line.
//
// It starts vsgrasp-sim --realtime, vsgrasp-perception and vsgrasp-controller from
// its own bin/ folder, on $LCM_DEFAULT_URL or else a port of its own, (each after the previous
// one's RUNNING heartbeat), sends a FETCH task, listens on LCM, and pings an echo child of its own
// for the LCM floor on the same bus, with the sizes of the messages it hears. Exit codes: 0
// measured (targets are reported, not judged by the exit code), 1 the run failed
// (a process lost or never running, no data for a stage, another pipeline on the
// bus, interrupted), 2 bad arguments, 3 internal error.

#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/select.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/io/install_layout.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "tools/latency/latency_stats.h"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp::latency {
namespace {

using json = nlohmann::ordered_json;
using cli::CliError;
namespace ch = channels;

constexpr char kPing[] = "VSGRASP_LATENCY_PING";
constexpr char kPong[] = "VSGRASP_LATENCY_PONG";
constexpr int kLoopStatsWindow = 128;  // controller's LoopStats::kWindow (controller/lcm_convert.h)
// The launcher calls a process lost after 1 s without a heartbeat; on a loaded
// machine a live process can miss that, so the harness reports the gaps it saw
// and gives up on a process only after 3 s (or when it ends).
constexpr std::int64_t kLostAfterUs = 3000000;

// A run failure (exit 1): a lost process, no data, a busy bus.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The image-sized floor on ports of its own (FloorUrl). On the bus itself a
// 921 KB ping would be reassembled by perception too, and every image by the
// harness's and the echo's unfiltered sockets, at SCHED_FIFO 45, ahead of
// perception's receive thread (30): the observer's own load would sit inside
// the image transport it measures, and the floor's ping would meet one such
// receiver fewer.
constexpr int kImagePingPort = 1, kImagePongPort = 2;

std::unique_ptr<lcm::LCM> OpenLcmOn(const std::string& url) {
  auto l = std::make_unique<lcm::LCM>(url);
  if (!l->good()) throw std::runtime_error("cannot open LCM on " + url);
  return l;
}

struct Options {
  double seconds = 30, warmup_s = 3, rate_hz = 100;
  bool stress = false, json = false, echo = false, hil = false;
  int sim_rt_priority = -1, perception_rt_priority = -1;  // -1: the process's default
  std::string out_dir, object = "Wb1";
};

Options ParseOptions(int argc, char** argv) {
  Options o;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--seconds") {
      o.seconds = cli::ParseFiniteDouble(args.Value(), "--seconds");
      if (!(o.seconds >= 1 && o.seconds <= 3600)) throw CliError("--seconds must be in [1, 3600]");
    } else if (a == "--warmup") {
      o.warmup_s = cli::ParseFiniteDouble(args.Value(), "--warmup");
      if (!(o.warmup_s >= 0 && o.warmup_s <= 600)) throw CliError("--warmup must be in [0, 600]");
    } else if (a == "--rate") {
      o.rate_hz = cli::ParseFiniteDouble(args.Value(), "--rate");
      if (!(o.rate_hz >= 1 && o.rate_hz <= 2000)) throw CliError("--rate must be in [1, 2000] Hz");
    } else if (a == "--stress") {
      o.stress = true;
    } else if (a == "--hil") {
      o.hil = true;
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "--out") {
      o.out_dir = args.Value();
    } else if (a == "--object") {
      o.object = args.Value();
      if (o.object.size() != 3) throw CliError("--object: expected name + serial, e.g. Cu1");
    } else if (a == "--normal-priority") {
      o.sim_rt_priority = o.perception_rt_priority = 0;
    } else if (a == "--sim-rt-priority" || a == "--perception-rt-priority") {
      const double p = cli::ParseFiniteDouble(args.Value(), a);
      if (!(p >= 0 && p <= 99 && p == std::floor(p)))
        throw CliError(a + " must be a whole number in [0, 99]");
      (a == "--sim-rt-priority" ? o.sim_rt_priority : o.perception_rt_priority) =
          static_cast<int>(p);
    } else if (a == "--echo") {  // internal: the floor's echo child
      o.echo = true;
    } else if (a == "-h" || a == "--help") {
      std::printf(
          "usage: vsgrasp-latency [--seconds S] [--stress] [--json] [--out DIR] [--rate HZ]\n"
          "                       [--warmup S] [--object ID] [--normal-priority]\n"
          "                       [--sim-rt-priority P] [--perception-rt-priority P] [--hil]\n"
          "Runs sim, perception and controller in real time and reports per-stage latency\n"
          "percentiles, controller timing and the LCM floor (tools/latency/README.md).\n");
      std::exit(0);
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  return o;
}

void MakeDirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw RunError("cannot create " + path + ": " + ec.message());
}

std::string LoadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// The harness and its echo child listen at SCHED_FIFO 45: below the
// controller's 50, above the simulator's 40 and perception's 30 (their
// defaults in real time), so their own wake-ups stay out of what they
// measure: a harness below them would stamp a command only once perception's
// frame or llvmpipe's rasterizers let go of a core, and call that transport.
// They sleep nearly all the time (a few hundred short messages and 30 images a
// second: under 5 % of a core, the table's CPU line). Set
// before the LCM instances are opened: LCM's receive thread, which reads and
// stamps every datagram (lcm_udpm.c takes recv_utime when it reads one), inherits
// it. (Not with SCHED_RESET_ON_FORK, which resets every task the process
// creates, threads included: the receive threads would run at normal priority
// and a command wait for them behind the simulator's rendering, 3 ms at p99 on
// a quiet machine, 30-100 ms at load 10.) Children start at normal priority by
// NormalPriority() in the child instead. Returns false when not permitted (they
// then run at normal priority, and the table says so).
constexpr int kListenerPriority = 45;
bool TryListenerPriority() {
  sched_param sp{};
  sp.sched_priority = kListenerPriority;
  return sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
}

// In a forked child: back to SCHED_OTHER, so the pipeline runs as it would
// without the harness.
void NormalPriority() {
  sched_param sp{};
  sp.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &sp);
}

// The harness and the echo each receive on two lcm::LCM (two sockets, two LCM
// receive threads): `small` carries the short messages they time (commands,
// detections, statuses, heartbeats, the small pings and pongs) behind a kernel
// filter that drops every message of more than kSmallMaxFragments datagrams;
// `big` receives everything, for the images and the image-sized pings. On one
// socket a 49-byte command would wait behind the 921 KB images queued before it
// (three a ping: the simulator's, the ping, its echo). LCM 1.3 stamps a datagram
// when its receive thread reads it (lcm_udpm.c: its SO_TIMESTAMP control buffer
// exists only under MSG_EXT_HDR, which Linux lacks), so that wait would show as
// transport. The controller and the simulator filter their own sockets the same
// way, so this is what the pipeline's own subscribers see.
constexpr int kSmallMaxFragments = 8;

// Handles what has arrived on `small` first, then at most one message of `big`,
// until `ms` milliseconds have passed; a command is never handled behind an image.
void PumpTwo(lcm::LCM& small, lcm::LCM& big, int ms) {
  const std::int64_t end = runtime::WallUtime() + static_cast<std::int64_t>(ms) * 1000;
  const int fd_small = small.getFileno(), fd_big = big.getFileno();
  for (;;) {
    if (runtime::DrainLcm(small) < 0) throw std::runtime_error("LCM receive error");
    const std::int64_t left = end - runtime::WallUtime();
    if (left <= 0 || runtime::StopRequested()) return;
    fd_set fds;
    FD_ZERO(&fds);
    FD_SET(fd_small, &fds);
    FD_SET(fd_big, &fds);
    timeval tv{static_cast<time_t>(left / 1000000), static_cast<suseconds_t>(left % 1000000)};
    const int n = select(std::max(fd_small, fd_big) + 1, &fds, nullptr, nullptr, &tv);
    if (n < 0 && errno != EINTR)
      throw std::runtime_error(std::string("select: ") + std::strerror(errno));
    if (n > 0 && FD_ISSET(fd_big, &fds) && !FD_ISSET(fd_small, &fds) &&
        runtime::HandleOne(big, 0) < 0)
      throw std::runtime_error("LCM receive error");
  }
}

// The short-message LCM: subscribed first, then filtered (FilterUdpmReceive needs
// it to be this process's only receive socket on the URL besides `inherited`).
void FilterSmall(const std::vector<std::string>& channels, const std::vector<int>& inherited,
                 const char* who) {
  const std::string why =
      runtime::FilterUdpmReceive(runtime::LcmUrl(), channels, kSmallMaxFragments, inherited);
  if (!why.empty() && runtime::LcmUrl().rfind("udpm://", 0) == 0)
    std::fprintf(stderr, "vsgrasp-latency: %s: short messages not filtered (%s)\n", who,
                 why.c_str());
}

// ---------------------------------------------------------------------------
// Child processes.

struct Child {
  std::string name, log;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
};

pid_t SpawnProgram(const std::vector<std::string>& args, const std::string& out_path,
                   const std::string& err_path) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    NormalPriority();
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the harness
    FILE* out = std::fopen(out_path.c_str(), "w");
    FILE* err = std::fopen(err_path.c_str(), "w");
    if (out) dup2(fileno(out), 1);
    if (err) dup2(fileno(err), 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::fprintf(stderr, "exec %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  return pid;
}

// --stress: a busy loop on the last CPU, writing through a buffer larger than
// the caches so it also competes for memory bandwidth.
pid_t SpawnStress() {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    NormalPriority();
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<int>(std::max(0L, ncpu - 1)), &set);
    sched_setaffinity(0, sizeof set, &set);
    std::vector<unsigned char> buffer(32u << 20);
    for (unsigned char v = 0;; ++v) {
      for (size_t i = 0; i < buffer.size(); i += 64) buffer[i] = static_cast<unsigned char>(v + i);
    }
  }
  return pid;
}

std::string DescribeExit(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
  return "ended";
}

void StopChildren(std::vector<Child>* children) {
  for (Child& c : *children) {
    if (c.pid > 0 && !c.exited) kill(c.pid, SIGTERM);
  }
  const std::int64_t give_up = runtime::WallUtime() + 2000000;
  for (;;) {
    bool any = false;
    for (Child& c : *children) {
      if (c.pid <= 0 || c.exited) continue;
      if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
      } else {
        any = true;
      }
    }
    if (!any) return;
    if (runtime::WallUtime() > give_up) break;
    usleep(10000);
  }
  for (Child& c : *children) {
    if (c.pid > 0 && !c.exited) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &c.status, 0);
      c.exited = true;
    }
  }
}

// ---------------------------------------------------------------------------
// The floor's echo child: every ping goes straight back, byte for byte.

int RunEcho() {
  runtime::InstallStopHandlers();
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  TryListenerPriority();
  const std::vector<int> inherited = runtime::UdpmReceiveSockets(runtime::LcmUrl());
  auto small = runtime::OpenLcm();
  // A ping's first 8 bytes are its kind (Listener::Ping): 0 the image size, which
  // comes on the floor's ping port and goes back on its pong port (FloorUrl); the
  // short ones on the bus, behind the filter, as detections and commands travel.
  struct Echo {
    lcm::LCM* lcm;
    bool image_kind;
    void On(const lcm::ReceiveBuffer* rb, const std::string&) {
      if (rb->data_size < 8) return;
      std::int64_t kind;
      std::memcpy(&kind, rb->data, 8);
      if ((kind == 0) == image_kind) lcm->publish(kPong, rb->data, rb->data_size);
    }
  };
  auto pong =
      OpenLcmOn(FloorUrl(runtime::LcmUrl(), kImagePongPort));  // publish only: no receive socket
  Echo echo_small{small.get(), false}, echo_big{pong.get(), true};
  small->subscribe(kPing, &Echo::On, &echo_small);
  FilterSmall({kPing}, inherited, "echo");
  auto big = OpenLcmOn(FloorUrl(runtime::LcmUrl(), kImagePingPort));
  big->subscribe(kPing, &Echo::On, &echo_big);
  try {
    while (!runtime::StopRequested()) {
      PumpTwo(*small, *big, 200);
      if (getppid() == 1) break;
    }
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "vsgrasp-latency --echo: %s\n", e.what());
    return 1;
  }
  return 0;
}

// ---------------------------------------------------------------------------
// What the harness hears.

struct ServoSample {
  std::int64_t utime, cycles, overruns;
  double compute_max_ms, compute_p99_ms, lateness_max_ms, lateness_p99_ms;
};

struct FloorKind {
  const char* name;
  int size = 0;  // bytes on the wire (the message's encoded size)
  std::int64_t next_seq = 0;
  std::vector<double> rtt_ms;
};

class Listener {
 public:
  /// The short messages, on `small` (filtered to SmallChannels() by the caller).
  explicit Listener(lcm::LCM* small) : lcm_(small) {
    small->subscribe(ch::kMarkDetections, &Listener::OnDetections, this);
    small->subscribe(ch::kServoStatus, &Listener::OnServo, this);
    small->subscribe(ch::kBaseCommand, &Listener::OnCommand, this);
    small->subscribe(ch::kBaseStatus, &Listener::OnBase, this);
    for (const std::string& c : HeartbeatChannels())
      small->subscribe(c, &Listener::OnHeartbeat, this);
    small->subscribe(kPong, &Listener::OnPongSmall, this);
    floor_[0].name = "image";
    floor_[1].name = "detections";
    floor_[2].name = "command";
    floor_[0].size = 640 * 480 * 3 + 64;  // until the first image tells
    floor_[1].size = 200;
    floor_[2].size = 60;
  }

  static std::vector<std::string> HeartbeatChannels() {
    std::vector<std::string> v;
    for (const char* p : {"SIM", "PERCEPTION", "CONTROLLER", "ARM_DRIVER", "BASE_DRIVER"})
      v.push_back(std::string(ch::kHeartbeatPrefix) + p);
    return v;
  }
  static std::vector<std::string> SmallChannels() {
    std::vector<std::string> v = {ch::kMarkDetections, ch::kServoStatus, ch::kBaseCommand,
                                  ch::kBaseStatus, kPong};
    for (const std::string& c : HeartbeatChannels()) v.push_back(c);
    return v;
  }
  /// Until the measurement: an unfiltered socket on the bus for the images (their
  /// encoded size, for the floor's pings) and any HEARTBEAT_* (for the busy-bus
  /// check: the filter passes only ours). Closed when the measurement starts, so
  /// the harness takes no image while it measures.
  void AttachBus(lcm::LCM* bus) {
    bus->subscribe(ch::kCameraImage, &Listener::OnImage, this);
    bus->subscribe("HEARTBEAT_.*", &Listener::OnAnyHeartbeat, this);
  }
  /// The image-sized pongs, on the floor's pong port.
  void AttachPong(lcm::LCM* pong) { pong->subscribe(kPong, &Listener::OnPongBig, this); }

  TraceJoiner joiner;
  std::vector<ServoSample> servo;
  std::map<std::string, std::int64_t> last_heartbeat_rx;  // process -> harness time
  std::map<std::string, double> max_heartbeat_gap_s;      // during the measurement
  std::map<std::string, vsgrasp_lcm::heartbeat_t> heartbeats;
  std::map<std::string, vsgrasp_lcm::heartbeat_t> heard_on_bus;  // any HEARTBEAT_*
  std::int64_t images = 0, detections = 0, commands = 0, image_seq_gaps = 0;
  std::int64_t perception_skipped = 0;
  std::int64_t last_task_id = 0;
  FloorKind floor_[3];

  /// Where the image-sized pings go (the floor's ping port; publish only).
  void SetImagePingLcm(lcm::LCM* l) { image_ping_lcm_ = l; }

  void Ping(int kind) {
    FloorKind& k = floor_[kind];
    std::vector<std::uint8_t> buf(static_cast<size_t>(std::max(k.size, 24)), 0);
    const std::int64_t seq = k.next_seq++;
    std::int64_t kind64 = kind;
    std::memcpy(buf.data(), &kind64, 8);
    std::memcpy(buf.data() + 16, &seq, 8);
    const std::int64_t now = runtime::WallUtime();
    std::memcpy(buf.data() + 8, &now, 8);
    lcm::LCM* out = kind == 0 && image_ping_lcm_ != nullptr ? image_ping_lcm_ : lcm_;
    out->publish(kPing, buf.data(), static_cast<unsigned>(buf.size()));
  }

 private:
  static std::int64_t BigEndian64(const std::uint8_t* p) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
    return static_cast<std::int64_t>(v);
  }
  // Raw: only the header (8-byte type hash, utime, seq) is read, so the harness
  // does not copy 0.9 MB per frame beside the pipeline.
  void OnImage(const lcm::ReceiveBuffer* rb, const std::string&) {
    const std::int64_t rx = runtime::WallUtime();
    if (rb->data_size < 24) return;
    const auto* p = static_cast<const std::uint8_t*>(rb->data);
    const std::int64_t utime = BigEndian64(p + 8), seq = BigEndian64(p + 16);
    if (last_image_seq_ >= 0 && seq > last_image_seq_ + 1)
      image_seq_gaps += seq - last_image_seq_ - 1;
    last_image_seq_ = seq;
    floor_[0].size = static_cast<int>(rb->data_size);
    ++images;
    joiner.OnImage(utime, seq, rx, rb->recv_utime);
  }
  void OnDetections(const lcm::ReceiveBuffer* rb, const std::string&,
                    const vsgrasp_lcm::mark_detections_t* m) {
    const std::int64_t rx = runtime::WallUtime();
    floor_[1].size = static_cast<int>(rb->data_size);
    ++detections;
    perception_skipped += m->frames_skipped;
    joiner.OnDetections(m->image_utime, m->image_seq, m->receive_utime, m->utime, rx);
  }
  void OnServo(const lcm::ReceiveBuffer*, const std::string&,
               const vsgrasp_lcm::servo_status_t* m) {
    last_task_id = m->task_id;
    joiner.OnServoStatus(m->detection_image_utime, m->detection_consumed_utime);
    servo.push_back({m->utime, m->cycles, m->overruns, m->compute_ms_max, m->compute_ms_p99,
                     m->lateness_ms_max, m->lateness_ms_p99});
  }
  void OnCommand(const lcm::ReceiveBuffer* rb, const std::string&,
                 const vsgrasp_lcm::base_command_t* m) {
    const std::int64_t rx = runtime::WallUtime();
    floor_[2].size = static_cast<int>(rb->data_size);
    ++commands;
    joiner.OnCommand(m->utime, m->seq, m->source_image_utime, rx, rb->recv_utime);
  }
  void OnBase(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::base_status_t* m) {
    joiner.OnBaseStatus(m->last_command_utime, m->last_command_applied_utime,
                        m->last_command_source_image_utime);
  }
  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::heartbeat_t* m) {
    const std::int64_t now = runtime::WallUtime();
    auto it = last_heartbeat_rx.find(m->process);
    if (measuring && it != last_heartbeat_rx.end())
      max_heartbeat_gap_s[m->process] =
          std::max(max_heartbeat_gap_s[m->process], (now - it->second) * 1e-6);
    last_heartbeat_rx[m->process] = now;
    heartbeats[m->process] = *m;
  }
  void OnAnyHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                      const vsgrasp_lcm::heartbeat_t* m) {
    heard_on_bus[m->process] = *m;
  }
  // Kind 0 (the image size) arrives on `big` only; the others on both, taken from `small`.
  void OnPongSmall(const lcm::ReceiveBuffer* rb, const std::string&) { OnPong(rb, false); }
  void OnPongBig(const lcm::ReceiveBuffer* rb, const std::string&) { OnPong(rb, true); }
  void OnPong(const lcm::ReceiveBuffer* rb, bool big) {
    const std::int64_t rx = runtime::WallUtime();
    if (rb->data_size < 24) return;
    std::int64_t kind, sent;
    std::memcpy(&kind, rb->data, 8);
    std::memcpy(&sent, static_cast<const std::uint8_t*>(rb->data) + 8, 8);
    if (kind < 0 || kind > 2 || sent <= 0 || (kind == 0) != big) return;
    if (measuring) floor_[kind].rtt_ms.push_back((rx - sent) * 1e-3);
  }

  lcm::LCM* lcm_;
  lcm::LCM* image_ping_lcm_ = nullptr;
  std::int64_t last_image_seq_ = -1;

 public:
  bool measuring = false;
};

// ---------------------------------------------------------------------------
// The run.

struct Run {
  const Options& opt;
  std::string out_dir, bin;
  std::unique_ptr<lcm::LCM> lcm;       // short messages (filtered)
  std::unique_ptr<lcm::LCM> bus_lcm;   // unfiltered on the bus, until the measurement (AttachBus)
  std::unique_ptr<lcm::LCM> pong_lcm;  // the image-sized pongs (FloorUrl)
  std::unique_ptr<lcm::LCM> ping_lcm;  // the image-sized pings, publish only
  std::int64_t frames_published = 0, frame_seq_gaps = 0;  // in the window, from the frame log
  std::unique_ptr<Listener> listen;
  std::vector<Child> children;
  std::string load_before, load_after;
  std::int64_t window_from = 0, window_to = 0;
  json sim_summary;
  bool realtime_listener = false;
  // CPU seconds (user + system, all threads) of each child at the start and the
  // end of the measurement, for the table's CPU line: what runs at SCHED_FIFO
  // must sleep most of the time.
  std::map<std::string, double> cpu_from, cpu_to;
  double harness_cpu_from = -1, harness_cpu_share = 0, cpu_window_s = 0;
  std::int64_t cpu_from_utime = 0;
  static double ProcessCpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
  }
  std::map<std::string, double> ChildCpuSeconds() const {
    std::map<std::string, double> out;
    const double tick_s = 1.0 / static_cast<double>(sysconf(_SC_CLK_TCK));
    for (const Child& c : children) {
      if (c.pid <= 0 || c.exited) continue;
      std::ifstream f("/proc/" + std::to_string(c.pid) + "/stat");
      std::string stat((std::istreambuf_iterator<char>(f)), {});
      const size_t paren = stat.rfind(')');  // the name may hold spaces
      if (paren == std::string::npos) continue;
      std::istringstream rest(stat.substr(paren + 2));
      std::string field;
      double utime = 0, stime = 0;
      for (int i = 3; i <= 15 && rest >> field; ++i) {  // fields 14 and 15: utime, stime
        if (i == 14) utime = std::atof(field.c_str());
        if (i == 15) stime = std::atof(field.c_str());
      }
      out[c.name] = (utime + stime) * tick_s;
    }
    return out;
  }

  explicit Run(const Options& o) : opt(o) {}

  void Log(const std::string& s) const { std::fprintf(stderr, "vsgrasp-latency: %s\n", s.c_str()); }

  Child& Start(const std::string& name, std::vector<std::string> args) {
    Child c;
    c.name = name;
    c.log = out_dir + "/" + name + ".log";
    c.pid = SpawnProgram(args, out_dir + "/" + name + ".out", c.log);
    children.push_back(c);
    return children.back();
  }

  // Throws RunError when a child ended or a heartbeat went silent.
  void CheckAlive(bool heartbeats) {
    for (Child& c : children) {
      if (c.pid <= 0 || c.exited) continue;
      if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
        throw RunError("lost process " + c.name + " (" + DescribeExit(c.status) + "); see " +
                       c.log);
      }
    }
    if (!heartbeats) return;
    const std::int64_t now = runtime::WallUtime();
    std::vector<std::string> watched = {"SIM", "PERCEPTION", "CONTROLLER"};
    if (opt.hil) watched.insert(watched.end(), {"ARM_DRIVER", "BASE_DRIVER"});
    for (const std::string& p : watched) {
      auto it = listen->last_heartbeat_rx.find(p);
      if (it == listen->last_heartbeat_rx.end() || now - it->second > kLostAfterUs)
        throw RunError("lost process: no HEARTBEAT_" + p + " for over " +
                       std::to_string(kLostAfterUs / 1000000) + " s");
    }
  }

  void Pump(int ms) {
    try {
      PumpTwo(*lcm, bus_lcm ? *bus_lcm : *pong_lcm, ms);
    } catch (const std::runtime_error& e) {
      throw RunError(e.what());
    }
    if (runtime::StopRequested()) throw RunError("interrupted");
  }

  void WaitRunning(const std::string& process, double timeout_s) {
    const std::int64_t give_up = runtime::WallUtime() + static_cast<std::int64_t>(timeout_s * 1e6);
    while (runtime::WallUtime() < give_up) {
      Pump(50);
      CheckAlive(false);
      auto it = listen->heartbeats.find(process);
      if (it != listen->heartbeats.end() &&
          it->second.state == vsgrasp_lcm::heartbeat_t::STATE_RUNNING)
        return;
    }
    throw RunError(process + " never reported RUNNING within " + std::to_string(int(timeout_s)) +
                   " s; see " + out_dir);
  }

  void Execute() {
    bin = vsgrasp::io::ExecutableDir();
    realtime_listener = TryListenerPriority();
    const std::vector<int> inherited = runtime::UdpmReceiveSockets(runtime::LcmUrl());
    lcm = runtime::OpenLcm();
    listen = std::make_unique<Listener>(lcm.get());
    FilterSmall(Listener::SmallChannels(), inherited, "harness");
    bus_lcm = runtime::OpenLcm();
    listen->AttachBus(bus_lcm.get());
    pong_lcm = OpenLcmOn(FloorUrl(runtime::LcmUrl(), kImagePongPort));
    listen->AttachPong(pong_lcm.get());
    ping_lcm = OpenLcmOn(FloorUrl(runtime::LcmUrl(), kImagePingPort));
    listen->SetImagePingLcm(ping_lcm.get());
    // Another pipeline on this bus would mix its messages into the join.
    for (int i = 0; i < 8; ++i) Pump(100);
    for (const auto& [p, hb] : listen->heard_on_bus) {
      throw RunError("another vsgrasp process is running on " + runtime::LcmUrl() +
                     " (heard HEARTBEAT_" + p + " from pid " + std::to_string(hb.pid) +
                     "); stop it, or set LCM_DEFAULT_URL to another group/port for both");
    }
    MakeDirs(out_dir);
    load_before = LoadAverage();
    Log("load average " + load_before + "; LCM " + runtime::LcmUrl() + "; output in " + out_dir);

    const double total_s = opt.warmup_s + opt.seconds + 2.0;
    Start("echo", {bin + "/vsgrasp-latency", "--echo"});
    if (opt.stress) {
      Child c;
      c.name = "stress";
      c.log = "(none)";
      c.pid = SpawnStress();
      children.push_back(c);
    }
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g", opt.rate_hz);
    char duration[32];
    // The simulator's own end is a backstop; the harness stops it first.
    std::snprintf(duration, sizeof duration, "%.0f", total_s + 90);
    std::vector<std::string> sim_args = {bin + "/vsgrasp-sim", "--realtime",
                                         "--duration",         duration,
                                         "--frame-log",        out_dir + "/sim_frames.csv"};
    std::vector<std::string> perception_args = {bin + "/vsgrasp-perception"};
    if (opt.sim_rt_priority >= 0)
      sim_args.insert(sim_args.end(), {"--rt-priority", std::to_string(opt.sim_rt_priority)});
    if (opt.perception_rt_priority >= 0)
      perception_args.insert(perception_args.end(),
                             {"--rt-priority", std::to_string(opt.perception_rt_priority)});
    if (opt.hil) {
      sim_args.insert(sim_args.end(),
                      {"--hil-arm", out_dir + "/arm.pty", "--hil-base", out_dir + "/base.pty"});
    }
    Start("sim", sim_args);
    WaitRunning("SIM", 90);
    if (opt.hil) {  // the drivers, between the simulator's lines and the controller
      Start("arm_driver", {bin + "/vsgrasp-arm-driver", "--can", "slcan:" + out_dir + "/arm.pty"});
      WaitRunning("ARM_DRIVER", 30);
      Start("base_driver", {bin + "/vsgrasp-base-driver", "--port", out_dir + "/base.pty"});
      WaitRunning("BASE_DRIVER", 30);
    }
    Start("perception", perception_args);
    WaitRunning("PERCEPTION", 30);
    Start("controller", {bin + "/vsgrasp-controller", "--rate", rate});
    WaitRunning("CONTROLLER", 30);
    Log("pipeline running; fetching " + opt.object);

    // A task, so the controller servos on the detections and drives the base.
    std::int64_t next_task = 0;
    const std::int64_t start = runtime::WallUtime();
    const std::int64_t measure_from = start + static_cast<std::int64_t>(opt.warmup_s * 1e6);
    const std::int64_t measure_to = measure_from + static_cast<std::int64_t>(opt.seconds * 1e6);
    const std::int64_t end = measure_to + 1000000;  // let the window's last traces complete
    std::int64_t next_ping = measure_from;
    int ping_kind = 0;
    // Pings 1/30 to 1/10 s apart (15 a second on average, 5 of each size): a
    // fixed 1/15 s is exactly two camera frames, so every ping of a kind met the
    // pipeline at the same point of its frame cycle, and the floor sampled one
    // phase of the image traffic while the transports it is compared with sample all.
    std::mt19937 ping_rng(12345);
    std::uniform_int_distribution<std::int64_t> ping_gap_us(1000000 / 30, 1000000 / 10);
    while (runtime::WallUtime() < end) {
      Pump(2);
      const std::int64_t now = runtime::WallUtime();
      if (listen->last_task_id != 1 && now >= next_task) {
        if (now - start > 5000000) throw RunError("the controller never took the FETCH task");
        vsgrasp_lcm::task_request_t task{};
        task.utime = now;
        task.task_id = 1;
        task.action = vsgrasp_lcm::task_request_t::ACTION_FETCH;
        task.object_name = opt.object.substr(0, 2);
        task.object_serial = opt.object[2];
        lcm->publish(ch::kTaskRequest, &task);
        next_task = now + 500000;
      }
      listen->measuring = now >= measure_from && now < measure_to;
      if (listen->measuring && bus_lcm) {
        if (listen->images == 0) throw RunError("the harness heard no image during the warm-up");
        bus_lcm.reset();  // from now on perception is the images' only receiver
      }
      if (listen->measuring && cpu_from.empty()) {
        cpu_from = ChildCpuSeconds();
        harness_cpu_from = ProcessCpuSeconds();
        cpu_from_utime = now;
      } else if (!listen->measuring && !cpu_from.empty() && cpu_to.empty()) {
        cpu_to = ChildCpuSeconds();
        cpu_window_s = (now - cpu_from_utime) * 1e-6;
        harness_cpu_share = (ProcessCpuSeconds() - harness_cpu_from) / cpu_window_s;
      }
      // The floor: one ping every 1/15 s, the three sizes in turn (5 Hz each).
      if (listen->measuring && now >= next_ping) {
        listen->Ping(ping_kind);
        ping_kind = (ping_kind + 1) % 3;
        next_ping += ping_gap_us(ping_rng);
      }
      CheckAlive(now > start + 1000000);
    }
    listen->measuring = false;
    window_from = measure_from;
    window_to = measure_to;
    load_after = LoadAverage();
    StopChildren(&children);
    std::ifstream sim_out(out_dir + "/sim.out");
    std::string line, last;
    while (std::getline(sim_out, line)) {
      if (!line.empty() && line[0] == '{') last = line;
    }
    if (!last.empty()) sim_summary = json::parse(last, nullptr, false);
    ReadSimFrames(out_dir + "/sim_frames.csv");
  }

  // The simulator's --frame-log: when each frame was rendered and published.
  void ReadSimFrames(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    long long last_seq = -1;
    std::getline(f, line);  // header
    while (std::getline(f, line)) {
      long long v[6];
      if (std::sscanf(line.c_str(), "%lld,%lld,%lld,%lld,%lld,%lld", &v[0], &v[1], &v[2], &v[3],
                      &v[4], &v[5]) != 6)
        continue;
      listen->joiner.OnSimFrame(v[1], v[0], v[2], v[3], v[4], v[5]);
      if (v[1] < window_from || v[1] > window_to) continue;
      if (frames_published > 0 && v[0] > last_seq + 1) frame_seq_gaps += v[0] - last_seq - 1;
      last_seq = v[0];
      ++frames_published;
    }
  }
};

// ---------------------------------------------------------------------------
// Results.

struct Results {
  std::map<std::string, Percentiles> stages;
  std::map<std::string, Percentiles> floor_rtt;
  Percentiles compute, lateness;
  double overrun_fraction = 0;
  std::int64_t cycles = 0, overruns = 0, servo_missed = 0;
};

json StageJson(const Percentiles& p) {
  return {{"p50_ms", p.p50_ms}, {"p90_ms", p.p90_ms}, {"p99_ms", p.p99_ms}, {"max_ms", p.max_ms}};
}

void WriteCsv(const Run& run, const std::vector<CycleBound>& compute,
              const std::vector<CycleBound>& lateness) {
  auto ms = [](std::int64_t a, std::int64_t b) -> std::string {
    if (a <= 0 || b <= 0) return "";
    char s[32];
    std::snprintf(s, sizeof s, "%.3f", (a - b) * 1e-3);
    return s;
  };
  {
    std::ofstream f(run.out_dir + "/images.csv");
    f << "seq,capture_utime," << kCaptureToPerceptionRx << "," << kPerceptionDetect << ","
      << kDetectionTransport << "," << kDetectionToController << "," << kControllerToCommand << ","
      << kCaptureToCommand << "," << kCaptureToApplied << "," << kCaptureToRenderStart << ","
      << kRender << "," << kImagePublish << "," << kImageTransport << "\n";
    for (const ImageTrace& t : run.listen->joiner.Images()) {
      f << t.seq << "," << t.capture_utime << "," << ms(t.perception_rx_utime, t.capture_utime)
        << "," << ms(t.detection_pub_utime, t.perception_rx_utime) << ","
        << ms(t.detection_rx_utime, t.detection_pub_utime) << ","
        << ms(t.consumed_utime, t.detection_pub_utime) << ","
        << ms(t.command_pub_utime, t.consumed_utime) << ","
        << ms(t.command_pub_utime, t.capture_utime) << "," << ms(t.applied_utime, t.capture_utime)
        << "," << ms(t.render_start_utime, t.capture_utime) << ","
        << ms(t.render_end_utime, t.render_start_utime) << ","
        << ms(t.publish_end_utime, t.publish_start_utime) << ","
        << ms(t.perception_rx_utime, t.publish_start_utime) << "\n";
    }
  }
  {
    std::ofstream f(run.out_dir + "/commands.csv");
    f << "utime,source_image_utime," << kCommandTransport << "," << kCommandToApplied
      << ",rx_minus_recv_stamp\n";
    for (const CommandTrace& c : run.listen->joiner.Commands()) {
      f << c.utime << "," << c.source_image_utime << "," << ms(c.rx_utime, c.utime) << ","
        << ms(c.applied_utime, c.utime) << "," << ms(c.rx_utime, c.recv_utime) << "\n";
    }
  }
  {
    std::ofstream f(run.out_dir + "/controller.csv");
    f << "cycle,compute_ms_bound,lateness_ms_bound\n";
    std::map<std::int64_t, double> late;
    for (const CycleBound& b : lateness) late[b.cycle] = b.bound_ms;
    for (const CycleBound& b : compute) {
      f << b.cycle << "," << b.bound_ms << ",";
      if (late.count(b.cycle)) f << late[b.cycle];
      f << "\n";
    }
  }
  {
    std::ofstream f(run.out_dir + "/floor.csv");
    f << "kind,bytes,rtt_ms\n";
    for (const FloorKind& k : run.listen->floor_) {
      for (double v : k.rtt_ms) f << k.name << "," << k.size << "," << v << "\n";
    }
  }
}

Results Analyse(const Run& run, std::vector<CycleBound>* compute_bounds,
                std::vector<CycleBound>* lateness_bounds) {
  Listener& L = *run.listen;
  Results r;
  L.joiner.SetWindow(run.window_from, run.window_to);
  // Controller: the messages in the window.
  std::vector<std::int64_t> cycles;
  std::vector<double> cmax, c2, lmax, l2;
  const ServoSample *first = nullptr, *last = nullptr;
  for (const ServoSample& s : L.servo) {
    if (s.utime < run.window_from || s.utime > run.window_to) continue;
    if (!first) first = &s;
    last = &s;
    cycles.push_back(s.cycles);
    cmax.push_back(s.compute_max_ms);
    c2.push_back(s.compute_p99_ms);  // of 128: the second largest
    lmax.push_back(s.lateness_max_ms);
    l2.push_back(s.lateness_p99_ms);
  }
  if (!first || last->cycles <= first->cycles)
    throw RunError("no data: no SERVO_STATUS in the measurement window");
  r.cycles = last->cycles - first->cycles;
  r.overruns = last->overruns - first->overruns;
  r.overrun_fraction = static_cast<double>(r.overruns) / static_cast<double>(r.cycles);
  r.servo_missed = r.cycles + 1 - static_cast<std::int64_t>(cycles.size());
  *compute_bounds = CycleBoundsFromWindows(cycles, cmax, c2, kLoopStatsWindow);
  *lateness_bounds = CycleBoundsFromWindows(cycles, lmax, l2, kLoopStatsWindow);
  // Only cycles the window's messages fully cover (the first window reaches back
  // before the measurement).
  auto values = [&](const std::vector<CycleBound>& b) {
    std::vector<double> v;
    for (const CycleBound& x : b) {
      if (x.cycle > first->cycles) v.push_back(x.bound_ms);
    }
    return v;
  };
  auto c = Summarize(values(*compute_bounds));
  auto l = Summarize(values(*lateness_bounds));
  if (!c || !l) throw RunError("no data: controller timing");
  r.compute = *c;
  std::map<std::int64_t, double> bound_by_cycle;
  for (const CycleBound& b : *compute_bounds) bound_by_cycle[b.cycle] = b.bound_ms;
  L.joiner.SetComputeBounds(bound_by_cycle);
  r.lateness = *l;
  r.stages["controller_cycle_compute"] = r.compute;
  r.stages["controller_wakeup_lateness"] = r.lateness;

  const auto samples = L.joiner.StageSamples();
  const char* required[] = {
      kCaptureToPerceptionRx, kPerceptionDetect, kDetectionToController, kControllerToCommand,
      kCommandToApplied,      kCaptureToCommand, kDetectionTransport,    kCommandTransport,
      kCaptureToRenderStart,  kRender,           kImagePublish,          kImageTransport};
  const char* why[] = {
      "no detections of images captured in the window",
      "no detections of images captured in the window",
      "the controller reported no detection it consumed (servo_status_t."
      "detection_consumed_utime)",
      "no BASE_COMMAND named a consumed image (source_image_utime)",
      "the base never reported applying a command (motors off? "
      "base_status_t.last_command_applied_utime)",
      "no BASE_COMMAND named an image captured in the window",
      "the harness heard no detections",
      "the harness heard no commands",
      "the simulator's --frame-log (sim_frames.csv) has no frame captured in the window",
      "the simulator's --frame-log (sim_frames.csv) has no frame captured in the window",
      "the simulator's --frame-log (sim_frames.csv) has no frame captured in the window",
      "no frame of the simulator's --frame-log was received by perception"};
  for (size_t i = 0; i < std::size(required); ++i) {
    auto it = samples.find(required[i]);
    std::optional<Percentiles> p;
    if (it != samples.end()) p = Summarize(it->second);
    if (!p) throw RunError(std::string("no data for stage ") + required[i] + ": " + why[i]);
    r.stages[required[i]] = *p;
  }
  // The harness takes no image while it measures (Listener::AttachBus): the two
  // stages timed by its own receipt of an image have samples only from tests.
  for (const char* optional_stage :
       {kCaptureToApplied, kImageDeliveredToCommand, kCaptureToImageOnBus}) {
    auto it = samples.find(optional_stage);
    if (it == samples.end()) continue;
    if (auto p = Summarize(it->second)) r.stages[optional_stage] = *p;
  }

  for (const FloorKind& k : L.floor_) {
    auto p = Summarize(k.rtt_ms);
    if (!p || p->n < 10)
      throw RunError(std::string("no data: too few floor round trips for ") + k.name +
                     " (the echo child did not answer)");
    r.floor_rtt[k.name] = *p;
  }
  return r;
}

json ToJson(const Results& r) {
  json j;
  json stages = json::object();
  for (const auto& [name, p] : r.stages) {
    if (name == kCaptureToCommand) continue;
    stages[name] = StageJson(p);
  }
  j["stages"] = stages;
  const Percentiles& e = r.stages.at(kCaptureToCommand);
  j["end_to_end"] = {{"p50_ms", e.p50_ms}, {"p99_ms", e.p99_ms}, {"max_ms", e.max_ms}};
  json floor = json::object();
  for (const auto& [name, p] : r.floor_rtt)
    floor[name] = {{"p50_ms", p.p50_ms}, {"p99_ms", p.p99_ms}};
  j["floor"] = floor;
  j["overrun_fraction"] = r.overrun_fraction;
  return j;
}

void PrintTable(const Run& run, const Results& r) {
  const Listener& L = *run.listen;
  std::printf("vsgrasp-latency: %.0f s at %g Hz%s%s, load average %s (before) / %s (after)\n",
              run.opt.seconds, run.opt.rate_hz, run.opt.stress ? ", --stress" : "",
              run.opt.hil ? ", --hil (through vsgrasp-arm-driver and vsgrasp-base-driver)" : "",
              run.load_before.c_str(), run.load_after.c_str());
  auto prio = [](int p, int default_p) {
    if (p < 0) p = default_p;
    return p == 0 ? std::string("normal") : std::to_string(p);
  };
  std::printf(
      "harness and echo at %s (controller 50, perception %s, sim %s); short messages on a socket "
      "of their "
      "own, no image taken while measuring, image-sized floor on ports +1/+2\n",
      run.realtime_listener ? "SCHED_FIFO 45" : "normal priority (SCHED_FIFO not permitted)",
      prio(run.opt.perception_rt_priority, 30).c_str(), prio(run.opt.sim_rt_priority, 40).c_str());
  std::printf("CPU while measuring, share of one core:");
  for (const auto& [name, to] : run.cpu_to) {
    auto from = run.cpu_from.find(name);
    if (from != run.cpu_from.end() && run.cpu_window_s > 0)
      std::printf(" %s %.3f", name.c_str(), (to - from->second) / run.cpu_window_s);
  }
  std::printf(" (harness itself %.3f)\n", run.harness_cpu_share);
  std::printf(
      "images published %lld (frame log; seq gaps %lld), perception skipped %lld stale, detections "
      "%lld, "
      "commands %lld\n\n",
      static_cast<long long>(run.frames_published), static_cast<long long>(run.frame_seq_gaps),
      static_cast<long long>(L.perception_skipped), static_cast<long long>(L.detections),
      static_cast<long long>(L.commands));
  std::printf("longest heartbeat gap while measuring (the launcher calls > 1 s lost):");
  for (const auto& [p, gap] : L.max_heartbeat_gap_s) std::printf(" %s %.2f s", p.c_str(), gap);
  std::printf("\n");
  auto row = [](const std::string& name, const Percentiles& p) {
    std::printf("%-40s %6lld %8.3f %8.3f %8.3f %8.3f %8.3f\n", name.c_str(),
                static_cast<long long>(p.n), p.p50_ms, p.p90_ms, p.p99_ms, p.p999_ms, p.max_ms);
  };
  std::printf("%-40s %6s %8s %8s %8s %8s %8s\n", "stage (ms)", "n", "p50", "p90", "p99", "p99.9",
              "max");
  for (const char* s : {kCaptureToPerceptionRx, kPerceptionDetect, kDetectionToController,
                        kControllerToCommand, kCommandToApplied}) {
    row(s, r.stages.at(s));
  }
  std::printf("-- end to end\n");
  row(kCaptureToCommand, r.stages.at(kCaptureToCommand));
  if (r.stages.count(kCaptureToApplied)) row(kCaptureToApplied, r.stages.at(kCaptureToApplied));
  std::printf("-- inside the stages\n");
  if (r.stages.count(kCaptureToImageOnBus))
    row(kCaptureToImageOnBus, r.stages.at(kCaptureToImageOnBus));
  row(kCaptureToRenderStart, r.stages.at(kCaptureToRenderStart));
  row(kRender, r.stages.at(kRender));
  row(kImagePublish, r.stages.at(kImagePublish));
  row(kImageTransport, r.stages.at(kImageTransport));
  if (r.stages.count(kImageDeliveredToCommand))
    row(kImageDeliveredToCommand, r.stages.at(kImageDeliveredToCommand));
  row(kDetectionTransport, r.stages.at(kDetectionTransport));
  row(kCommandTransport, r.stages.at(kCommandTransport));
  std::printf("-- controller, per cycle (upper bounds from SERVO_STATUS window top-2)\n");
  row("controller_cycle_compute", r.compute);
  row("controller_wakeup_lateness", r.lateness);
  std::printf(
      "cycles %lld, overruns %lld (fraction %.5f), SERVO_STATUS missed by the harness %lld\n",
      static_cast<long long>(r.cycles), static_cast<long long>(r.overruns), r.overrun_fraction,
      static_cast<long long>(r.servo_missed));
  std::printf("-- floor: LCM round trip on the same bus, same sizes\n");
  for (const FloorKind& k : L.floor_) {
    const Percentiles& p = r.floor_rtt.at(k.name);
    std::printf("%-40s %6lld %8.3f %8.3f %8.3f %8.3f %8.3f   (%d bytes)\n",
                (std::string("floor_rtt_") + k.name).c_str(), static_cast<long long>(p.n), p.p50_ms,
                p.p90_ms, p.p99_ms, p.p999_ms, p.max_ms, k.size);
  }
  if (run.sim_summary.is_object() && run.sim_summary.contains("frame_delay_ms")) {
    const auto& d = run.sim_summary["frame_delay_ms"];
    std::printf(
        "-- simulator's own summary (whole run): capture to image published p50 %.3f p99 %.3f "
        "max %.3f ms; late frames %s, skipped %s, render share %.2f\n",
        d.value("p50", 0.0), d.value("p99", 0.0), d.value("max", 0.0),
        run.sim_summary.value("late_frames", json(0)).dump().c_str(),
        run.sim_summary.value("frames_skipped", json(0)).dump().c_str(),
        run.sim_summary.value("render_share", 0.0));
  }

  // Targets (tools/latency/README.md, "Targets").
  std::printf("\n-- targets\n");
  const Percentiles& e = r.stages.at(kCaptureToCommand);
  std::printf("capture to command published p99 %.3f ms <= 15 ms: %s\n", e.p99_ms,
              e.p99_ms <= 15 ? "MET" : "MISSED");
  auto transport = [&](const char* stage, const char* kind) {
    const Percentiles& t = r.stages.at(stage);
    const Percentiles& f = r.floor_rtt.at(kind);
    // One way on the floor is half its round trip.
    const double p50 = t.p50_ms / (f.p50_ms / 2), p99 = t.p99_ms / (f.p99_ms / 2);
    std::printf("%s: p50 %.3f ms = %.2fx one-way floor, p99 %.3f ms = %.2fx: %s\n", stage, t.p50_ms,
                p50, t.p99_ms, p99, (p50 <= 2 && p99 <= 2) ? "MET (<= 2x)" : "MISSED (> 2x)");
  };
  transport(kDetectionTransport, "detections");
  transport(kCommandTransport, "command");
  transport(kImageTransport, "image");
  std::printf("controller overruns %.3f%% of cycles <= 0.1%%: %s\n", 100 * r.overrun_fraction,
              r.overrun_fraction <= 0.001 ? "MET" : "MISSED");
  std::printf("controller compute p99.9 <= %.3f ms (bound) <= 0.5 ms: %s\n", r.compute.p999_ms,
              r.compute.p999_ms <= 0.5 ? "MET" : "NOT SHOWN (bound above 0.5)");
  std::printf("\nper-sample CSVs and latency_hist.png in %s\n", run.out_dir.c_str());
}

std::string DefaultOutDir() {
  char buf[64];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "runs/latency/%Y%m%d-%H%M%S", &tm);
  return buf;
}

int Main(int argc, char** argv) {
  const Options opt = ParseOptions(argc, argv);
  if (opt.echo) return RunEcho();
  runtime::InstallStopHandlers();
  // A bus of its own unless told otherwise: the run must not hear, nor drive,
  // another pipeline (the children inherit the variable).
  if (std::getenv("LCM_DEFAULT_URL") == nullptr) {
    // Ports 3 apart: the image floor takes the next two (FloorUrl).
    const std::string url =
        "udpm://239.255.76.67:" + std::to_string(20000 + 3 * (getpid() % 6666)) +
        "?ttl=0&recv_buf_size=4194304";
    setenv("LCM_DEFAULT_URL", url.c_str(), 1);
  }
  Run run(opt);
  run.out_dir = opt.out_dir.empty() ? DefaultOutDir() : opt.out_dir;
  try {
    run.Execute();
    std::vector<CycleBound> compute, lateness;
    const Results r = Analyse(run, &compute, &lateness);
    WriteCsv(run, compute, lateness);
    if (opt.json) {
      json j = ToJson(r);
      j["hil"] = opt.hil;
      std::printf("%s\n", j.dump().c_str());
    } else {
      PrintTable(run, r);
    }
    std::fflush(stdout);
    const std::string plot = std::string(VSGRASP_PYTHON) + " '" +
                             vsgrasp::io::DataPath("tools/latency/latency_plot.py") + "' '" +
                             run.out_dir + "' >&2";
    NormalPriority();  // the plot is no part of the measurement
    if (std::system(plot.c_str()) != 0) run.Log("warning: the histogram plot failed (see above)");
    return 0;
  } catch (const RunError& e) {
    StopChildren(&run.children);
    std::fprintf(stderr, "vsgrasp-latency: error: %s\n", e.what());
    return 1;
  } catch (...) {
    StopChildren(&run.children);
    throw;
  }
}

}  // namespace
}  // namespace vsgrasp::latency

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-latency", vsgrasp::latency::Main, argc, argv);
}
