#include "controller/controller_process.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/base/assert.h"
#include "common/runtime/runtime.h"
#include "controller/process_cycle.h"
#include "controller/process_inputs.h"
#include "controller/process_publisher.h"
#include "controller/sim_clock_loop.h"
#include "controller/wall_clock_loop.h"

namespace vsgrasp {

using controller_process::Inputs;
using controller_process::LoopEnd;
using controller_process::ProcessCycle;
using controller_process::Publisher;

// The members in the order the set-up needs them: the clock's SIM_CLOCK
// subscription and the sender's queue first, then the real-time scheduling
// (the sender thread and, on the wall clock, LCM's receive thread, created at
// the inputs' subscription, inherit it), then the sender's start and the
// inputs' subscription (the constructor's body).
struct ControllerProcess::Impl {
  Impl(const ControllerProcessOptions& o, lcm::LCM* lcm_in, lcm::LCM* send_lcm)
      : opt(o),
        sim(o.clock == ClockMode::kSim),
        period_us(static_cast<std::int64_t>(std::llround(1e6 / o.servo.rate_hz))),
        config(o.servo),
        lcm(lcm_in),
        heartbeat(lcm, "CONTROLLER"),
        clock(lcm, sim, "CONTROLLER"),
        pub(lcm, send_lcm, !sim, heartbeat.channel()),
        realtime(TakeRealtime(o.rt_priority)),
        inputs(&heartbeat, &config.camera),
        cycle(config, period_us, sim ? std::string() : o.cycle_log, &inputs, &pub, &clock,
              &heartbeat) {
    pub.Start();
    inputs.Subscribe(lcm);
  }

  // The cycle's thread at SCHED_FIFO `priority` with its memory locked (every
  // page at once, MCL_CURRENT | MCL_FUTURE); one line on stderr for each
  // refusal, and the loop runs at normal priority.
  static runtime::RealtimeStatus TakeRealtime(int priority) {
    runtime::RealtimeRequest request;
    request.priority = priority;
    request.threads = runtime::ThreadScope::kCallingThread;
    request.memory = runtime::MemoryLock::kAll;
    return runtime::EnterRealtimeOrWarn(request, "vsgrasp-controller");
  }

  ControllerRunSummary Run() {
    heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
    const LoopEnd end =
        sim ? controller_process::RunSimClockLoop(lcm, &clock, &heartbeat, &cycle, period_us, stop)
            : controller_process::RunWallClockLoop(lcm, inputs, &cycle, period_us,
                                                   opt.wake_on_detection, stop);
    return Finish(end);
  }

  // The final zero command, the exit lines and the summary.
  ControllerRunSummary Finish(const LoopEnd& end) {
    cycle.PublishStop(clock.NowUtime());
    pub.Close();  // the zero command is out before the ack and the exit
    if (sim) clock.Acknowledge();
    const controller_lcm::LoopStats::Summary stats = cycle.stats().Summarize();
    std::fprintf(stderr, "vsgrasp-controller: stopped after %lld cycles, %lld overruns%s\n",
                 static_cast<long long>(stats.cycles), static_cast<long long>(stats.overruns),
                 pub.Describe().c_str());
    std::fprintf(stderr, "vsgrasp-controller: %s\n",
                 cycle.parts().Describe(end.wake_on_detection).c_str());
    ControllerRunSummary result;
    result.lcm_failed = end.lcm_failed;
    pub.Report(&result);
    result.cycles = stats.cycles;
    result.overruns = stats.overruns;
    result.detection_cycles = cycle.parts().detection_cycles();
    result.rejected = heartbeat.errors();
    result.exit_code = cycle.WriteLog() ? 0 : 1;
    return result;
  }

  const ControllerProcessOptions opt;
  const bool sim;
  const std::int64_t period_us;  // T = 1 / servo.rate_hz
  ServoConfig config;            // the shell's: CAMERA_INFO updates its camera
  lcm::LCM* lcm;
  runtime::HeartbeatPublisher heartbeat;
  runtime::Clock clock;
  Publisher pub;
  const runtime::RealtimeStatus realtime;
  Inputs inputs;
  ProcessCycle cycle;  // steps a copy of config: CAMERA_INFO updates reach the shell only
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
