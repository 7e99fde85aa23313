#pragma once

// One 10 ms cycle's frames (docs/hardware.md §1 and "Bus budget"), as a pure
// function of the modules' models: no I/O, no clock read; the driver sends the list
// in order and waits for the replies it names.
//
// Order of a cycle:
//  1. per module, in configured order, one of
//       its pending command (HALT before RESET before HOME, one per cycle), or
//       VELOCITY: FSTEP_ACK to position + v * (min(dt, 50 ms) + 10 ms) in that time
//         (dt since its previous step; the public ROS driver's PowerCubeCtrl::MoveVel),
//       POSITION_RAMP with a new target: SET_EXTENDED ACT_FMAXCUR (the gripper's
//         current limit, when it changed), ACT_FRAMPVEL 0x4F and ACT_FRAMPACC 0x50
//         (each only when it changed), then FRAMP_ACK,
//     or nothing (the module is idle);
//  2. START_MOVE broadcast when step 1 sent any motion, so the modules move together;
//  3. a state read of every module step 1 sent nothing: GET_EXTENDED
//     ACT_FPOSSTATEDIO 0x62 (position, short state), or, for the gripper every
//     other cycle, ACT_FCUR 0x4D (its force);
//  4. GET_EXTENDED ACT_STATE 0x27 (the full state word) of one module, round robin;
//  5. the WATCHDOG broadcast when module_watchdog_period has passed since the last.
// Every request to one module is answered by one frame of a length the protocol
// fixes; CycleFrames names it so the budget counts replies too.
//
// Ownership: none; inputs are borrowed for the call, the result is a value.

#include <cstdint>
#include <vector>

#include "common/can/can_frame.h"
#include "drivers/arm/module_model.h"

namespace vsgrasp::arm_driver {

struct ScheduledFrame {
  CanFrame frame;
  int module_index = -1;  // into the models; -1 for a broadcast (no reply)
  uint8_t reply_dlc = 0;  // the reply's length (0: none)
  bool is_motion = false;
};

struct CycleFrames {
  std::vector<ScheduledFrame> frames;
  bool watchdog_sent = false;
};

struct ScheduleInput {
  const std::vector<ModuleModel>* modules = nullptr;
  int gripper_index = -1;  // which model is the gripper (-1: none)
  int64_t cycle = 0;       // a counter: picks the round robin's module
  int64_t now_utime = 0;
  double period_s = 0.01;  // the nominal cycle, the first step's dt
  int64_t last_watchdog_utime = -1;
  double watchdog_period_s = 0.04;
};

/// The FSTEP of a module in VELOCITY mode at `now_utime`: target and time.
struct StepTarget {
  double target = 0;
  uint16_t time_ms = 0;
};
StepTarget VelocityStep(const ModuleModel& module, int64_t now_utime, double period_s);

CycleFrames ScheduleCycle(const ScheduleInput& input);

/// A cycle's size on the wire: requests, replies and bits (bus_load.h, worst-case
/// bit stuffing), and the bus load at `cycle_hz` and `bitrate_bps`.
struct CycleBudget {
  int requests = 0, replies = 0, broadcasts = 0;
  int frames = 0;  // all of them
  int bits = 0;
  double wire_time_s = 0;
  double load = 0;  // fraction of the bus
};
CycleBudget BudgetOf(const CycleFrames& cycle, double cycle_hz, int bitrate_bps);

/// The worst cycle for `arm_modules` arm modules and a gripper (when `gripper`):
/// every module starting a new ramp with new ramp parameters (the gripper with a new
/// current limit too), the round-robin state read, START_MOVE and the watchdog.
/// And the steady VELOCITY cycle (every arm module stepping, the gripper idle).
CycleFrames WorstCaseCycle(int arm_modules, bool gripper);
CycleFrames VelocityCycle(int arm_modules, bool gripper);

}  // namespace vsgrasp::arm_driver
