#pragma once

// The controller process on the wall clock (ClockMode::kWall,
// controller_process.h "The two clocks"): when each cycle (process_cycle.h)
// runs. Internal to the process (controller_process.cc).
//
// The cycles sit on an absolute grid of deadlines D_n = D_0 + n T (T = 1 /
// rate, D_0 one period after the start), and period n is [D_n - T, D_n): at
// most one cycle per period.
//
//  - With wake_on_detection, the wait for D_n is a poll() on LCM's descriptor
//    and a timerfd armed at D_n (TFD_TIMER_ABSTIME on CLOCK_REALTIME),
//    handling messages as they arrive. A MARK_DETECTIONS fresher than the one
//    the last cycle took in (a later image_utime), handled before D_n, runs
//    period n's cycle at once. The next wait, for D_{n+1}, then starts with
//    a sleep to that period's start D_{n+1} - T = D_n: no cycle of period n+1
//    before it.
//    The timer's expiry ends the wait even should the clock have been set
//    back since it was armed. No timerfd or no LCM descriptor: a warning, and
//    the loop runs as without wake-up.
//  - Without it, every cycle runs at D_n (clock_nanosleep TIMER_ABSTIME).
//
// After a stall the missed deadlines are skipped (NextDeadline). A stop during
// a wait ends the loop with no cycle off the grid; an LCM failure ends it too,
// with a line on stderr.

#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>

#include "controller/process_cycle.h"
#include "controller/process_inputs.h"

namespace vsgrasp::controller_process {

/// Runs `cycle` on the grid of `period_us` until `stop` or
/// runtime::StopRequested(), or an LCM failure on `lcm` (the bus `inputs`
/// are subscribed on). `inputs` tell a fresh detection.
LoopEnd RunWallClockLoop(lcm::LCM* lcm, const Inputs& inputs, ProcessCycle* cycle,
                         std::int64_t period_us, bool wake_on_detection,
                         const std::atomic<bool>& stop);

}  // namespace vsgrasp::controller_process
