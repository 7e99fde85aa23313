#pragma once

// DELIVER: carry the object to the task's delivery pose, lower it, release it
// -> DONE.
//
// The way there (deliver_retrace): back along the path the base came by
// (Breadcrumbs, breadcrumbs.h), reversing away from the table, to where the
// task began, legs skipping crumbs within retrace_tolerance_cm, the waypoints
// between legs reached coarsely (3 cm, 0.05 rad, no stop); then the delivery
// pose itself at full precision, reversed to when it lies behind. Without the
// retrace: turn toward the delivery point, drive there, turn to its heading.
//
// Stages: kDrive (object held: object_detected, else FAILED), kLower (the arm
// back to its joints at the grasp), kRelease (open; gripper_timeout_s).
// deliver_timeout_s for the whole phase.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "controller/controller_context.h"

namespace vsgrasp {

struct Phases;

class DeliverPhase {
 public:
  enum class Stage : std::int8_t { kDrive, kLower, kRelease };

  /// Enters DELIVER: plans the route from the current pose and starts its first leg.
  void Enter(ControllerContext& ctx);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

  Stage stage() const { return state_.stage; }
  int route_size() const { return state_.route_count; }
  const Eigen::Vector2d& waypoint_cm(int i) const { return state_.route_cm[i]; }

 private:
  struct State {
    Stage stage = Stage::kDrive;
    /// The waypoints (odom, cm); the last one is the delivery point.
    std::array<Eigen::Vector2d, 17> route_cm{};
    int route_count = 0;
    int route_next = 0;
  };

  /// base_goal for the leg to route_cm[route_next].
  void StartLeg(ControllerContext& ctx);

  State state_;
};

}  // namespace vsgrasp
