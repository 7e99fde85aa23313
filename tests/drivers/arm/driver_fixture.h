#pragma once

// The arm driver against a scripted M5 bus (scripted_m5_bus.h): four arm modules
// (ids 1..4 at 0.1, 0.2, 0.3, 0.4 rad, limits [-2, 2] rad, 1.5 rad/s, 3 rad/s^2) and a
// PG70 gripper (id 5, [0, 0.068] m, 0.08 m/s, open), started as the process starts
// them (RunStartup), then stepped one 10 ms cycle at a time: Cycle() runs the driver
// at the next 10 ms of protocol time with its replies already queued, then advances
// the modules by 10 ms.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "drivers/arm/arm_driver.h"
#include "drivers/arm/bus_io.h"
#include "tests/drivers/arm/scripted_m5_bus.h"
#include "vsgrasp_lcm/arm_command_t.hpp"

namespace vsgrasp::test {

using vsgrasp_lcm::arm_command_t;
using vsgrasp_lcm::arm_module_command_t;

inline ScriptedModule ArmModule(int id, double position) {
  ScriptedModule m;
  m.id = id;
  m.position = position;
  return m;
}
inline ScriptedModule GripperModule(int id) {
  ScriptedModule m;
  m.id = id;
  m.min_pos = 0;
  m.max_pos = 0.068;
  m.max_vel = 0.08;
  m.max_acc = 0.5;
  m.position = 0.068;
  return m;
}

inline void AddRobot(ScriptedModules* modules) {
  for (int id = 1; id <= 4; ++id) modules->Add(ArmModule(id, 0.1 * id));
  modules->Add(GripperModule(5));
}

class DriverFixture {
 public:
  DriverFixture() { AddRobot(&bus.modules()); }

  /// Start-up as the process runs it, then the driver.
  void Start() {
    arm_driver::ArmDriverSettings s = settings;
    std::vector<int> ids = s.arm_module_ids;
    if (s.gripper_module_id) ids.push_back(s.gripper_module_id);
    std::vector<arm_driver::ModuleInfo> infos =
        arm_driver::RunStartup(&bus, ids, 0.2, 0.05, &unhomed);
    driver = std::make_unique<arm_driver::ArmDriver>(&bus, s, infos, 100.0);
    bus.ClearSent();
    bus.TakeLog();
  }

  /// One cycle; returns the frames it sent as candump text.
  std::vector<std::string> Cycle() {
    bus.ClearSent();
    now_utime += 10000;
    last_stats = driver->Cycle(now_utime, std::chrono::steady_clock::now());
    bus.Advance(0.01);
    return bus.SentText();
  }
  std::vector<std::string> Cycles(int n) {
    std::vector<std::string> all;
    for (int i = 0; i < n; ++i) {
      for (std::string& s : Cycle()) all.push_back(std::move(s));
    }
    return all;
  }

  void Command(std::vector<arm_module_command_t> modules) {
    arm_command_t msg{};
    msg.utime = now_utime;
    msg.num_modules = static_cast<int8_t>(modules.size());
    msg.modules = std::move(modules);
    driver->OnArmCommand(msg, now_utime);
  }

  arm_driver::ArmDriverSettings settings;
  ScriptedBus bus;
  std::unique_ptr<arm_driver::ArmDriver> driver;
  std::vector<int> unhomed;
  int64_t now_utime = 1'000'000'000;
  arm_driver::CycleStats last_stats;
};

inline arm_module_command_t Velocity(int id, double v) {
  arm_module_command_t m{};
  m.module_id = static_cast<int8_t>(id);
  m.mode = arm_module_command_t::MODE_VELOCITY;
  m.velocity_rad_s = v;
  return m;
}
inline arm_module_command_t Ramp(int id, double target, double v = 0, double a = 0) {
  arm_module_command_t m{};
  m.module_id = static_cast<int8_t>(id);
  m.mode = arm_module_command_t::MODE_POSITION_RAMP;
  m.position_rad = target;
  m.max_velocity_rad_s = v;
  m.max_acceleration_rad_s2 = a;
  return m;
}
inline arm_module_command_t Mode(int id, int8_t mode) {
  arm_module_command_t m{};
  m.module_id = static_cast<int8_t>(id);
  m.mode = mode;
  return m;
}

inline bool Contains(const std::vector<std::string>& frames, const std::string& prefix) {
  for (const std::string& f : frames) {
    if (f.rfind(prefix, 0) == 0) return true;
  }
  return false;
}
inline int CountPrefix(const std::vector<std::string>& frames, const std::string& prefix) {
  int n = 0;
  for (const std::string& f : frames) n += f.rfind(prefix, 0) == 0;
  return n;
}

}  // namespace vsgrasp::test
