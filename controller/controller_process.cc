#include "controller/controller_process.h"

#include <poll.h>
#include <sched.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "common/base/assert.h"
#include "common/runtime/runtime.h"
#include "controller/lcm_convert.h"
#include "controller/servo_controller.h"
#include "lcmtypes/channels.h"

namespace vsgrasp {
namespace {

using namespace controller_lcm;
namespace ch = channels;

// Receives every input channel into the plain structs; rejects malformed ones.
class Inputs {
 public:
  Inputs(runtime::HeartbeatPublisher* hb, CameraIntrinsics* K) : hb_(hb), K_(K) {}
  void Subscribe(lcm::LCM* lcm) {
    lcm->subscribe(ch::kMarkDetections, &Inputs::OnDetections, this);
    lcm->subscribe(ch::kBaseStatus, &Inputs::OnBase, this);
    lcm->subscribe(ch::kArmStatus, &Inputs::OnArm, this);
    lcm->subscribe(ch::kGripperStatus, &Inputs::OnGripper, this);
    lcm->subscribe(ch::kTaskRequest, &Inputs::OnTask, this);
    lcm->subscribe(ch::kEstop, &Inputs::OnEstop, this);
    lcm->subscribe(ch::kCameraInfo, &Inputs::OnCameraInfo, this);
  }
  /// Every channel the process subscribes to: the above and runtime::Clock's.
  static std::vector<std::string> Channels() {
    return {ch::kMarkDetections, ch::kBaseStatus, ch::kArmStatus,  ch::kGripperStatus,
            ch::kTaskRequest,    ch::kEstop,      ch::kCameraInfo, ch::kSimClock};
  }
  ControllerInputs in;
  // The newest accepted MARK_DETECTIONS: LCM's receive stamp (its receive
  // thread read the datagram) and when this process decoded it, wall clock.
  std::int64_t detection_recv_utime = 0, detection_handled_utime = 0;

 private:
  void Reject(const char* why) {
    hb_->CountError();
    // Log the first few and then every 100th, so a flood cannot stall the loop.
    if (hb_->errors() <= 5 || hb_->errors() % 100 == 0)
      std::fprintf(stderr, "vsgrasp-controller: rejected (%lld so far): %s\n",
                   static_cast<long long>(hb_->errors()), why);
  }
  void OnDetections(const lcm::ReceiveBuffer* rbuf, const std::string&,
                    const vsgrasp_lcm::mark_detections_t* m) {
    if (!DetectionsFromLcm(*m, *K_, &in.detections, why_)) {
      Reject(why_);
      return;
    }
    detection_handled_utime = runtime::WallUtime();
    // LCM stamps with gettimeofday, the wall clock; a missing or future stamp
    // (impossible on udpm) falls back to the handling time.
    detection_recv_utime = rbuf->recv_utime > 0 && rbuf->recv_utime <= detection_handled_utime
                               ? rbuf->recv_utime
                               : detection_handled_utime;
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
// which publishes on `send_lcm` (vsgrasp-controller's is publish-only: no
// receive socket), so the cycle makes no system call to send. Simulated clock:
// encoded into a preallocated buffer and published at once on the process's
// lcm::LCM, the socket SIM_CLOCK_ACK leaves on, so commands precede the tick's ack.
class Publisher {
 public:
  enum Channel { kBase, kArm, kGripper, kStatus, kHeartbeat, kChannels };

  Publisher(lcm::LCM* lcm, lcm::LCM* send_lcm, bool threaded, const std::string& heartbeat_channel)
      : lcm_(lcm), buffer_(1 << 16) {
    names_[kBase] = ch::kBaseCommand;
    names_[kArm] = ch::kArmCommand;
    names_[kGripper] = ch::kGripperCommand;
    names_[kStatus] = ch::kServoStatus;
    names_[kHeartbeat] = heartbeat_channel;
    if (!threaded) return;
    runtime::PublishQueue::Options o;
    // 5 messages a cycle at most: 64 slots ride out 120 ms of a starved sender
    // at 100 Hz before a channel's older messages give way to its newest.
    o.slots = 64;
    o.slot_bytes = 4096;  // servo_status_t with a full reason: under 600 bytes
    o.log_name = "vsgrasp-controller";
    queue_ = std::make_unique<runtime::PublishQueue>(send_lcm != nullptr ? send_lcm : lcm, o);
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
  /// The sender's figures and scheduling (policy -1 on the simulated clock).
  void Report(ControllerRunSummary* s) const {
    if (queue_ == nullptr) return;
    s->sender = queue_->counters();
    s->sender_policy = queue_->sender_policy();
    s->sender_priority = queue_->sender_priority();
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
  std::unique_ptr<runtime::PublishQueue> queue_;
  int ids_[kChannels] = {};
};

// Why a wall-clock cycle ran when it did.
enum class Trigger : std::int8_t { kTimer = 0, kDetection = 1 };

// The cycle's compute time and its parts, kept for the exit line: preallocated,
// the newest kCapacity cycles (exact, where SERVO_STATUS has windows' top 2).
// With wake-up on detections also the handling of messages between cycles and
// the wake-up lateness of each kind of cycle.
class CycleParts {
 public:
  static constexpr int kCapacity = 1 << 16;  // 11 minutes at 100 Hz
  enum Part { kTotal, kDrain, kStep, kSend, kBetween, kLateness, kParts };
  CycleParts() {
    for (std::vector<float>& v : ms_) v.resize(kCapacity);
    trigger_.resize(kCapacity);
  }
  void Record(double total_ms, double drain_ms, double step_ms, double send_ms, double between_ms,
              double lateness_ms, Trigger trigger, bool ended_past_own_deadline) {
    const size_t i = static_cast<size_t>(n_ % kCapacity);
    ms_[kTotal][i] = static_cast<float>(total_ms);
    ms_[kDrain][i] = static_cast<float>(drain_ms);
    ms_[kStep][i] = static_cast<float>(step_ms);
    ms_[kSend][i] = static_cast<float>(send_ms);
    ms_[kBetween][i] = static_cast<float>(between_ms);
    ms_[kLateness][i] = static_cast<float>(lateness_ms);
    trigger_[i] = trigger;
    if (trigger == Trigger::kDetection) ++detection_cycles_;
    if (ended_past_own_deadline) ++past_own_deadline_;
    ++n_;
  }
  long long detection_cycles() const { return detection_cycles_; }
  std::string Describe(bool wake) const {
    const size_t n = static_cast<size_t>(std::min<long long>(n_, kCapacity));
    if (n == 0) return "no cycle";
    // Nearest rank, as LoopStats; of the cycles whose trigger matches (any: -1).
    auto quantiles = [this, n](const std::vector<float>& all, int trigger) {
      std::vector<float> v;
      v.reserve(n);
      for (size_t i = 0; i < n; ++i)
        if (trigger < 0 || static_cast<int>(trigger_[i]) == trigger) v.push_back(all[i]);
      if (v.empty()) return std::string("none");
      std::sort(v.begin(), v.end());
      const size_t m = v.size();
      auto at = [&v, m](double p) {
        const size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(m)));
        return v[std::min(m - 1, k == 0 ? 0 : k - 1)];
      };
      char s[96];
      std::snprintf(s, sizeof(s), "%.3f / %.3f / %.3f / %.3f", at(0.5), at(0.99), at(0.999),
                    v[m - 1]);
      return std::string(s);
    };
    std::string line = "compute ms p50 / p99 / p99.9 / max over the last " + std::to_string(n) +
                       " cycles: " + quantiles(ms_[kTotal], -1) + "; drain " +
                       quantiles(ms_[kDrain], -1) + ", step " + quantiles(ms_[kStep], -1) +
                       ", encode+send " + quantiles(ms_[kSend], -1);
    if (!wake) return line;
    const int kT = static_cast<int>(Trigger::kTimer), kD = static_cast<int>(Trigger::kDetection);
    return line + "\nvsgrasp-controller: wake on detection: " + std::to_string(detection_cycles_) +
           " of " + std::to_string(n_) + " cycles ran on a detection, " +
           std::to_string(past_own_deadline_) +
           " of them ended after their own deadline; lateness ms (p50 / p99 / p99.9 / max) on a "
           "detection (from its arrival) " +
           quantiles(ms_[kLateness], kD) + ", on the timer " + quantiles(ms_[kLateness], kT) +
           "; messages handled between cycles, ms per cycle " + quantiles(ms_[kBetween], -1);
  }

 private:
  std::vector<float> ms_[kParts];
  std::vector<Trigger> trigger_;
  long long n_ = 0, detection_cycles_ = 0, past_own_deadline_ = 0;
};

// --cycle-log: what each wall-clock cycle was, for tests and diagnosis.
// Preallocated (only when asked for), the newest kCapacity cycles, written at exit.
class CycleLog {
 public:
  struct Row {
    std::int64_t period;           // n: the deadline is D_0 + n T
    std::int64_t deadline_utime;   // D_n
    std::int64_t scheduled_utime;  // D_n (timer) or max(arrival, D_n - T) (detection)
    std::int64_t start_utime;      // when the wait ended and the cycle began
    std::int64_t end_utime;        // its last command enqueued
    std::int64_t image_utime;      // the detections it was given (0: none yet)
    std::int64_t detection_recv_utime, detection_handled_utime;  // of those detections
    Trigger trigger;
    bool overrun;
  };
  static constexpr int kCapacity = 1 << 16;
  explicit CycleLog(std::string path) : path_(std::move(path)) {
    if (!path_.empty()) rows_.resize(kCapacity);
  }
  bool enabled() const { return !path_.empty(); }
  void Record(const Row& r) {
    if (!enabled()) return;
    rows_[static_cast<size_t>(n_ % kCapacity)] = r;
    ++n_;
  }
  /// Writes the CSV; false (and a line on stderr) when the file cannot be written.
  bool Write(std::int64_t period_us) const {
    if (!enabled()) return true;
    std::ofstream f(path_);
    f << "# period_us " << period_us << "\n";
    f << "period,trigger,deadline_utime,scheduled_utime,start_utime,end_utime,overrun,image_utime,"
         "detection_recv_utime,detection_handled_utime\n";
    const long long first = std::max(0LL, n_ - kCapacity);
    for (long long k = first; k < n_; ++k) {
      const Row& r = rows_[static_cast<size_t>(k % kCapacity)];
      f << r.period << ',' << (r.trigger == Trigger::kDetection ? "detection" : "timer") << ','
        << r.deadline_utime << ',' << r.scheduled_utime << ',' << r.start_utime << ','
        << r.end_utime << ',' << (r.overrun ? 1 : 0) << ',' << r.image_utime << ','
        << r.detection_recv_utime << ',' << r.detection_handled_utime << '\n';
    }
    f.close();
    if (!f)
      std::fprintf(stderr, "vsgrasp-controller: cannot write --cycle-log %s\n", path_.c_str());
    return static_cast<bool>(f);
  }

 private:
  std::string path_;
  std::vector<Row> rows_;
  long long n_ = 0;
};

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

}  // namespace

// The members in the order the set-up needs them: the clock's SIM_CLOCK
// subscription and the sender's queue first, then the real-time scheduling
// (the sender thread and, on the wall clock, LCM's receive thread, created at
// the inputs' subscription, inherit it), then the sender's start and the
// inputs' subscription (the constructor's body).
struct ControllerProcess::Impl {
  Impl(const ControllerProcessOptions& o, lcm::LCM* lcm_in, lcm::LCM* send_lcm)
      : opt(o),
        sim(o.clock == ClockMode::kSim),
        config(o.servo),
        lcm(lcm_in),
        heartbeat(lcm, "CONTROLLER"),
        clock(lcm, sim, "CONTROLLER"),
        pub(lcm, send_lcm, !sim, heartbeat.channel()),
        realtime(TakeRealtime(o.rt_priority)),
        inputs(&heartbeat, &config.camera),
        controller(config) {  // copies config: CAMERA_INFO updates reach the shell only
    pub.Start();
    inputs.Subscribe(lcm);
    status_msg.failure_reason.reserve(kReasonCapacity);
    status_msg.phase_name.reserve(16);
  }

  // The cycle's thread at SCHED_FIFO `priority` with its memory locked (every
  // page at once, MCL_CURRENT | MCL_FUTURE); one line on stderr for each
  // refusal, and the loop runs at normal priority.
  static runtime::RealtimeStatus TakeRealtime(int priority) {
    runtime::RealtimeRequest request;
    request.priority = priority;
    request.threads = runtime::ThreadScope::kCallingThread;
    request.memory = runtime::MemoryLock::kAll;
    runtime::RealtimeStatus status = runtime::EnterRealtime(request);
    for (const std::string& w : status.warnings)
      std::fprintf(stderr, "vsgrasp-controller: warning: %s\n", w.c_str());
    return status;
  }

  bool StopRequested() const {
    return stop.load(std::memory_order_relaxed) || runtime::StopRequested();
  }

  ControllerRunSummary Run() {
    ControllerRunSummary result;
    std::int64_t seq = 0, gripper_seq = 0;
    std::int64_t traced_image_utime = 0, traced_consumed_utime = 0;  // 0: no image yet

    const std::int64_t period_us = static_cast<std::int64_t>(std::llround(1e6 / opt.servo.rate_hz));
    heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);

    // Wake-up on detections (wall clock only): a timerfd armed at each deadline,
    // polled beside LCM's descriptor.
    bool wake = opt.wake_on_detection && !sim;
    const int lcm_fd = wake ? lcm->getFileno() : -1;
    int timer_fd = -1;
    if (wake) {
      timer_fd = timerfd_create(CLOCK_REALTIME, TFD_CLOEXEC | TFD_NONBLOCK);
      if (timer_fd < 0 || lcm_fd < 0) {
        std::fprintf(stderr,
                     "vsgrasp-controller: warning: no %s (%s); every cycle at its deadline\n",
                     timer_fd < 0 ? "timerfd" : "LCM file descriptor", std::strerror(errno));
        if (timer_fd >= 0) close(timer_fd);
        timer_fd = -1;
        wake = false;
      }
    }
    if (!sim)
      std::fprintf(stderr, "vsgrasp-controller: %s\n",
                   wake ? "a period's cycle runs on a fresh detection, else at its deadline"
                        : "every cycle at its deadline (--no-wake-on-detection)");
    CycleLog cycle_log(sim ? std::string() : opt.cycle_log);

    std::int64_t deadline = -1, first_deadline = -1;
    while (!StopRequested()) {
      double lateness_ms = 0.0, between_ms = 0.0;
      Trigger trigger = Trigger::kTimer;
      std::int64_t scheduled = deadline, started = 0;
      if (sim) {
        // Wait for SIM_CLOCK, one message at a time, and compute at the tick
        // without draining further: a cycle then sees exactly the messages that
        // arrived before SIM_CLOCK N (simulator/README.md, "Reproducibility"), so
        // perception's detections published during tick N never land in tick N on
        // one run and N+10 on another. Ticks that carry no deadline are
        // acknowledged at once.
        if (runtime::HandleOne(*lcm, 20) < 0) {
          result.lcm_failed = true;
          break;
        }
        const std::int64_t now = clock.NowUtime();
        if (now < 0) continue;
        if (deadline < 0) deadline = now;
        if (now < deadline) {
          clock.Acknowledge();
          heartbeat.Tick(now);
          continue;
        }
        lateness_ms = (now - deadline) * 1e-3;
      } else if (!wake) {
        if (deadline < 0) deadline = first_deadline = runtime::WallUtime() + period_us;
        const timespec ts = FromUtime(deadline);
        while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
          if (StopRequested()) break;
        }
        started = runtime::WallUtime();
        scheduled = deadline;
        lateness_ms = (started - deadline) * 1e-3;
      } else {
        if (deadline < 0) deadline = first_deadline = runtime::WallUtime() + period_us;
        // Period n is [D_n - T, D_n). After an early cycle the previous period
        // lasts until D_n - T: no cycle of this one before it.
        const std::int64_t period_start = deadline - period_us;
        if (runtime::WallUtime() < period_start) {
          const timespec ts = FromUtime(period_start);
          while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
            if (StopRequested()) break;
          }
        }
        itimerspec due{};
        due.it_value = FromUtime(deadline);
        timerfd_settime(timer_fd, TFD_TIMER_ABSTIME, &due,
                        nullptr);  // valid fd and time: cannot fail
        bool readable = true, lcm_failed = false, timer_fired = false;
        for (;;) {
          if (readable) {
            const double a = MonoMs();
            if (runtime::DrainLcm(*lcm) < 0) {
              lcm_failed = true;
              break;
            }
            between_ms += MonoMs() - a;
          }
          started = runtime::WallUtime();
          // Fresher than what the last cycle took in, and handled before the
          // deadline: this period's cycle runs for it, now.
          if (inputs.in.detections.image_utime > traced_image_utime &&
              inputs.detection_handled_utime < deadline) {
            trigger = Trigger::kDetection;
            scheduled = std::max(inputs.detection_recv_utime, period_start);
            break;
          }
          if (started >= deadline || timer_fired || StopRequested()) break;
          pollfd fds[2] = {{lcm_fd, POLLIN, 0}, {timer_fd, POLLIN, 0}};
          const int r = poll(fds, 2, -1);  // the armed timer ends it by the deadline
          if (r < 0 && errno != EINTR) {
            std::fprintf(stderr, "vsgrasp-controller: poll: %s\n", std::strerror(errno));
            lcm_failed = true;
            break;
          }
          readable = r > 0 && (fds[0].revents & POLLIN) != 0;
          if (r > 0 && (fds[1].revents & POLLIN) != 0) {
            std::uint64_t expirations = 0;
            // Expired: the deadline is here even should the clock have been set back since.
            timer_fired =
                read(timer_fd, &expirations, sizeof(expirations)) == sizeof(expirations) &&
                expirations > 0;
          }
        }
        if (lcm_failed) {
          std::fprintf(stderr, "vsgrasp-controller: LCM error\n");
          result.lcm_failed = true;
          break;
        }
        if (trigger == Trigger::kTimer) scheduled = deadline;
        lateness_ms = std::max<std::int64_t>(0, started - scheduled) * 1e-3;
      }
      // A stop during the wait ends the loop without a cycle off the grid: the
      // final zero command below follows at once.
      if (!sim && StopRequested()) break;
      const double t0 = MonoMs();
      if (!sim && runtime::DrainLcm(*lcm) < 0) {
        std::fprintf(stderr, "vsgrasp-controller: LCM error\n");
        result.lcm_failed = true;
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
      const bool traced_new =
          in.detections.image_utime > 0 && in.detections.image_utime != traced_image_utime;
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
      const std::int64_t end_utime = cycle_log.enabled() ? runtime::WallUtime() : 0;
      const double compute_ms = t_end - t0;
      // An overrun: this cycle finished after the next deadline was due. On the
      // wall clock: started - D_n + compute > T, which for a timer cycle is
      // lateness + compute > T; an early cycle has D_{n+1} - start > T.
      const double from_deadline_ms = sim ? lateness_ms : (started - deadline) * 1e-3;
      const bool overrun = from_deadline_ms + compute_ms > period_us * 1e-3;
      const bool past_own_deadline =
          trigger == Trigger::kDetection && from_deadline_ms + compute_ms > 0.0;
      parts.Record(compute_ms, t_drained - t0, t_stepped - t_drained, t_end - t_stepped, between_ms,
                   lateness_ms, trigger, past_own_deadline);
      stats.Record(compute_ms, lateness_ms, overrun, in.now_utime);
      const LoopStats::Summary summary = stats.Summarize();
      ServoStatusToLcm(out.status, summary, in.now_utime, &status_msg);
      status_msg.detection_image_utime = traced_image_utime;
      status_msg.detection_consumed_utime = traced_consumed_utime;
      pub.Publish(Publisher::kStatus, status_msg);
      heartbeat.SetLoopStats(summary.rate_hz, summary.overruns);
      if (const vsgrasp_lcm::heartbeat_t* hb = heartbeat.Due(in.now_utime))
        pub.Publish(Publisher::kHeartbeat, *hb);
      ++seq;
      if (sim) clock.Acknowledge();
      if (cycle_log.enabled()) {
        cycle_log.Record({(deadline - first_deadline) / period_us, deadline, scheduled, started,
                          end_utime, traced_image_utime, inputs.detection_recv_utime,
                          inputs.detection_handled_utime, trigger, overrun});
      }
      // Next deadline on the grid; after a long stall skip the missed ones
      // rather than running a burst of late cycles.
      deadline += period_us;
      const std::int64_t now = clock.NowUtime();
      if (now - deadline > period_us) deadline = now + period_us - (now - deadline) % period_us;
    }
    if (timer_fd >= 0) close(timer_fd);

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
    if (sim) clock.Acknowledge();
    std::fprintf(stderr, "vsgrasp-controller: stopped after %lld cycles, %lld overruns%s\n",
                 static_cast<long long>(stats.Summarize().cycles),
                 static_cast<long long>(stats.Summarize().overruns), pub.Describe().c_str());
    std::fprintf(stderr, "vsgrasp-controller: %s\n", parts.Describe(wake).c_str());
    pub.Report(&result);
    result.cycles = stats.Summarize().cycles;
    result.overruns = stats.Summarize().overruns;
    result.detection_cycles = parts.detection_cycles();
    result.rejected = heartbeat.errors();
    result.exit_code = cycle_log.Write(period_us) ? 0 : 1;
    return result;
  }

  const ControllerProcessOptions opt;
  const bool sim;
  ServoConfig config;  // the shell's: CAMERA_INFO updates its camera
  lcm::LCM* lcm;
  runtime::HeartbeatPublisher heartbeat;
  runtime::Clock clock;
  Publisher pub;
  const runtime::RealtimeStatus realtime;
  Inputs inputs;
  ServoController controller;
  LoopStats stats;
  CycleParts parts;
  vsgrasp_lcm::base_command_t base_msg{};
  vsgrasp_lcm::arm_command_t arm_msg{};
  vsgrasp_lcm::gripper_command_t gripper_msg{};
  vsgrasp_lcm::servo_status_t status_msg{};
  std::atomic<bool> stop{false};
  bool ran = false;
};

ControllerProcess::ControllerProcess(const ControllerProcessOptions& options, lcm::LCM* lcm,
                                     lcm::LCM* send_lcm)
    : impl_(std::make_unique<Impl>(options, lcm, send_lcm)) {}

ControllerProcess::~ControllerProcess() = default;

ControllerRunSummary ControllerProcess::Run() {
  VSGRASP_DEMAND(!impl_->ran);  // once: the final zero command ended the run
  impl_->ran = true;
  return impl_->Run();
}

void ControllerProcess::Stop() { impl_->stop.store(true, std::memory_order_relaxed); }

const runtime::RealtimeStatus& ControllerProcess::realtime() const { return impl_->realtime; }

std::vector<std::string> ControllerProcess::SubscribedChannels() { return Inputs::Channels(); }

}  // namespace vsgrasp
