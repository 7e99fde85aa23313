#pragma once

// MOVE (docs/method.md §4.2, the motion to the pre-grasp, made iterative): the base
// turns theta1, drives d2, turns theta3 on odometry while the arm ramps to
// theta4..6 (the plan LOOK made, grasp_planning.h); then a verification
// snapshot measures the camera's error to c* and, above
// correction_tolerance_cm / _rad, plans and drives a correction from that view
// (max_corrections times). The error left must be under grasp_max_error_cm
// -> GRASP.
//
// Stages:
//   kMotion        drive the plan (base_goal, arm_target_rad).
//   kVerifySettle  rest for settle_s, then a snapshot of the mark. None within
//                  verify_look_s: a ring cut by the border moves the plan by
//                  the cut ring's offset (max_recenters, recenter_max_cm);
//                  otherwise back off verify_backoff_cm, then turn to look
//                  (+-verify_sweep_step_rad, +-2x, ... verify_sweep_steps).
//   kVerifySweep   one stop of that back-off and sweep.
//   kBackOff       after a front bumper contact in kMotion or kVerifySweep:
//                  back off backoff_cm, then plan the same pre-grasp again by
//                  the route through the point behind it (RouteChoice::kPreferred).
// A stage over move_timeout_s, or MOVE over move_phase_timeout_s -> FAILED.

#include <cstdint>

#include "controller/controller_context.h"
#include "controller/snapshot.h"

namespace vsgrasp {

struct Phases;

class MovePhase {
 public:
  enum class Stage : std::int8_t { kMotion, kVerifySettle, kVerifySweep, kBackOff };

  /// Enters MOVE at kMotion (the plan LOOK made), its state reset.
  void Enter(ControllerContext& ctx);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);
  /// A front bumper contact while driving (kMotion, kVerifySweep): backs off
  /// (kBackOff) and returns true; false otherwise. The caller checks
  /// max_bumper_recoveries.
  bool RecoverFromBumper(ControllerContext& ctx, bool rear);

  Stage stage() const { return state_.stage; }
  bool backing_off() const { return state_.stage == Stage::kBackOff; }

 private:
  struct State {
    Stage stage = Stage::kMotion;
    /// Since when base and arm have been at rest (-1: not at rest).
    std::int64_t rest_since_utime = -1;
    Snapshot verify_snapshot;
    /// The back-off and sweep: stops made (0: none), and the heading it is about.
    int sweep_stop = 0;
    double sweep_yaw0_rad = 0.0;
    int corrections = 0;
    /// RecenterOnCutRing moves made.
    int recenters = 0;
  };

  void EnterStage(ControllerContext& ctx, Stage stage);
  void StepMotion(ControllerContext& ctx, const ControllerInputs& in);
  void StepBackOff(ControllerContext& ctx, const ControllerInputs& in);
  void StepVerifySweep(ControllerContext& ctx, const ControllerInputs& in);
  void StepVerifySettle(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);
  /// No snapshot of the mark came at the pre-grasp: recenters on a cut ring,
  /// or starts the next stop of the back-off and sweep, or FAILS.
  void LookAround(ControllerContext& ctx, const ControllerInputs& in);
  /// At a pre-grasp that shows the mark only cut by the image border: plans
  /// the grasp again for the mark shifted by where that ring is seen against
  /// where c* shows the mark (ServoConfig::max_recenters).
  bool RecenterOnCutRing(ControllerContext& ctx, const ControllerInputs& in);

  State state_;
};

}  // namespace vsgrasp
