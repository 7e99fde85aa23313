#pragma once

// LOOK (docs/method.md §4.2 steps 1 and 2): with the base still, a snapshot of the
// mark (view c), the known arm movement q_c -> q_c' (look_delta_rad, or
// look_delta_alt_rad; sign and scale chosen to keep the ring in view), a
// second snapshot (view c'); then the mark's plane in c' (step 1: from the two
// views and the known movement through the LookAndMoveSolver, or, with the
// printed size known and look_plane_from_view, from the second view alone),
// the camera's pose relative to c* (step 2) and the motion to the pre-grasp
// (grasp_planning.h) -> MOVE.
//
// Stages: kSettleFirst (rest for settle_s, first snapshot), kArmMove (the
// known movement), kSettleSecond (rest, second snapshot). A snapshot with
// fewer than min_points identified points is taken again, snapshot_attempts
// times; look_timeout_s -> FAILED.

#include <Eigen/Core>
#include <cstdint>

#include "controller/controller_context.h"
#include "controller/snapshot.h"

namespace vsgrasp {

struct Phases;

class LookPhase {
 public:
  enum class Stage : std::int8_t { kSettleFirst, kArmMove, kSettleSecond };

  /// Enters LOOK at kSettleFirst, its state reset.
  void Enter(ControllerContext& ctx);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

  Stage stage() const { return state_.stage; }

 private:
  struct State {
    Stage stage = Stage::kSettleFirst;
    /// Since when base and arm have been at rest (-1: not at rest).
    std::int64_t rest_since_utime = -1;
    Snapshot first_snapshot;   // view c
    Snapshot second_snapshot;  // view c'
    int snapshot_failures = 0;
    /// Where the known movement is predicted to put the ring (normalized).
    Eigen::Vector2d predicted_center = Eigen::Vector2d::Zero();
  };

  void EnterStage(ControllerContext& ctx, Stage stage);
  /// Chooses the known movement (ctx.arm_target_rad); false when none keeps
  /// the ring in view.
  bool PlanLookMove(ControllerContext& ctx);
  /// docs/method.md §4.2 step 1 from the two snapshots (or the second alone), then
  /// step 2 and the motion to the pre-grasp (PlanFromView).
  bool PlanPregraspFromViews(ControllerContext& ctx, const ControllerInputs& in);

  State state_;
};

}  // namespace vsgrasp
