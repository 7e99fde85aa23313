#pragma once

// APPROACH (docs/method.md §4.1): the eye-fixed approach. Each cycle the unicycle
// approach law (ComputeUnicycleApproach, common/math/approach_law.h) drives
// the base (v cm/s, w rad/s) and the arm (theta4..6 rad/s) toward the desired
// features (DesiredGrasp's, or a taught image's): the ring's centre e1 and
// area error e2 = m00 - alpha m00*. It switches to LOOK once e2 >= 0 on an
// identified mark lying wholly in view.
//
// A ring whose code is not decoded yet is approached too (m00* a placeholder
// that keeps e2 < 0), with Z* the depth of a ring of undecoded_diameter_mm;
// when it decodes as another object's, or comes to be seen more than
// oblique_abandon_rad off its normal, it is left and SEARCH goes on. A mark
// unseen for lost_timeout_s goes back to SEARCH (max_search_returns times);
// approach_timeout_s, a law failing for law_failure_timeout_s, or an
// undecoded ring grown past undecoded_max_area_fraction of the image ->
// FAILED. A detection older than max_detection_age_s holds base and arm.

#include "controller/controller_context.h"

namespace vsgrasp {

struct Phases;

class ApproachPhase {
 public:
  void Enter(ControllerContext& ctx);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);
  /// A front bumper contact while approaching a ring not decoded yet
  /// (furniture between the robot and it): remembers the ring as unreachable
  /// and backs off into SEARCH. False when it does not apply. The caller
  /// checks max_bumper_recoveries.
  bool RecoverFromBumper(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

 private:
  /// Looks at a new frame: follows the tracked ring (identifying the target
  /// when it decodes), or, the ring rejected, takes another in view or goes
  /// back to SEARCH. False when the phase was left (SEARCH or FAILED).
  bool FollowRing(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

  MarkInput blocked_ring_;  // scratch for RecoverFromBumper (a member: ~5 KB)
};

}  // namespace vsgrasp
