#pragma once

// LIFT: raise the grasp centre lift_cm with the base still (arm only:
// PlanLift), hold it hold_s with the payload's grip force, then DELIVER.
// Losing the object (no object_detected) -> FAILED.
//
// Stages: kRaise (move_timeout_s), kHold.

#include <cstdint>

#include "controller/controller_context.h"

namespace vsgrasp {

struct Phases;

/// Arm joints (ctx.arm_target_rad) that raise the grasp centre lift_cm from
/// the current pose with the base still; false (reason written) when out of
/// the arm's limits or reach.
bool PlanLift(ControllerContext& ctx, const ControllerInputs& in);

class LiftPhase {
 public:
  enum class Stage : std::int8_t { kRaise, kHold };

  /// Enters LIFT at kRaise; ctx.arm_target_rad is the lift (PlanLift).
  void Enter(ControllerContext& ctx);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

  Stage stage() const { return stage_; }

 private:
  Stage stage_ = Stage::kRaise;
};

}  // namespace vsgrasp
