#pragma once

// Grasp planning for docs/method.md §4.2: from a view of the mark (a snapshot and the
// mark's plane in its camera frame) to the camera's desired pose c* (step 2),
// the mark's pose in the odometry frame, the grasp style, and the motions to
// the pre-grasp and grasp poses (IK from the current base pose: the base's
// turn / drive / turn as base_goal, theta4..6 as arm_target_rad).
//
//   0T_E* = 0T_E' ET_c (c*T_c')^-1 (ET_c)^-1      (docs/method.md §4.2)
//
// Poses are in the corrected odometry frame (odom_T_*), cm and rad. Each
// planner writes a one-line reason into ctx.reason and returns false when it
// has no answer; none allocates.

#include "controller/controller_context.h"
#include "controller/snapshot.h"

namespace vsgrasp {

/// How a motion to the pre-grasp may be routed (RouteWithFewestTurns): never
/// through the point move_via_back_cm behind it (kDirect); when that saves
/// move_via_min_saving_rad of turning (kWhenShorter); or unless it turns
/// move_via_recovery_extra_rad more (kPreferred: after a bumper contact in MOVE).
enum class RouteChoice : std::int8_t { kDirect, kWhenShorter, kPreferred };

/// The base joints of an IK answer as base_goal, routed as `route` allows
/// (and as FewestTurns drives them when ServoConfig::move_may_reverse).
void SetBaseGoalFromIk(ControllerContext& ctx, double theta1_rad, double d2_cm, double theta3_rad,
                       RouteChoice route = RouteChoice::kDirect);

/// IK of odom_T_ee_goal from the current base pose (InverseKinematics +
/// SelectSolution): sets base_goal and arm_target_rad. `what` names the goal
/// in the reason.
bool PlanMotionTo(ControllerContext& ctx, const ControllerInputs& in,
                  const Transform& odom_T_ee_goal, const char* what,
                  RouteChoice route = RouteChoice::kDirect);

/// The mark's plane in a snapshot's camera frame from that view alone, when its
/// points carry their place on the print (a payload with the printed diameter):
/// the homography from the print (cm) to the image, PlaneFromMetricHomography.
/// False when fewer than min_points have a place on the print.
bool PlaneFromSnapshot(ControllerContext& ctx, const Snapshot& snap, Plane* plane_in_cam);

/// docs/method.md §4.2 step 2: the pose of the snapshot's camera relative to c* from
/// its points and the mark's plane (the solver's EstimatePose), against the
/// desired grasp's (or the taught image's) points.
bool ComputeDesiredPose(ControllerContext& ctx, const Snapshot& snap, const Plane& plane_in_cam,
                        const DesiredGrasp& grasp, Transform* cam_star_T_cam);

/// docs/method.md §4.2 step 2 from a view, then the mark pose it measures (upright:
/// the object model's face is vertical, desired_grasp.h), and PlanForMark.
/// Sets the camera's error to c* (GraspPlan::cam_error_*).
bool PlanFromView(ControllerContext& ctx, const ControllerInputs& in, const Snapshot& view,
                  const Plane& plane_in_view);

/// Chooses the style again for the mark at odom_T_mark (SelectGraspStyle:
/// the straightest reachable insertion; then the current style and the
/// others in order) and plans the motion to its pre-grasp, the grasp being
/// reachable from there too; sets the grasp plan. The error reported is
/// odom_T_cam_now's to the planned style's c*.
bool PlanForMark(ControllerContext& ctx, const ControllerInputs& in, const Transform& odom_T_mark,
                 const Transform& odom_T_cam_now);

}  // namespace vsgrasp
