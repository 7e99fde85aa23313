#include "controller/sim_clock_loop.h"

namespace vsgrasp::controller_process {

LoopEnd RunSimClockLoop(lcm::LCM* lcm, runtime::Clock* clock,
                        runtime::HeartbeatPublisher* heartbeat, ProcessCycle* cycle,
                        std::int64_t period_us, const std::atomic<bool>& stop) {
  LoopEnd end;
  std::int64_t deadline = -1;
  while (!StopRequested(stop)) {
    // One message at a time: the cycle runs at the tick, with what came before it.
    if (runtime::HandleOne(*lcm, 20) < 0) {
      end.lcm_failed = true;
      break;
    }
    const std::int64_t now = clock->NowUtime();
    if (now < 0) continue;  // no tick yet
    if (deadline < 0) deadline = now;
    if (now < deadline) {
      clock->Acknowledge();
      heartbeat->Tick(now);
      continue;
    }
    CycleTiming t;
    t.deadline = t.scheduled = deadline;
    t.started = now;
    t.lateness_ms = (now - deadline) * 1e-3;
    cycle->Run(t, /*drain=*/nullptr);  // fails only in the drain
    clock->Acknowledge();              // after the cycle's messages
    deadline = NextDeadline(deadline, clock->NowUtime(), period_us);
  }
  return end;
}

}  // namespace vsgrasp::controller_process
