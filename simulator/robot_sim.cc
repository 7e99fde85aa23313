#include "simulator/robot_sim.h"

#include <cmath>

namespace vsgrasp::sim {
namespace {

BaseLimits BaseLimitsFrom(const RobotConfig& c) {
  BaseLimits b;
  b.max_v_m_s = c.base_max_v_m_s;
  b.max_w_rad_s = c.base_max_w_rad_s;
  b.max_acc_m_s2 = c.base_max_acc_m_s2;
  b.max_wacc_rad_s2 = c.base_max_wacc_rad_s2;
  b.watchdog_s = c.base_watchdog_s;
  return b;
}

GripperLimits GripperLimitsFrom(const RobotConfig& c) {
  GripperLimits g;
  g.max_width_m = c.grip_max_width_m;
  g.max_speed_m_s = c.grip_max_speed_m_s;
  g.max_force_n = c.grip_max_force_n;
  return g;
}

}  // namespace

ModuleLimits RobotSim::LimitsFor(const RobotConfig& c, int i) {
  ModuleLimits m;
  m.soft_min_rad = c.arm_soft_min_rad[i];
  m.soft_max_rad = c.arm_soft_max_rad[i];
  m.max_velocity_rad_s = c.arm_max_vel_rad_s[i];
  m.max_acceleration_rad_s2 = c.arm_max_acc_rad_s2[i];
  m.tow_limit_rad = c.arm_tow_limit_rad;
  return m;
}

RobotSim::RobotSim(World* world, bool modules_homed)
    : world_(world),
      base_(BaseLimitsFrom(world->config())),
      modules_{
          PowercubeModule(LimitsFor(world->config(), 0), world->ArmPosition(0), modules_homed),
          PowercubeModule(LimitsFor(world->config(), 1), world->ArmPosition(1), modules_homed),
          PowercubeModule(LimitsFor(world->config(), 2), world->ArmPosition(2), modules_homed),
          PowercubeModule(LimitsFor(world->config(), 3), world->ArmPosition(3), modules_homed)},
      gripper_(GripperLimitsFrom(world->config()), world->GripperWidth()) {}

void RobotSim::Step() {
  World& w = *world_;
  const double now = w.time_s(), dt = w.timestep_s();
  base_.Step(now, dt);
  w.SetBaseTrackSpeeds(base_.track_v_m_s(), base_.track_w_rad_s());
  for (int i = 0; i < 4; ++i) {
    modules_[i].Step(now, dt, w.ArmPosition(i));
    w.SetArmSetpoint(i, modules_[i].setpoint_position_rad(), modules_[i].setpoint_velocity_rad_s());
  }
  const GripperServo servo =
      gripper_.Step(dt, w.GripperWidth(), w.GripperWidthRate(), w.GripperMotorForce());
  w.SetGripperServo(servo.width_m, servo.width_rate_m_s, servo.force_limit_n);
  w.Step();
  const int bumpers = w.BaseBumperContacts();
  base_.SetBumpers((bumpers & 1) != 0, (bumpers & 2) != 0);
}

}  // namespace vsgrasp::sim
