#pragma once

// The arm and gripper driver's core (lcmtypes/README.md's ARM_* and GRIPPER_*
// semantics, exactly as vsgrasp-sim implements them: simulator/sim_process.cc
// OnArm/OnGripper/OnEstop, simulator/powercube_module.h, simulator/gripper_model.h):
// LCM messages in, M5 frames out on a CanBus, replies into the module models, status
// messages out. No LCM and no clock of its own: the process (arm_driver_process.h)
// calls it; tests call it directly against a scripted bus.
//
// Commands (a malformed message is ignored as a whole and counted in rejected()):
//  ARM_COMMAND  size mismatch, a module id not configured (or repeated), a
//               non-finite value or an unknown mode: rejected. Then per module:
//               RESET, HOME, HALT as M5 commands; POSITION_RAMP and VELOCITY only
//               when the module accepts motion (not halted, no error, answering:
//               otherwise ignored, as the simulator's module ignores them). A motion
//               beyond the module's limits (a target outside [min, max], |v| above
//               its maximum, a velocity step that would pass a limit) or to an
//               unhomed module is refused (no motion frame, counted) and latches the
//               module's error with a HALT, as the simulator's module enters error;
//               ramp limits above the module's are the module's (0: its own), as in
//               the simulator. Never clipped.
//  VELOCITY     halts (and latches ERROR_WATCHDOG) velocity_watchdog_s after the
//               last command, beside the module's own watchdog.
//  ESTOP        engaged: HALT to every module and the gripper in the next Cycle;
//               while engaged every command but HALT is refused (not counted: they
//               are well formed). Released: nothing moves until RESET (a halted
//               module stays halted), as in the simulator.
//  GRIPPER_COMMAND  MOVE (FRAMP_ACK to the width with the move force's current
//               limit), GRIP (see arm_driver.cc), HALT, RESET, HOME; a non-finite or
//               out-of-range value is rejected and counted.
//
// Ownership: borrows the CanBus (outlives the driver); owns the models.

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "common/can/can_bus.h"
#include "drivers/arm/arm_driver_settings.h"
#include "drivers/arm/bus_scheduler.h"
#include "drivers/arm/module_model.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/estop_t.hpp"
#include "vsgrasp_lcm/gripper_command_t.hpp"
#include "vsgrasp_lcm/gripper_status_t.hpp"

namespace vsgrasp::arm_driver {

struct CycleStats {
  int sent = 0;
  int send_errors = 0;
  int replies = 0;
  int garbage = 0;         // frames that were no valid reply (ParseReply failed)
  int foreign = 0;         // valid replies from a module not configured
  bool comm_loss = false;  // a module entered COMM_ERROR this cycle
};

class ArmDriver {
 public:
  /// `modules`: what start-up read, arm modules in joint order then (when the
  /// settings name one) the gripper. `rate_hz`: the cycle rate.
  ArmDriver(CanBus* bus, const ArmDriverSettings& settings, std::vector<ModuleInfo> modules,
            double rate_hz);

  /// One cycle at `now_utime` (protocol time, us): watchdogs, the scheduler's frames
  /// sent in order, then replies collected until all expected arrived or
  /// `reply_deadline` passed, then the models' cycle end (missed replies).
  CycleStats Cycle(int64_t now_utime, std::chrono::steady_clock::time_point reply_deadline);

  void OnArmCommand(const vsgrasp_lcm::arm_command_t& msg, int64_t now_utime);
  void OnGripperCommand(const vsgrasp_lcm::gripper_command_t& msg, int64_t now_utime);
  void OnEstop(const vsgrasp_lcm::estop_t& msg);

  /// The next ARM_STATUS (seq + 1 each call) / GRIPPER_STATUS (its own seq).
  vsgrasp_lcm::arm_status_t ArmStatus(int64_t utime);
  vsgrasp_lcm::gripper_status_t GripperStatus(int64_t utime);

  /// Commands refused: malformed messages and limit violations.
  int64_t rejected() const { return rejected_; }
  /// Modules that entered COMM_ERROR, counted per event.
  int64_t comm_errors() const { return comm_errors_; }
  /// Why the last command was refused (for the log); "" if none.
  const std::string& last_rejection() const { return last_rejection_; }
  bool estop_engaged() const { return estop_; }
  bool has_gripper() const { return gripper_index_ >= 0; }
  const std::vector<ModuleModel>& modules() const { return models_; }
  /// Ids of the modules in COMM_ERROR, for the heartbeat's message.
  std::vector<int> comm_lost_ids() const;
  /// The last cycle's frames, as sent (tests, logs).
  const CycleFrames& last_cycle() const { return last_cycle_; }

 private:
  void Reject(const std::string& why);
  int IndexOf(int module_id) const;  // into models_; -1 if none
  void CheckWatchdogs(int64_t now_utime);
  void UpdateGripperDetection(int64_t now_utime);

  CanBus* bus_;
  ArmDriverSettings settings_;
  double period_s_;
  std::vector<ModuleModel> models_;
  int arm_count_;
  int gripper_index_ = -1;
  bool estop_ = false;
  int64_t cycle_ = 0;
  int64_t last_watchdog_utime_ = -1;
  int64_t rejected_ = 0;
  int64_t comm_errors_ = 0;
  std::string last_rejection_;
  int64_t arm_seq_ = 0, gripper_seq_ = 0;
  CycleFrames last_cycle_;

  // The gripper's command state (arm_driver.cc "Gripper").
  enum class GripMode { kIdle, kMove, kGrip };
  GripMode grip_mode_ = GripMode::kIdle;
  double grip_current_limit_a_ = 0;
  int64_t stall_since_utime_ = -1;
  bool object_detected_ = false;
};

}  // namespace vsgrasp::arm_driver
