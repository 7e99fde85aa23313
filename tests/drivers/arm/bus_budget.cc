// The arm driver's bus budget (docs/hardware.md, "The arm driver"): frames per
// 10 ms cycle and the bus load they make for 4 arm modules and the gripper, at
// 500 kbit/s and 1 Mbit/s, with worst-case bit stuffing (common/can/bus_load.h),
// for the scheduler's worst cycle and its steady VELOCITY cycle. A table-printing
// harness; run by hand: build/benchmarks/arm_bus_budget_benchmark

#include <cstdio>

#include "drivers/arm/bus_scheduler.h"

int main() {
  using namespace vsgrasp::arm_driver;
  struct Case {
    const char* name;
    CycleFrames cycle;
  };
  const Case cases[] = {{"worst", WorstCaseCycle(4, true)}, {"velocity", VelocityCycle(4, true)}};
  std::printf("4 arm modules + gripper, 100 Hz cycle, worst-case bit stuffing\n");
  std::printf(
      "worst:    every module starts a new ramp with new ramp parameters (the gripper a\n"
      "          new current limit too), one ACT_STATE read, START_MOVE, WATCHDOG\n");
  std::printf(
      "velocity: 4 FSTEP_ACK, the gripper's ACT_FPOSSTATEDIO read, one ACT_STATE read,\n"
      "          START_MOVE (the watchdog broadcast adds 65 bits every 4th cycle)\n\n");
  std::printf("%-9s %8s %8s %7s %10s %6s %8s %7s\n", "cycle", "bit/s", "requests", "replies",
              "broadcasts", "bits", "wire_ms", "load");
  for (const Case& c : cases) {
    for (int bitrate : {500000, 1000000}) {
      const CycleBudget b = BudgetOf(c.cycle, 100, bitrate);
      std::printf("%-9s %8d %8d %7d %10d %6d %8.3f %6.1f%%\n", c.name, bitrate, b.requests,
                  b.replies, b.broadcasts, b.bits, b.wire_time_s * 1e3, b.load * 100);
    }
  }
  return 0;
}
