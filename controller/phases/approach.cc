#include "controller/phases/approach.h"

#include <cmath>
#include <cstdint>

#include "common/math/approach_law.h"
#include "controller/phases/phases.h"
#include "controller/target_tracking.h"

namespace vsgrasp {

void ApproachPhase::Enter(ControllerContext& ctx) { ctx.clock.EnterPhase(Phase::kApproach); }

namespace {

// The tracked ring as this frame shows it.
void NoteSighting(const ServoConfig& config, const MarkInput& m, std::int64_t image_utime,
                  TrackedMark* tracked) {
  tracked->last_center = m.center_normalized;
  tracked->last_seen_utime = image_utime;
  tracked->last_m00_px = m.m00_px;
  tracked->last_axis_ratio = m.axis_ratio;
  tracked->last_whole = RingWhollyInView(config, m);
}

}  // namespace

bool ApproachPhase::FollowRing(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  TrackedMark& tracked = ctx.mark;
  if (!(in.detections.image_utime != tracked.last_frame_utime && in.detections.image_utime >= 0))
    return true;
  tracked.last_frame_utime = in.detections.image_utime;
  bool identified_now = false;
  int i = FindTarget(ctx, in, &identified_now);
  if (i >= 0 && !tracked.identified && !identified_now &&
      in.detections.marks[i].axis_ratio < std::cos(config.oblique_abandon_rad)) {
    // The undecoded ring is now seen too far off its normal to be the way
    // in (oblique_candidate_rad): leave it as if it had decoded as another's.
    Reject(ctx, in, in.detections.marks[i]);
    tracked.tracked_rejected = true;
    i = -1;
  }
  if (i >= 0) {
    const MarkInput& m = in.detections.marks[i];
    if (identified_now && !tracked.identified) {
      if (!IdentifyTarget(ctx, in, m)) return false;
    }
    NoteSighting(config, m, in.detections.image_utime, &tracked);
  } else if (!tracked.identified && tracked.tracked_rejected) {
    // The ring being approached decoded as another object's: approach the
    // largest other candidate in this frame at once, else search, turning
    // toward the last candidate seen. A rejection is not a loss (it does
    // not count toward max_search_returns).
    tracked.tracking = false;
    ctx.search.have_aim = false;  // any ring in this frame will do
    const int j = FindTarget(ctx, in, &identified_now);
    if (j < 0) {
      phases.search.SearchOn(ctx);
      return false;
    }
    const MarkInput& m = in.detections.marks[j];
    if (identified_now && !IdentifyTarget(ctx, in, m)) return false;
    tracked.tracking = true;
    NoteSighting(config, m, in.detections.image_utime, &tracked);
  }
  return true;
}

void ApproachPhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  TrackedMark& tracked = ctx.mark;
  CycleCommands& cmd_out = ctx.commands;
  const double age_s = ctx.clock.Elapsed(in.detections.image_utime);
  if (!FollowRing(ctx, phases, in)) return;
  if (ctx.clock.Elapsed(tracked.last_seen_utime) > config.lost_timeout_s) {
    ++ctx.search.search_attempts;
    if (ctx.search.search_attempts > config.max_search_returns) {
      ctx.Fail("mark lost %d times during APPROACH", ctx.search.search_attempts);
      return;
    }
    SetSearchTurn(ctx, false);
    tracked.tracking = false;
    // An identified target is looked for where it was seen (and, failing
    // that, from the vantage point); a lost undecoded ring by any ring.
    ctx.search.have_aim = false;
    if (tracked.identified) AimNext(ctx);
    phases.search.Enter(ctx, SearchPhase::Stage::kTurn);
    return;
  }
  if (ctx.clock.PhaseTime() > config.approach_timeout_s) {
    ctx.Fail("APPROACH timed out after %.0f s", config.approach_timeout_s);
    return;
  }
  // Safety: a detection older than max_detection_age_s stops the base.
  if (age_s > config.max_detection_age_s) {
    cmd_out.hold_reason = "detection stale";
    cmd_out.Base(0.0, 0.0);
    cmd_out.ArmHold();
    return;
  }
  if (!tracked.identified && tracked.last_m00_px > config.undecoded_max_area_fraction *
                                                       config.camera.width * config.camera.height) {
    ctx.Fail("ring approached to %.0f px^2 but its code never decoded as %c%c%c",
             tracked.last_m00_px, ctx.task.name[0], ctx.task.name[1], ctx.task.serial);
    return;
  }
  ApproachFeatures current;
  current.center_normalized = tracked.last_center;
  current.area = tracked.last_m00_px;
  ApproachGains gains = config.gains;
  if (!tracked.identified) {
    // Z* for the placeholder m00*: Z_hat = Z* sqrt(m00*/m00) is then the depth
    // of a fronto-parallel ring of undecoded_diameter_mm with area m00.
    gains.desired_depth_cm = RingDepthFromAreaCm(config.undecoded_diameter_mm,
                                                 tracked.desired_features.area, config.camera);
  } else {
    gains.desired_depth_cm = config.depth_guess_scale * (config.depth_from_desired_grasp
                                                             ? tracked.desired_depth_cm
                                                             : config.gains.desired_depth_cm);
  }
  const UnicycleApproachCommand cmd = ComputeUnicycleApproach(
      current, tracked.desired_features, ArmJoints(in), config.ee_T_cam, gains);
  tracked.last_law = cmd.law;
  if (cmd.law.status != ApproachStatus::kOk) {
    if (tracked.law_failing_since_utime < 0) tracked.law_failing_since_utime = ctx.clock.now_utime;
    if (ctx.clock.Elapsed(tracked.law_failing_since_utime) > config.law_failure_timeout_s) {
      ctx.Fail("approach law failing: %s", ToString(cmd.law.status));
      return;
    }
    cmd_out.Base(0.0, 0.0);
    cmd_out.ArmHold();
    return;
  }
  tracked.law_failing_since_utime = -1;
  // docs/method.md §4.1 switches on the area alone; LOOK also needs the whole mark in
  // the image (its snapshots take the mark's points), so with the ring cut by
  // the border the law goes on: e2 >= 0 drives the base back a little while
  // the arm centres the ring.
  if (tracked.identified && cmd.law.switch_to_grasp && tracked.last_whole) {
    cmd_out.Base(0.0, 0.0);
    cmd_out.ArmHold();
    phases.look.Enter(ctx);
    return;
  }
  cmd_out.Base(cmd.v_cm_s, cmd.w_rad_s);
  cmd_out.ArmVelocity(cmd.arm_rates_rad_s);
  cmd_out.joint_rates = cmd.law.qdot;
}

bool ApproachPhase::RecoverFromBumper(ControllerContext& ctx, Phases& phases,
                                      const ControllerInputs& in) {
  if (ctx.mark.identified || !ctx.mark.tracking || in.base.bumper_rear) return false;
  ++ctx.contact.count;
  ctx.contact.rear = false;
  // Remember the ring being approached as unreachable from here: its position
  // from its last image (centre, area) at the undecoded diameter.
  blocked_ring_.center_normalized = ctx.mark.last_center;
  blocked_ring_.m00_px = ctx.mark.last_m00_px;
  blocked_ring_.payload = PayloadInput{};
  blocked_ring_.num_points = 0;
  Reject(ctx, in, blocked_ring_);
  ctx.mark.tracking = false;
  phases.search.EnterBackOffFromApproach(ctx);
  return true;
}

}  // namespace vsgrasp
