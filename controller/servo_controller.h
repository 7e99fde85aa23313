#pragma once

// The switching visual servo of docs/method.md §4 as a phase machine, stepped once per
// control cycle with plain inputs (controller_io.h) and returning plain
// outputs. No LCM, no I/O, no heap allocation inside Step (everything is
// preallocated; detections and points live in fixed-size arrays). Step never
// throws; a problem becomes a held or stopped output and, when it ends the
// task, PHASE_FAILED with a one-line reason.
//
// A cycle (Step): the corrected odometry is updated; a fresh task is taken
// (HandleTask); the faults are checked (CheckFaults); the current phase's
// logic runs (controller/phases/, one file per phase, sharing the
// ControllerContext of controller_context.h); then the safety limits
// (ApplySafetyLimits, safety.h) turn the phase's commands into the outputs,
// and the status is filled in.
//
// Phases (phase.h; each in controller/phases/<phase>.h, which states its stages):
//   IDLE      zero commands until a FETCH task.
//   SEARCH    prepare (RESET modules in error or halt, HOME unhomed ones, enable
//             the base), ramp the arm to the search posture, turn once in place
//             to measure the tracks' yaw slip (survey_turn: TurnSurvey in
//             odometry_calibration.h; from then on every pose the controller
//             plans and tracks on is the corrected odometry), remembering every
//             ring it passes (SearchMemory, search_memory.h); then turn toward the
//             best of them and approach it; bounded by search_timeout_s -> FAILED.
//             A ring whose code is not decoded yet is approached too (codes
//             decode only from close by); a decoded mark of another object is
//             remembered by its position and ignored, and SEARCH drives back to
//             where it began (the vantage point) to look at the next ring.
//   APPROACH  docs/method.md §4.1 (ComputeUnicycleApproach) toward the desired features
//             of DesiredGrasp (desired_grasp.h) or a taught image, until
//             m00 >= alpha m00* on an identified mark. A mark unseen for
//             lost_timeout_s goes back to SEARCH, at most max_search_returns times.
//   LOOK      base still; snapshot 1; the known arm movement q_c -> q_c'
//             (look_delta_rad, sign chosen to keep the mark in view); snapshot 2;
//             docs/method.md §4.2 steps 1 and 2 through a LookAndMoveSolver (step 1's
//             plane from snapshot 2 alone when the printed size is known:
//             look_plane_from_view).
//   MOVE      IK (InverseKinematics + SelectSolution) of the pre-grasp pose from
//             the current base pose: the base turns theta1, drives d2, turns
//             theta3 on odometry feedback while the arm ramps to theta4..6
//             (base_motion.h, grasp_planning.h); then a verification snapshot
//             measures the camera's error to c* and, above tolerance, corrects
//             (max_corrections times). A mark that shows only cut by the border
//             moves the plan by the cut ring's offset (max_recenters); none at
//             all: back off, then turn to look.
//   GRASP     open to the payload's length + clearance; insert along z_E to the
//             grasp pose (the same turn/drive/turn + ramp); close with the
//             payload's force (H/L/M/S/T -> N, GraspConfig::force_n).
//   LIFT      raise the grasp centre lift_cm (arm only), hold hold_s.
//   DELIVER   back along the path the base came by (Breadcrumbs, breadcrumbs.h),
//             reversing, then to the task's delivery pose; lower, open.
//   DONE / FAILED.
//
// Faults (CheckFaults, every cycle before the phase logic, in this order):
//   e-stop engaged        -> base STOP, arm HALT, gripper HALT, this very cycle;
//                            an active task FAILS ("e-stop engaged").
//   arm module error      -> FAILED "arm module <id> error <code> (<name>)", safe
//                            stop (not while SEARCH prepares: it RESETs them);
//                            likewise a gripper error or a base driver e-stop.
//   base motor fault      -> FAILED.
//   bumper contact        -> FAILED "bumper contact in <phase>", base STOP; except a
//                            front contact while approaching a ring not decoded
//                            yet, either while SEARCH turns, or a front one while
//                            MOVE drives: move away and go on
//                            (max_bumper_recoveries). GRASP ignores the bumpers:
//                            its insertion may touch.
//   base or arm status older than max_base_status_age_s / max_arm_status_age_s
//                            -> all motion zero; longer
//                            than stale_status_fail_s -> FAILED.
// In the phases: a detection older than max_detection_age_s during APPROACH
// holds base and arm (SEARCH's turns likewise); a held arm pushed off while
// SEARCH turns in place (arm_contact_rad) is a contact like a front bumper's
// there; once the recoveries are spent, FAILED "arm contact while turning in
// SEARCH".
// Safety limits (ApplySafetyLimits, every cycle after the phase logic):
//   every arm velocity saturated (position braking bound, velocity,
//   acceleration: safety.h), every ramp target and ramp rate clamped, base
//   (v, w) saturated; non-finite values replaced by 0 at the output and
//   counted (ServoStatusOutput::sanitized).

#include <cstdint>

#include "common/math/kinematics.h"
#include "controller/base_motion.h"
#include "controller/controller_context.h"
#include "controller/controller_io.h"
#include "controller/desired_grasp.h"
#include "controller/look_and_move.h"
#include "controller/odometry_calibration.h"
#include "controller/phase.h"
#include "controller/phases/phases.h"
#include "controller/safety.h"
#include "controller/servo_config.h"

namespace vsgrasp {

class ServoController {
 public:
  /// `solver` is borrowed (tests pass a fake); nullptr uses the built-in
  /// HomographyLookAndMove with config.look_and_move.
  explicit ServoController(const ServoConfig& config, LookAndMoveSolver* solver = nullptr);
  // The context refers to the controller's own config and solver.
  ServoController(const ServoController&) = delete;
  ServoController& operator=(const ServoController&) = delete;

  /// One control cycle. Never throws, never allocates.
  const ControllerOutputs& Step(const ControllerInputs& in);

  Phase phase() const { return ctx_.clock.phase; }
  const ServoConfig& config() const { return config_; }
  const DesiredGrasp& desired_grasp() const { return ctx_.grasp.desired; }
  bool target_identified() const { return ctx_.mark.identified; }
  /// The track odometry's yaw scale (1 until the survey measured it) and
  /// the corrected pose the controller works on.
  double odometry_yaw_scale() const { return ctx_.odometry.corrector.yaw_scale(); }
  const PlanarPose& base_pose() const { return ctx_.odometry.base_pose; }
  /// The pre-grasp end-effector pose in the odometry frame, as last planned.
  const Transform& odom_T_ee_pregrasp() const { return ctx_.grasp.odom_T_ee_pregrasp; }
  const ControllerOutputs& outputs() const { return out_; }

 private:
  /// Takes a fresh task from the inputs: validates it, starts a FETCH
  /// (resetting what the task owns, SEARCH from kPrepare), or cancels.
  void HandleTask(const ControllerInputs& in);
  /// The fault checks listed above; false when the task just failed.
  bool CheckFaults(const ControllerInputs& in);
  /// A bumper contact the current phase recovers from (max_bumper_recoveries).
  bool RecoverFromBumper(const ControllerInputs& in);
  void StepPhase(const ControllerInputs& in);
  /// The status output, after the safety limits (`hold`: this cycle's
  /// outputs were held).
  void ReportStatus(const ControllerInputs& in, bool hold);

  ServoConfig config_;
  // The acceleration limits' time step: the time since the previous Step,
  // at most two periods (nominal_dt_s_ on the first Step, or when the time
  // did not advance). vsgrasp-controller runs a period's cycle early when a
  // detection arrives, so two commands may follow each other by much less
  // than a period, and a fixed 1/rate would let the base accelerate up to
  // period / gap times its limit between them.
  double nominal_dt_s_;
  double dt_s_;
  std::int64_t prev_step_utime_ = -1;
  HomographyLookAndMove default_solver_;
  ControllerContext ctx_;
  Phases phases_;
  SafetyLimitsMemory limits_memory_;
  /// Since when the base or arm status has been stale (-1: it is not).
  std::int64_t stale_since_utime_ = -1;
  ControllerOutputs out_;
};

/// Validates a task (name two letters, serial [1-9A-Za-z], task_id > 0, known
/// action, finite delivery pose). Writes a one-line reason when it fails.
bool ValidateTask(const TaskInput& task, char* reason);

}  // namespace vsgrasp
