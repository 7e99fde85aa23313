#pragma once

// The controller process on the simulated clock (ClockMode::kSim; vsgrasp-sim
// --fast --sync CONTROLLER; controller_process.h "The two clocks"): when each
// cycle (process_cycle.h) runs. Internal to the process (controller_process.cc).
//
// Messages are taken one at a time until a SIM_CLOCK tick, and the cycle runs
// at the tick without draining further: a cycle then sees exactly the
// messages that arrived before SIM_CLOCK N (simulator/README.md,
// "Reproducibility"), so perception's detections published during tick N
// never land in tick N on one run and N+10 on another. A cycle runs when the
// tick's time reaches its deadline (the first tick's time, then a period
// later each time: NextDeadline). Every tick is acknowledged on SIM_CLOCK_ACK as "CONTROLLER":
// one that carries no deadline at once, with a heartbeat when one is due; one
// that does after the cycle's messages, which the process publishes
// synchronously on the same lcm::LCM so that they precede the ack. An episode
// is then reproducible bit for bit.
//
// A stop is seen within 20 ms of wall time (the wait for the next message);
// an LCM failure ends the loop too.

#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>

#include "common/runtime/runtime.h"
#include "controller/process_cycle.h"

namespace vsgrasp::controller_process {

/// Runs `cycle` on the ticks `clock` receives on `lcm` (the cycle's period
/// `period_us` of simulated time), until `stop` or runtime::StopRequested(),
/// or an LCM failure.
LoopEnd RunSimClockLoop(lcm::LCM* lcm, runtime::Clock* clock,
                        runtime::HeartbeatPublisher* heartbeat, ProcessCycle* cycle,
                        std::int64_t period_us, const std::atomic<bool>& stop);

}  // namespace vsgrasp::controller_process
