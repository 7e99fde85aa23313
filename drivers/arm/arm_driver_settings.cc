#include "drivers/arm/arm_driver_settings.h"

#include <set>

#include "common/m5/protocol.h"

namespace vsgrasp::arm_driver {

using settings::SettingsError;
using settings::SettingsTable;
using settings::Tree;

settings::SettingsTable<ArmDriverSettings> ArmDriverSettingsTable() {
  using S = ArmDriverSettings;
  SettingsTable<S> t;
  t.Custom(
      "arm_module_ids",
      [](const Tree& v, S* s, const std::string& path) {
        if (!v.is_array() || v.empty())
          throw SettingsError(path + ": expected a list of M5 module ids (1..31)");
        std::vector<int> ids;
        for (size_t i = 0; i < v.size(); ++i) {
          ids.push_back(
              SettingsTable<S>::ReadInteger(v[i], {1, 31}, path + "[" + std::to_string(i) + "]"));
        }
        s->arm_module_ids = ids;
      },
      [](const S& s) { return Tree(s.arm_module_ids); }, "",
      "M5 ids of the arm's modules, in joint order (ARM_STATUS lists them so)");
  t.Integer("gripper_module_id", &S::gripper_module_id, {0, 31}, "",
            "M5 id of the PG70 gripper; 0: no gripper on this bus");
  t.Integer("bitrate_bps", &S::bitrate_bps, {125000, 1000000}, "bit/s",
            "CAN bit rate (an slcan spec without @RATE gets it; the bus budget check uses it)");
  t.Number("startup_timeout_s", &S::startup_timeout_s, {0.01, 60}, "s",
           "a configured module silent this long at start-up stops the driver");
  t.Number("startup_retry_s", &S::startup_retry_s, {0.001, 10}, "s",
           "start-up requests are repeated this often");
  t.Number("reply_window_s", &S::reply_window_s, {0, 1}, "s",
           "each cycle waits this long at most for its replies");
  t.Number("comm_loss_s", &S::comm_loss_s, {0.001, 10}, "s",
           "a module silent this long is in COMM_ERROR");
  t.Number("velocity_watchdog_s", &S::velocity_watchdog_s, {0.01, 10}, "s",
           "VELOCITY mode halts this long after the last command");
  t.Number("module_watchdog_period_s", &S::module_watchdog_period_s, {0.001, 1}, "s",
           "the module watchdog broadcast's period");
  t.Number("gripper_width_per_unit", &S::gripper_width_per_unit, {1e-6, 1e3}, "m",
           "jaw opening per unit of the gripper module's position");
  t.Number("gripper_newton_per_amp", &S::gripper_newton_per_amp, {1e-3, 1e5}, "N/A",
           "gripping force per ampere of motor current");
  t.Number("gripper_max_force_n", &S::gripper_max_force_n, {1, 1e4}, "N",
           "largest GRIP force accepted");
  t.Number("gripper_move_force_n", &S::gripper_move_force_n, {1, 1e4}, "N",
           "force limit of a MOVE (stops at an obstacle)");
  t.Number("gripper_default_speed_m_s", &S::gripper_default_speed_m_s, {1e-4, 1}, "m/s",
           "jaw speed when a command gives 0");
  t.Number("gripper_acceleration_m_s2", &S::gripper_acceleration_m_s2, {1e-3, 100}, "m/s^2",
           "jaw ramp acceleration");
  t.Number("gripper_min_object_width_m", &S::gripper_min_object_width_m, {0, 0.1}, "m",
           "a GRIP stalled at the force limit wider than this holds an object");
  return t;
}

void CheckArmDriverSettings(const ArmDriverSettings& s) {
  std::set<int> seen;
  for (int id : s.arm_module_ids) {
    if (!m5::IsValidModuleId(id))
      throw SettingsError("arm_module_ids: " + std::to_string(id) + " is not an M5 id (1..31)");
    if (!seen.insert(id).second)
      throw SettingsError("arm_module_ids: id " + std::to_string(id) + " appears twice");
  }
  if (s.gripper_module_id != 0 && seen.count(s.gripper_module_id))
    throw SettingsError("gripper_module_id: " + std::to_string(s.gripper_module_id) +
                        " is also an arm module");
  if (s.gripper_move_force_n > s.gripper_max_force_n)
    throw SettingsError("gripper_move_force_n: above gripper_max_force_n");
}

ArmDriverSettings LoadArmDriverSettings(const std::string& path) {
  ArmDriverSettings s;
  settings::ReadFile(path, ArmDriverSettingsTable(), &s);
  try {
    CheckArmDriverSettings(s);
  } catch (const SettingsError& e) {
    throw SettingsError(path + ": " + e.what());
  }
  return s;
}

std::string ArmDriverSettingsYaml(const ArmDriverSettings& s) {
  const auto t = ArmDriverSettingsTable();
  return settings::ToYaml(t.Write(s), t.Docs(),
                          "vsgrasp-arm-driver --modules FILE: the M5 modules on the bus "
                          "(drivers/arm/arm_driver_settings.h)");
}

}  // namespace vsgrasp::arm_driver
