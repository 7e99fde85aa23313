#pragma once

// The vsgrasp-arm-driver process as a class, so tests run it in process on LCM
// memq:// against a scripted bus: start-up (bus_io.h RunStartup; a module that does
// not answer ends Run with exit code 1 and its id in the message), then a fixed-rate
// loop on the wall clock: ARM_COMMAND, GRIPPER_COMMAND and ESTOP in, one
// ArmDriver::Cycle per period, ARM_STATUS every cycle (100 Hz at the default rate),
// GRIPPER_STATUS at 50 Hz, HEARTBEAT_ARM_DRIVER at 5 Hz (RUNNING; DEGRADED naming
// the modules in COMM_ERROR; errors = rejected commands + communication losses).
// arm_driver_main.cc only parses the command line.
//
// Ownership: borrows the LCM and the bus (both outlive it).

#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>

#include "common/can/can_bus.h"
#include "drivers/arm/arm_driver_settings.h"

namespace vsgrasp::arm_driver {

struct ArmDriverProcessOptions {
  ArmDriverSettings settings;
  double rate_hz = 100;
  double duration_s = -1;  // <= 0: until Stop() or SIGINT/SIGTERM
};

struct ArmDriverRunSummary {
  int exit_code = 0;  // 0; 1 start-up failed (message says which module); 3 LCM failed
  std::string message;
  int64_t cycles = 0;
  int64_t rejected = 0;
  int64_t comm_errors = 0;
  int64_t overruns = 0;
};

class ArmDriverProcess {
 public:
  ArmDriverProcess(const ArmDriverProcessOptions& options, lcm::LCM* lcm, CanBus* bus);
  ~ArmDriverProcess();
  ArmDriverProcess(const ArmDriverProcess&) = delete;
  ArmDriverProcess& operator=(const ArmDriverProcess&) = delete;

  ArmDriverRunSummary Run();
  /// Ends Run from any thread within a cycle.
  void Stop() { stop_ = true; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> stop_{false};
};

}  // namespace vsgrasp::arm_driver
