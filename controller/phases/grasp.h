#pragma once

// GRASP: open the gripper to the payload's length + clearance
// (DesiredGrasp::open_width_cm), insert along z_E from the pre-grasp to the
// grasp pose, close with the payload's force (H/L/M/S/T -> N,
// GraspConfig::force_n) -> LIFT.
//
// Stages: kOpen (gripper_timeout_s), kInsert (one straight drive with the arm
// as it is when possible, PlanInsertion; else the IK of the grasp pose;
// move_timeout_s), kClose (object_detected; closing below empty_width_cm
// without it, or gripper_timeout_s -> FAILED). GRASP ignores the bumpers: its
// insertion may touch.

#include <cstdint>

#include "controller/controller_context.h"

namespace vsgrasp {

struct Phases;

class GraspPhase {
 public:
  enum class Stage : std::int8_t { kOpen, kInsert, kClose };

  /// Enters GRASP at kOpen.
  void Enter(ControllerContext& ctx);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

  Stage stage() const { return stage_; }

 private:
  void EnterStage(ControllerContext& ctx, Stage stage);
  /// The insertion as one straight drive with the arm as it is (base_goal,
  /// arm_target_rad); false when the grasp pose is not at the pre-grasp's
  /// height and pitch, or no such drive reaches it.
  bool PlanInsertion(ControllerContext& ctx, const ControllerInputs& in);

  Stage stage_ = Stage::kOpen;
};

}  // namespace vsgrasp
