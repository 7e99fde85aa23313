#include "controller/controller_process.h"

#include <poll.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "common/base/assert.h"
#include "common/runtime/runtime.h"
#include "controller/cycle_accounting.h"
#include "controller/lcm_convert.h"
#include "controller/process_inputs.h"
#include "controller/process_publisher.h"
#include "controller/servo_controller.h"

namespace vsgrasp {
namespace {

using namespace controller_lcm;
using controller_process::CycleLog;
using controller_process::CycleParts;
using controller_process::Inputs;
using controller_process::MonoMs;
using controller_process::Publisher;
using controller_process::Trigger;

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
