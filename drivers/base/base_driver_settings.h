#pragma once

// vsgrasp-base-driver's settings (common/io/settings.h): the base's geometry
// and limits, the driver's timeouts and the connect sequence's, as one YAML
// file (config/base_driver/default.yaml is --print-config's output). Every
// number about the Grandar AS-RF is [assumed] (docs/hardware.md §4): change it
// here, in one file, once measured.
//
// The speed limits are the AS-RF's as the project assumes them everywhere
// else (simulator/base_driver.h BaseLimits, robot.xml's base_max_v and
// base_max_w: 0.6 m/s, 1.5 rad/s), not the Pioneer 3-AT's 1.2 m/s and
// 300 deg/s (ArcosGeometry's own defaults), so the real base obeys exactly the
// commands the simulated one does.

#include <string>

#include "common/arcos/arcos_protocol.h"
#include "common/arcos/connect_sequence.h"
#include "common/io/settings.h"

namespace vsgrasp::drivers {

/// The AS-RF's assumed geometry and limits (common/arcos/arcos_protocol.h).
using arcos::AsRfGeometry;

struct BaseDriverSettings {
  arcos::ArcosGeometry geometry = AsRfGeometry();
  /// No BASE_COMMAND for this long: STOP (lcmtypes/README.md, "Watchdogs").
  double watchdog_s = 0.25;
  /// No status packet for this long: a comm fault, and the base is stopped.
  /// 2.5 SIP periods (the robot's ~100 ms cycle): one lost or corrupted SIP,
  /// with up to 50 ms of jitter on the next, is tolerated; two in a row are a
  /// fault. It equals the command watchdog, so the base never drives blind for
  /// longer than it would drive without commands.
  double status_timeout_s = 0.25;
  /// No status packet for this long: the base is taken as restarted, and the
  /// connect sequence runs again (the motors then wait for a new MODE_ENABLE;
  /// the odometry continues from where it was).
  double reconnect_after_s = 2.0;
  /// FLAG_BATTERY_LOW below this [assumed: a 24 V pack, as the simulator's
  /// 25.2 V full one]; a reported 0 V means the base does not measure it.
  double battery_low_v = 23.0;
  arcos::ArcosConnectSettings connect;
};

settings::SettingsTable<BaseDriverSettings> BaseDriverSettingsTable();

/// `settings` as a settings file (YAML, every key documented).
std::string BaseDriverSettingsYaml(const BaseDriverSettings& settings);

/// Throws settings::SettingsError when the fields do not fit together (a
/// status timeout beyond the reconnect time).
void ValidateBaseDriverSettings(const BaseDriverSettings& settings);

}  // namespace vsgrasp::drivers
