#include "drivers/base/base_driver_settings.h"

namespace vsgrasp::drivers {

using settings::SettingsTable;

namespace {

SettingsTable<arcos::ArcosGeometry> GeometryTable() {
  using G = arcos::ArcosGeometry;
  SettingsTable<G> t;
  t.Number("track_width_m", &G::track_width_m, {0.05, 5}, "m",
           "effective track width: w = (v_right - v_left) / this [assumed: the P3-AT's]");
  t.Number("mm_per_count", &G::mm_per_count, {1e-3, 1000}, "mm",
           "SIP position count (XPOS, YPOS) [assumed]");
  t.Number("mm_s_per_velocity_unit", &G::mm_s_per_velocity_unit, {1e-3, 1000}, "mm/s",
           "SIP wheel velocity unit [assumed]");
  t.Number("rad_per_angle_unit", &G::rad_per_angle_unit, {1e-6, 1}, "rad",
           "SIP heading unit (THPOS) [assumed: 2 pi / 4096]");
  t.Number("vel2_divisor_mm_s", &G::vel2_divisor_mm_s, {1, 1000}, "mm/s",
           "one VEL2 step per track [assumed]");
  t.Number("max_v_m_s", &G::max_v_m_s, {1e-3, 5}, "m/s",
           "forward speed limit: a command beyond it is refused and counted [assumed]");
  t.Number("max_w_rad_s", &G::max_w_rad_s, {1e-3, 20}, "rad/s",
           "yaw rate limit: a command beyond it is refused and counted [assumed]");
  return t;
}

SettingsTable<arcos::ArcosConnectSettings> ConnectTable() {
  using C = arcos::ArcosConnectSettings;
  SettingsTable<C> t;
  t.Number("retry_s", &C::retry_s, {0.01, 60}, "s",
           "no reply this long: the sequence starts again from SYNC0");
  t.Integer("max_attempts", &C::max_attempts, {1, 1000}, "",
            "starts of the sequence before it reports a failure (then it starts over)");
  return t;
}

}  // namespace

SettingsTable<BaseDriverSettings> BaseDriverSettingsTable() {
  using S = BaseDriverSettings;
  SettingsTable<S> t;
  t.Section("geometry", &S::geometry, GeometryTable(),
            "the base's conversion factors and speed limits (common/arcos/arcos_protocol.h)");
  t.Number("watchdog_s", &S::watchdog_s, {0.01, 10}, "s",
           "no BASE_COMMAND this long: STOP and FLAG_WATCHDOG_STOPPED");
  t.Number("status_timeout_s", &S::status_timeout_s, {0.01, 10}, "s",
           "no status packet this long: comm fault, base stopped (2.5 SIP periods)");
  t.Number("reconnect_after_s", &S::reconnect_after_s, {0.05, 600}, "s",
           "no status packet this long: run the connect sequence again");
  t.Number("battery_low_v", &S::battery_low_v, {0, 100}, "V", "FLAG_BATTERY_LOW below this");
  t.Section("connect", &S::connect, ConnectTable(),
            "the ARCOS connect sequence (common/arcos/connect_sequence.h)");
  return t;
}

std::string BaseDriverSettingsYaml(const BaseDriverSettings& s) {
  const SettingsTable<BaseDriverSettings> table = BaseDriverSettingsTable();
  return settings::ToYaml(table.Write(s), table.Docs(),
                          "vsgrasp-base-driver settings (drivers/base/base_driver_settings.h)");
}

void ValidateBaseDriverSettings(const BaseDriverSettings& s) {
  if (!(s.reconnect_after_s > s.status_timeout_s)) {
    throw settings::SettingsError(
        "reconnect_after_s must be longer than status_timeout_s (a comm fault comes first)");
  }
}

}  // namespace vsgrasp::drivers
