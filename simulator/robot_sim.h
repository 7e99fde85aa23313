#pragma once

// The simulated robot: the world plus the drivers' behaviour, stepped together at the
// physics rate. No LCM here; the vsgrasp-sim process feeds commands in and publishes
// the state out. Time is the world's simulated time.

#include <array>

#include "simulator/base_driver.h"
#include "simulator/gripper_model.h"
#include "simulator/powercube_module.h"
#include "simulator/world.h"

namespace vsgrasp::sim {

/// M5 module ids of the arm (lcmtypes/arm_module_command_t.lcm): 1 = the held
/// vertical joint, 2..4 = theta4..theta6. Index i of the arrays is id i + 1.
inline constexpr int kFirstModuleId = 1;

class RobotSim {
 public:
  /// Drivers configured from world.config(); modules start homed or not.
  RobotSim(World* world, bool modules_homed);

  /// Drivers advance by one timestep, then the world steps.
  void Step();

  World& world() { return *world_; }
  BaseDriver& base() { return base_; }
  PowercubeModule& module(int index) { return modules_.at(index); }
  GripperModel& gripper() { return gripper_; }
  double now_s() const { return world_->time_s(); }

 private:
  static ModuleLimits LimitsFor(const RobotConfig& c, int i);
  World* world_;
  BaseDriver base_;
  std::array<PowercubeModule, 4> modules_;
  GripperModel gripper_;
};

}  // namespace vsgrasp::sim
