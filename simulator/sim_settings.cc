#include "simulator/sim_settings.h"

namespace vsgrasp::sim {

settings::SettingsTable<SimSettings> SimSettingsTable() {
  using C = SimSettings;
  settings::SettingsTable<C> t;
  t.Number("sync_timeout_s", &C::sync_timeout_s, {1e-3, 3600}, "s",
           "--fast --sync: a tick fails when a process has not acknowledged it after this");
  t.Number("sync_startup_timeout_s", &C::sync_startup_timeout_s, {1e-3, 3600}, "s",
           "... its first tick, after this");
  t.Number("late_frame_margin_s", &C::late_frame_margin_s, {0, 1}, "s",
           "--realtime: a frame published later than its slot plus this counts as late");
  t.Integer(
      "clock_every_ms", &C::clock_every_ms, {0, 1000}, "ms",
      "--fast: SIM_CLOCK only on multiples of this, and on ticks that publish (0: every tick)");
  t.Number("rt_overload_busy_fraction", &C::rt_overload_busy_fraction, {0, 1}, "",
           "at SCHED_FIFO: busier than this for 3 s in a row, back to normal priority (0: never)");
  return t;
}

std::string SimSettingsYaml(const SimSettings& s) {
  const settings::SettingsTable<SimSettings> table = SimSettingsTable();
  return settings::ToYaml(table.Write(s), table.Docs(),
                          "vsgrasp-sim settings (simulator/sim_settings.h)");
}

}  // namespace vsgrasp::sim
