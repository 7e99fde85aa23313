#pragma once

// The vsgrasp-sim process loop, as a class so tests can run it in
// process on LCM memq://: commands in (BASE_COMMAND, ARM_COMMAND, GRIPPER_COMMAND,
// ESTOP, SIM_CLOCK_ACK), state out at the rates of lcmtypes/README.md, the clock
// (--realtime pacing or --fast SIM_CLOCK with the --sync handshake), scenario faults,
// and the run summary; with --hil-arm / --hil-base the arm's or the base's side
// is served on a pseudo-terminal instead (hil_m5_bus.h, hil_arcos_robot.h).
// simulator/README.md documents the tick order and the handshake exactly;
// sim_main.cc only parses the command line.

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "simulator/scenario.h"

namespace vsgrasp::sim {

struct SimOptions {
  uint64_t seed = 0;
  bool fast = false;
  double duration_s = -1;                // <= 0: until SIGINT/SIGTERM
  std::vector<std::string> sync;         // --sync NAME...
  double sync_timeout_s = 10.0;          // per tick, once every process has acknowledged once
  double sync_startup_timeout_s = 60.0;  // for the first acknowledgement of each process
  bool view = false;                     // a GLFW window (needs a display)
  double late_frame_margin_s = 0.005;    // --realtime: late = published after its slot + this
  /// --frame-log: one CSV line per published frame, with the wall times (us,
  /// CLOCK_REALTIME) of its rendering and of its publication, so a latency
  /// measurement can split capture-to-delivery into render, send and transport
  /// (image_t carries only the capture time). Empty: none.
  std::string frame_log;
  /// --realtime at SCHED_FIFO (vsgrasp-sim --rt-priority): when the loop's
  /// thread was busy (not waiting for its next tick) for more than this fraction
  /// of wall time in each of 3 consecutive seconds, every SCHED_FIFO/SCHED_RR
  /// thread of the process goes back to normal priority, with one warning on
  /// stderr: on a machine too slow for real time the simulator would otherwise
  /// keep both cores from everything else. <= 0: never (normal priority).
  double rt_overload_busy_fraction = 0;
  /// --fast --clock-every MS (simulator/README.md, "Sparse SIM_CLOCK"): > 0
  /// publishes SIM_CLOCK, and waits for the --sync acknowledgements, only on
  /// tick 0, ticks that are multiples of MS, ticks on which the simulator
  /// publishes a state message or a frame, and the tick after each
  /// SIM_GROUND_TRUTH; the other ticks are stepped in silence. 0: every tick.
  int clock_every_ticks = 0;
  /// --hil-arm PATH / --hil-base PATH (simulator/README.md, "Hardware in the
  /// loop"): the arm's modules and gripper answer M5 frames on an SLCAN
  /// pseudo-terminal (hil_m5_bus.h), the base ARCOS on another
  /// (hil_arcos_robot.h), each reached through the symlink PATH; the
  /// simulator then neither takes that part's LCM commands (nor ESTOP for it)
  /// nor publishes its status: the real driver between does. Empty: off.
  /// Needs --realtime (the drivers run on the wall clock).
  std::string hil_arm, hil_base;
};

/// What a run did. In --realtime a frame's delay is its wall publication time minus
/// its due time (capture + added latency, on the wall clock of the run); a frame is
/// late when the delay exceeds the frame period (33.3 ms, its slot) plus
/// late_frame_margin_s. A frame due when the loop is already more than a frame
/// period behind the wall clock is skipped (counted, not rendered), so an overloaded
/// machine loses frames instead of delaying all later ones. Delays are 0 and nothing
/// is skipped in --fast (no wall schedule).
struct SimSummary {
  int exit_code = 0;  // 0, or 4 for a --sync timeout
  double sim_s = 0, wall_s = 0;
  int64_t ticks = 0;
  int64_t clock_ticks = 0;  // --fast: ticks on which SIM_CLOCK was published
  int64_t frames = 0;       // captured (rendered)
  int64_t frames_published = 0;
  int64_t frames_dropped = 0;  // by the scenario's faults
  int64_t late_frames = 0;
  int64_t frames_skipped = 0;  // --realtime: not rendered, over a frame period behind
  double frame_delay_ms_p50 = 0, frame_delay_ms_p99 = 0, frame_delay_ms_max = 0;
  double render_s = 0;   // wall time spent rendering camera frames
  double physics_s = 0;  // stepping the world and the drivers (mj_step, the driver models)
  double image_s = 0;    // a rendered frame to CAMERA_IMAGE sent: copy, faults, encode, publish
  double receive_s = 0;  // --fast: handling received messages after each tick
  bool rt_overload_fallback = false;  // the overload guard returned the threads to normal priority
  uint64_t digest = 0;                // FNV-1a of qpos, qvel and the last frame
  /// With --hil-arm / --hil-base: the wire's counts ({"arm": {...}, "base":
  /// {...}}, simulator/README.md); null (and absent from ToJson) otherwise.
  nlohmann::json hil;
  /// The stdout line: {"sim_s", "wall_s", "frames", "real_time_factor", ...}.
  nlohmann::json ToJson() const;
};

class SimProcess {
 public:
  /// Builds the world from the default scene, validates and applies `scenario`
  /// (JSON; null for none; throws cli::CliError on a bad one), prints the realized
  /// randomization on stderr, and subscribes on `lcm` (borrowed; outlives this).
  SimProcess(const SimOptions& options, const nlohmann::json& scenario, lcm::LCM* lcm);
  ~SimProcess();
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  /// Runs until --duration, runtime::StopRequested(), or a --sync timeout.
  SimSummary Run();

  const RealizedScenario& realized() const;

  /// The channels subscribed to on `lcm`, all of them: sim_main asks the kernel to
  /// drop every other message (runtime::FilterUdpmReceive).
  const std::vector<std::string>& subscribed_channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp::sim
