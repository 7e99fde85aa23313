#pragma once

// The two blocking conversations with the bus outside the 100 Hz loop: start-up
// (startup.h's state machine driven over a CanBus) and --probe (ask every id for
// DEF_VERSION). They read the steady clock and wait on CanBus::Receive.
//
// Ownership: both borrow the bus for the call.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/can/can_bus.h"
#include "drivers/arm/startup.h"

namespace vsgrasp::arm_driver {

/// Start-up failed: a configured module did not answer (the message names its id).
class StartupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs Startup over `bus` until done; returns what the modules said. Throws
/// StartupError on a module that does not answer within `timeout_s`, or on a bus
/// that fails to send.
std::vector<ModuleInfo> RunStartup(CanBus* bus, const std::vector<int>& ids, double timeout_s,
                                   double retry_s, std::vector<int>* unhomed);

struct ProbedModule {
  int id = 0;
  uint16_t version = 0;
};

/// Asks ids 1..31 for DEF_VERSION and collects answers for `listen_s`; ids in order.
std::vector<ProbedModule> ProbeModules(CanBus* bus, double listen_s);

}  // namespace vsgrasp::arm_driver
