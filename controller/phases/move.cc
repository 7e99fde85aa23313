#include "controller/phases/move.h"

#include <cmath>
#include <cstring>

#include "common/math/rotation.h"
#include "controller/grasp_planning.h"
#include "controller/phases/phases.h"

namespace vsgrasp {

void MovePhase::Enter(ControllerContext& ctx) {
  ctx.clock.EnterPhase(Phase::kMove);
  state_ = State{};
  EnterStage(ctx, Stage::kMotion);
}

void MovePhase::EnterStage(ControllerContext& ctx, Stage stage) {
  state_.stage = stage;
  ctx.clock.EnterStage();
  state_.rest_since_utime = -1;
}

bool MovePhase::RecoverFromBumper(ControllerContext& ctx, bool rear) {
  if (!(state_.stage == Stage::kMotion || state_.stage == Stage::kVerifySweep) || rear)
    return false;
  ++ctx.contact.count;
  ctx.contact.rear = false;
  ctx.base_goal.Set(ctx.base_pose(), 0.0, -ctx.config.backoff_cm, 0.0);
  EnterStage(ctx, Stage::kBackOff);
  return true;
}

void MovePhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  if (ctx.clock.StageTime() > config.move_timeout_s ||
      ctx.clock.PhaseTime() > config.move_phase_timeout_s) {
    ctx.Fail("MOVE timed out after %.0f s (%.0f s in its %s)", ctx.clock.PhaseTime(),
             ctx.clock.StageTime(),
             state_.stage == Stage::kMotion        ? "motion"
             : state_.stage == Stage::kVerifySweep ? "sweep"
             : state_.stage == Stage::kBackOff     ? "back-off"
                                                   : "verification");
    return;
  }
  switch (state_.stage) {
    case Stage::kMotion:
      StepMotion(ctx, in);
      return;
    case Stage::kBackOff:
      StepBackOff(ctx, in);
      return;
    case Stage::kVerifySweep:
      StepVerifySweep(ctx, in);
      return;
    case Stage::kVerifySettle:
      StepVerifySettle(ctx, phases, in);
      return;
  }
}

void MovePhase::StepMotion(ControllerContext& ctx, const ControllerInputs& in) {
  const bool base_done = ctx.TrackBaseGoal(in);
  ctx.commands.ArmRamp(ctx.arm_target_rad);
  if (base_done && ctx.ArmReached(in, ctx.arm_target_rad)) {
    state_.verify_snapshot.frames = 0;
    ctx.mark.last_center = ctx.grasp.desired.features.center_normalized;  // where c* sees it
    state_.sweep_stop = 0;
    EnterStage(ctx, Stage::kVerifySettle);
  }
}

void MovePhase::StepBackOff(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  // Away from what the bumper touched, the arm held; then the same pre-grasp
  // again, by the route that turns away from the table.
  ctx.commands.ArmHold();
  if (!ctx.TrackBaseGoal(in)) {
    if (ctx.clock.StageTime() > config.backoff_timeout_s)
      ctx.Fail("bumper contact in MOVE, and backing off %.0f cm did not finish in %.0f s",
               config.backoff_cm, config.backoff_timeout_s);
    return;
  }
  const bool planned =
      PlanMotionTo(ctx, in, ctx.grasp.odom_T_ee_pregrasp, "pre-grasp", RouteChoice::kPreferred);
  if (!planned) {
    ctx.FailWithReason("bumper contact in MOVE, and after backing off: ");
    return;
  }
  state_.sweep_stop = 0;
  EnterStage(ctx, Stage::kMotion);
}

void MovePhase::StepVerifySweep(ControllerContext& ctx, const ControllerInputs& in) {
  ctx.commands.ArmRamp(ctx.arm_target_rad);
  if (ctx.TrackBaseGoal(in)) {
    state_.verify_snapshot.frames = 0;
    state_.rest_since_utime = -1;
    EnterStage(ctx, Stage::kVerifySettle);
  }
}

// Measures the camera's error to c* from a fresh snapshot and the mark's
// plane: from this view when the mark's printed size is known
// (PlaneFromSnapshot), else the plane known from LOOK carried into the
// current camera frame on odometry.
void MovePhase::StepVerifySettle(ControllerContext& ctx, Phases& phases,
                                 const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  GraspPlan& plan = ctx.grasp;
  ctx.commands.Base(0.0, 0.0);
  ctx.commands.ArmRamp(ctx.arm_target_rad);
  if (!ctx.BaseAtRest(in) || !ctx.ArmAtRest(in)) {
    state_.rest_since_utime = -1;
    return;
  }
  if (state_.rest_since_utime < 0) state_.rest_since_utime = ctx.clock.now_utime;
  if (ctx.clock.Elapsed(state_.rest_since_utime) < config.settle_s) return;
  Snapshot& snap = state_.verify_snapshot;
  if (!TakeSnapshot(ctx, in, state_.rest_since_utime, &snap)) {
    // Waiting for the first frame of the mark; once one came, for the rest.
    const double look_s =
        state_.sweep_stop == 0 ? config.verify_look_s : config.verify_sweep_look_s;
    if (snap.frames > 0 || ctx.clock.Elapsed(state_.rest_since_utime) < config.settle_s + look_s)
      return;
    LookAround(ctx, in);
    return;
  }
  snap.frames = 0;  // the next verification starts afresh
  state_.sweep_stop = 0;
  if (snap.count < config.min_points) {
    phases.grasp.Enter(ctx);
    return;
  }
  Plane plane;
  if (!config.verify_plane_from_view || !PlaneFromSnapshot(ctx, snap, &plane)) {
    const Transform odom_T_cam =
        snap.odom_T_base * ForwardKinematics(ApproachJointVector(snap.arm_rad)) * config.ee_T_cam;
    plane = TransformPlane(odom_T_cam.inverse() * plan.odom_T_cam_prime, plan.plane_in_cam_prime);
  }
  Transform cam_star_T_cam;
  if (!ComputeDesiredPose(ctx, snap, plane, plan.desired, &cam_star_T_cam)) {
    phases.grasp.Enter(ctx);
    return;
  }
  plan.cam_error_cm = cam_star_T_cam.translation().norm();
  plan.cam_error_rad = RotationAngleBetween(Eigen::Matrix3d::Identity(), cam_star_T_cam.linear());
  if ((plan.cam_error_cm > config.correction_tolerance_cm ||
       plan.cam_error_rad > config.correction_tolerance_rad) &&
      state_.corrections < config.max_corrections) {
    ++state_.corrections;
    // Correct from this view (other styles too, if this one is out of reach).
    const GraspStyle before = plan.desired.style;
    if (PlanFromView(ctx, in, snap, plane)) {
      EnterStage(ctx, Stage::kMotion);
      return;
    }
    plan.desired.style = before;
    char why[kReasonCapacity];
    std::memcpy(why, ctx.reason, sizeof(why));
    ctx.Fail("camera %.1f cm, %.1f deg from c* and no correction reachable: %s", plan.cam_error_cm,
             plan.cam_error_rad * 180.0 / M_PI, why);
    return;
  }
  if (plan.cam_error_cm > config.grasp_max_error_cm) {
    ctx.Fail("camera still %.1f cm from c* after %d corrections", plan.cam_error_cm,
             state_.corrections);
    return;
  }
  phases.grasp.Enter(ctx);
}

void MovePhase::LookAround(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  // The mark cut by the border: move by what its ring shows of the miss.
  if (state_.sweep_stop == 0 && RecenterOnCutRing(ctx, in)) {
    EnterStage(ctx, Stage::kMotion);
    return;
  }
  // No view of the mark where c* should show it whole: the move missed by
  // more than the image's half width. Back off, then look around.
  const bool back_off = config.verify_backoff_cm > 0.0;
  if (state_.sweep_stop >= (back_off ? 1 : 0) + 2 * config.verify_sweep_steps) {
    ctx.Fail(
        "MOVE: the mark is not in view at the pre-grasp, nor backed off %.0f cm and turned "
        "up to %.0f deg either way (odometry yaw scale %.3f)",
        back_off ? config.verify_backoff_cm : 0.0,
        config.verify_sweep_steps * config.verify_sweep_step_rad * 180.0 / M_PI,
        ctx.odometry.corrector.yaw_scale());
    return;
  }
  const PlanarPose& pose = ctx.base_pose();
  if (state_.sweep_stop == 0) state_.sweep_yaw0_rad = pose.yaw_rad;
  ++state_.sweep_stop;
  const int turn_stop = state_.sweep_stop - (back_off ? 1 : 0);  // 0: the back-off
  if (turn_stop == 0) {
    ctx.base_goal.Set(pose, 0.0, -config.verify_backoff_cm, 0.0);
  } else {
    const double side = turn_stop % 2 == 1 ? 1.0 : -1.0;
    const double offset = side * ((turn_stop + 1) / 2) * config.verify_sweep_step_rad;
    ctx.base_goal.Set(pose, WrapAngle(state_.sweep_yaw0_rad + offset - pose.yaw_rad), 0.0, 0.0);
  }
  EnterStage(ctx, Stage::kVerifySweep);
}

// The ring that the detector still fits at the border (its ellipse from the
// arcs off the border, so its centre is the mark's, docs/method.md §3) tells how far
// the move missed: its centre against c*'s image of the mark's centre, both at
// c*'s depth, is the mark's displacement across the view. The mark pose is
// shifted by it and the style chosen again (PlanForMark): a 4-DOF arm holds a
// pitch over only 5-10 cm of height, so the same style shifted is often out of
// reach. A cut edge at the world's bottom (the camera rolled) is one the
// sweep's turns cannot bring back. Rings decoded as another object's are not
// taken; of the rest, the one nearest where c* shows the mark.
bool MovePhase::RecenterOnCutRing(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  const DesiredGrasp& desired = ctx.grasp.desired;
  if (state_.recenters >= config.max_recenters || config.taught.enabled) return false;
  if (in.detections.image_utime <= state_.rest_since_utime) return false;
  const Eigen::Vector2d want = desired.features.center_normalized;
  int best = -1;
  double best_dist = 0.0;
  for (int i = 0; i < in.detections.num_marks; ++i) {
    const MarkInput& m = in.detections.marks[i];
    if (!(m.flags & kMarkFlagBorderCut) || !m.center_normalized.allFinite()) continue;
    if (m.payload.valid && !ctx.MatchesTask(m.payload)) continue;
    const double dist = (m.center_normalized - want).norm();
    if (best < 0 || dist < best_dist) {
      best = i;
      best_dist = dist;
    }
  }
  if (best < 0) return false;
  const Eigen::Vector2d seen = in.detections.marks[best].center_normalized;
  const double depth_cm = desired.depth_cm;
  const Eigen::Vector3d miss_in_cam(depth_cm * (seen.x() - want.x()),
                                    depth_cm * (seen.y() - want.y()), 0.0);
  const Transform odom_T_cam = ctx.OdomTBase() * ctx.BaseTCam(ArmJoints(in));
  const Eigen::Vector3d miss_in_odom = odom_T_cam.linear() * miss_in_cam;
  if (!miss_in_odom.allFinite() || miss_in_odom.norm() > config.recenter_max_cm) return false;
  // The mark pose the pre-grasp was planned for, shifted.
  Transform odom_T_mark = ctx.grasp.odom_T_ee_pregrasp * desired.mark_T_ee_pregrasp.inverse();
  odom_T_mark.translation() += miss_in_odom;
  if (!PlanForMark(ctx, in, odom_T_mark, odom_T_cam)) return false;
  ++state_.recenters;
  return true;
}

}  // namespace vsgrasp
