#pragma once

// The simulator process's tuning knobs as a settings file (common/io/settings.h):
// what is not the run's own choice (scenario, seed, clock, --sync names,
// duration) and not the world's (the scenario file and simulator/models/ hold
// that). vsgrasp-sim --config FILE reads them; its flags (--sync-timeout, ...)
// override the file.

#include <string>

#include "common/io/settings.h"
#include "simulator/sim_process.h"

namespace vsgrasp::sim {

struct SimSettings {
  double sync_timeout_s = SimOptions{}.sync_timeout_s;
  double sync_startup_timeout_s = SimOptions{}.sync_startup_timeout_s;
  double late_frame_margin_s = SimOptions{}.late_frame_margin_s;
  int clock_every_ms = SimOptions{}.clock_every_ticks;
  /// At SCHED_FIFO (--realtime with --rt-priority above 0): the loop's busy
  /// fraction above which, three seconds in a row, the process returns to
  /// normal priority (SimOptions::rt_overload_busy_fraction). In the pipeline
  /// the loop waits for its next tick about 75 % of the time (a frame every
  /// 33 ms renders in 4-6 ms).
  double rt_overload_busy_fraction = 0.75;
};

settings::SettingsTable<SimSettings> SimSettingsTable();

/// `settings` as a settings file (YAML, every key documented).
std::string SimSettingsYaml(const SimSettings& settings);

}  // namespace vsgrasp::sim
