#pragma once

// Faults at the wire of the hardware-in-the-loop mode (simulator/README.md,
// "Hardware in the loop"; the scenario's "hil_faults"): what a real CAN bus and
// a real serial line do to the drivers, so their error handling is exercised
// against the simulator as it would be against the robot.
//
//   M5 bus (hil_m5_bus.h)    a fraction of the host's requests lost before any
//                            module sees them; a fraction of the modules' replies
//                            lost on the way back; a module that stops answering
//                            (and obeying: a dead node) from a time on
//   ARCOS line               a fraction of the robot's packets sent with a broken
//   (hil_arcos_robot.h)      checksum; bursts of garbage bytes between packets
//
// A module put in error at a time is the scenario's existing faults.module_error
// (scenario.h), which acts on the same PowercubeModule in both modes and so shows
// on the wire as the module's ERROR state.
//
// Deterministic from --seed: each kind draws from its own stream (ids 4 to 7;
// the scene randomization uses 1 and the camera faults 2 and 3, so turning a
// wire fault on changes no other draw), one draw per request, per reply, per
// robot packet and per garbage burst, whether the fault is on or not.
//
// Ownership: a value (HilFaultConfig) and a small state machine owning its
// random streams; no I/O.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace vsgrasp::sim {

struct HilTimedModule {
  int module_id = 0;  // M5 id on the bus
  double time_s = 0;  // simulated
};

struct HilFaultConfig {
  double drop_request_fraction = 0;  // host -> module frames lost, each with this probability
  double drop_reply_fraction = 0;    // module -> host frames lost, each with this probability
  std::vector<HilTimedModule> silent_modules;  // stop answering (and acting) from time_s
  double arcos_bad_checksum_fraction = 0;      // robot packets sent with a wrong checksum
  double arcos_garbage_period_s = 0;           // > 0: a burst of garbage every period ...
  int arcos_garbage_bytes = 0;                 // ... of this many random bytes
  bool any() const {
    return drop_request_fraction > 0 || drop_reply_fraction > 0 || !silent_modules.empty() ||
           arcos_bad_checksum_fraction > 0 ||
           (arcos_garbage_period_s > 0 && arcos_garbage_bytes > 0);
  }
};

class HilWireFaults {
 public:
  HilWireFaults(const HilFaultConfig& config, uint64_t seed);

  /// One draw each: whether this request / this reply is lost.
  bool DropRequest();
  bool DropReply();
  /// Whether module `module_id` has gone silent by `now_s`.
  bool Silent(int module_id, double now_s) const;
  /// One draw: whether this robot packet goes out with a broken checksum.
  bool CorruptArcosPacket();
  /// The garbage bytes due by `now_s` (appended to *out; a burst per period, the
  /// first one period after the start), never 0xFA so a burst cannot start a
  /// packet header by itself.
  void ArcosGarbage(double now_s, std::string* out);

  const HilFaultConfig& config() const { return config_; }

 private:
  HilFaultConfig config_;
  std::mt19937_64 request_rng_, reply_rng_, checksum_rng_, garbage_rng_;
  double next_garbage_s_;
};

}  // namespace vsgrasp::sim
