#pragma once

// The arm driver's settings file (common/io/settings.h): which M5 modules are on the
// bus and in which joint order, the gripper's id and units, the bus's bit rate and
// the driver's timeouts. `vsgrasp-arm-driver --print-config` writes the built-in
// defaults (config/arm_driver/default.yaml); `--modules FILE` reads a file over them.
//
// Why each timeout has its value is said where it is declared; docs/hardware.md §1
// has the protocol and the bus arithmetic.

#include <string>
#include <vector>

#include "common/io/settings.h"

namespace vsgrasp::arm_driver {

struct ArmDriverSettings {
  // M5 ids of the arm's modules in joint order (ARM_STATUS lists them so).
  std::vector<int> arm_module_ids = {1, 2, 3, 4};
  // M5 id of the PG70 gripper; 0: no gripper on this bus.
  int gripper_module_id = 5;
  // CAN bit rate, bit/s: an slcan spec without "@RATE" gets this one; the start-up
  // check of the bus budget uses it.
  int bitrate_bps = 1000000;

  // A configured module that has not answered DEF_VERSION, its limits and its state
  // within this stops the driver (exit 1, naming the id). Each request is repeated
  // every startup_retry_s meanwhile.
  double startup_timeout_s = 1.0;
  double startup_retry_s = 0.1;
  // Each cycle waits at most this long for the replies to its requests. At 1 Mbit/s
  // the worst cycle's frames take 3.8 ms on the wire (docs/hardware.md, bus budget;
  // 7.5 ms at 500 kbit/s, which does not fit: the start-up says so);
  // an SLCAN adapter adds about 1 ms of USB latency each way; 6 ms leaves 4 ms of the
  // 10 ms cycle to LCM and the rest of the loop.
  double reply_window_s = 0.006;
  // A module that has not answered for this long is in COMM_ERROR (see
  // ModuleModel: N = ceil(comm_loss_s * rate) consecutive cycles).
  double comm_loss_s = 0.05;
  // VELOCITY mode: the module is halted this long after the last command
  // (arm_command_t.lcm; the simulator's module watchdog).
  double velocity_watchdog_s = 0.25;
  // The module watchdog broadcast is repeated this often (fevb/dumbo_hardware_interface
  // refreshes it every 40 ms).
  double module_watchdog_period_s = 0.04;

  // The PG70 on M5 [assumed, docs/hardware.md §3]: its position is the opening
  // between the jaws in metres (M5 reports a linear module in SI units); a firmware
  // that reports mm takes 0.001, one that reports one jaw's travel 2.
  double gripper_width_per_unit = 1.0;
  // Gripping force per ampere of motor current [assumed: about 200 N at 3 A].
  double gripper_newton_per_amp = 66.7;
  double gripper_max_force_n = 200.0;
  // MOVE closes with this force limit so that it stops at an obstacle (as the
  // simulator's gripper does).
  double gripper_move_force_n = 30.0;
  double gripper_default_speed_m_s = 0.05;
  double gripper_acceleration_m_s2 = 0.5;
  // A GRIP that stalls at the force limit wider than this has an object: the
  // closed jaws on nothing end within about 1 mm of 0 (position tolerance plus the
  // fingers' compliance), the thinnest object the marks describe is 1 cm; 2 mm is
  // well clear of the first and far below the second (the simulator's value).
  double gripper_min_object_width_m = 0.002;
};

settings::SettingsTable<ArmDriverSettings> ArmDriverSettingsTable();

/// Reads `path` over the defaults and checks the whole (ids valid and distinct).
/// Throws settings::SettingsError naming the file and key.
ArmDriverSettings LoadArmDriverSettings(const std::string& path);

/// Throws settings::SettingsError when ids are invalid or repeated.
void CheckArmDriverSettings(const ArmDriverSettings& s);

/// The settings as a documented YAML file.
std::string ArmDriverSettingsYaml(const ArmDriverSettings& s);

}  // namespace vsgrasp::arm_driver
