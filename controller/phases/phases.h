#pragma once

// The phase objects of ServoController (docs/method.md §4), one per phase with logic:
// each keeps its own state and stage, reset when it is entered, and is
// stepped with the shared ControllerContext. A phase hands over to the next by
// entering it (phases.<next>.Enter(ctx, ...)); IDLE, DONE and FAILED have no
// logic and are entered on the clock alone (PhaseClock::EnterPhase,
// ControllerContext::Fail).

#include "controller/phases/approach.h"
#include "controller/phases/deliver.h"
#include "controller/phases/grasp.h"
#include "controller/phases/lift.h"
#include "controller/phases/look.h"
#include "controller/phases/move.h"
#include "controller/phases/search.h"

namespace vsgrasp {

struct Phases {
  explicit Phases(const ServoConfig& config) : search(config) {}

  SearchPhase search;
  ApproachPhase approach;
  LookPhase look;
  MovePhase move;
  GraspPhase grasp;
  LiftPhase lift;
  DeliverPhase deliver;
};

}  // namespace vsgrasp
