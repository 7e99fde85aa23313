#pragma once

// Every setting of the switching servo (ServoController, servo_controller.h):
// gains, tolerances, timeouts and the per-phase choices, in the units their
// names say. Plain structs of plain fields, as AprilTag exposes its knobs.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "common/math/approach_law.h"
#include "common/math/kinematics.h"
#include "controller/base_motion.h"
#include "controller/controller_io.h"
#include "controller/desired_grasp.h"
#include "controller/look_and_move.h"
#include "controller/odometry_calibration.h"
#include "controller/safety.h"
#include "controller/search_memory.h"

namespace vsgrasp {

/// The reference's alternative to DesiredGrasp's features: a desired image
/// recorded at the grasp pose (normalized points by id, ring centre and area).
/// The grasp geometry (standoff, gripper) still comes from the payload.
struct TaughtImage {
  bool enabled = false;
  ApproachFeatures features;
  double depth_cm = 25.0;  ///< Z* at the taught pose
  int count = 0;
  std::array<std::int32_t, kMaxMarkPoints> ids{};
  std::array<Eigen::Vector2d, kMaxMarkPoints> normalized{};
};

/// Simulated robot's hand-eye (simulator/models/robot.xml, camera eye_in_hand):
/// 6 cm along -x_E, 10 cm behind the TCP, ER_c = [-y_E x_E z_E] RotX(-5 deg).
Transform DefaultEeTCam();

struct ServoConfig {
  double rate_hz = 100.0;
  CameraIntrinsics camera;
  Transform ee_T_cam = DefaultEeTCam();
  /// docs/method.md §5's gains (approach_law.h documents their units).
  ApproachGains gains;
  /// Z* for the depth estimate: true takes it from the desired grasp (known
  /// geometry), false uses gains.desired_depth_cm (the reference's guess, 25 cm).
  bool depth_from_desired_grasp = true;
  /// Multiplies the Z* above (for a decoded mark): 1 is the guess as is. The
  /// reference's experiment guessed 25 cm against a true 31 cm (0.81); campaigns
  /// draw it in [0.7, 1.3] to test the law's robustness to a wrong depth guess.
  double depth_guess_scale = 1.0;
  GraspConfig grasp;
  TaughtImage taught;
  PowercubeLimits arm_limits;
  BaseLimits base_limits;
  BaseMotionConfig motion;
  HomographyLookAndMoveOptions look_and_move;

  // Safety.
  double max_detection_age_s = 0.2;
  /// A status is stale when its source has missed several of its periods:
  /// ARM_STATUS comes at 100 Hz (10 periods of scheduling slack); BASE_STATUS
  /// carries the time its data was measured, and the slowest shipped base, an
  /// ARCOS robot, measures every 100 ms (its SIP cycle): 2.5 periods, the
  /// margin the base driver gives its own comm fault (status_timeout_s).
  double max_arm_status_age_s = 0.1;
  double max_base_status_age_s = 0.25;
  double stale_status_fail_s = 1.0;

  // SEARCH.
  double prepare_timeout_s = 30.0;
  double search_w_rad_s = 0.4;
  double search_timeout_s = 40.0;
  /// Turn once in place before searching, to measure the yaw scale of the
  /// track odometry from rings that cross the image twice (TurnSurvey). It
  /// costs one revolution (~13 s at 0.5 rad/s) and takes the 2-10 % yaw slip
  /// out of every later turn: MOVE's, and DELIVER's ~360 degrees of turning.
  bool survey_turn = true;
  double survey_w_rad_s = 0.5;
  /// The survey ends without a measurement (the yaw scale stays 1) when
  /// TurnSurvey::exhausted says so (no ring in sight, or none came round
  /// alike), and at the latest after this much odometric turn.
  double survey_max_turn_rad = 6.0 * M_PI;
  /// Every later turn in place of SEARCH (kTurn) measures the yaw scale again
  /// the same way, and a larger one than held by resurvey_min_gain replaces
  /// it: an obstruction only takes turn away, and a survey the arm brushed
  /// furniture in measured low. A scale measured low rotates the odometry
  /// frame, and SEARCH's memory with it, by the shortfall at every revolution,
  /// so remembered marks are looked for where they are not.
  bool resurvey_turns = true;
  double resurvey_min_gain = 0.01;
  TurnSurveyOptions survey;
  /// theta4..6 while searching: z_E forward and level (theta6 = theta4 - pi/2
  /// with theta5 = 0), so the camera, tilted 5 deg down from z_E
  /// (DefaultEeTCam), looks from about 44 cm up over +10..-21 deg: marks on a
  /// coffee table or shelf 1-3 m away (label heights 0.4-0.7 m) and on the
  /// floor from 1.5 m lie in view. Pitched further down, the top of the image
  /// comes level with the camera and marks above it go unseen.
  Eigen::Vector3d search_arm_rad = Eigen::Vector3d(0.9, 0.0, 0.9 - M_PI / 2);

  // APPROACH.
  double lost_timeout_s = 1.0;
  int max_search_returns = 3;
  /// A decoded mark of another object is remembered by its position (odometry
  /// frame, from its decoded diameter and area); a ring whose viewing ray
  /// passes within this distance of a remembered one is that mark and ignored.
  /// (Objects on one table stand ~20 cm apart; a bearing alone confuses them
  /// once the robot has moved.)
  double reject_radius_cm = 10.0;
  /// An undecoded ring seen more than this far off its normal (outer ellipse
  /// axis ratio below its cosine) is approached only when no other ring is in
  /// view: driving straight at it keeps that angle all the way in (the eye-
  /// fixed law holds the bearing), and a ring on a shelf seen that obliquely
  /// leads the base into the furniture in front of it.
  double oblique_candidate_rad = 50.0 * M_PI / 180.0;
  /// An undecoded ring being approached that comes to be seen more than this
  /// far off its normal (the base curved onto its side) is left, and
  /// remembered like a rejected mark.
  double oblique_abandon_rad = 56.0 * M_PI / 180.0;
  /// A front bumper contact while approaching a ring whose code is not read
  /// yet (furniture between the robot and that ring, which the robot cannot
  /// see) is not the end of the task: the base backs off backoff_cm, the ring
  /// is remembered like a rejected mark, and SEARCH goes on. So is one while
  /// SEARCH turns in place (a corner of the base swept into the table): move
  /// backoff_cm away from it (back from a front contact, forward from a rear
  /// one) and turn the other way. So is a front contact while MOVE drives to
  /// the pre-grasp (turning in
  /// place beside the table swept a corner of the base into it): the base
  /// backs off backoff_cm and plans the motion again from there, through the
  /// point move_via_back_cm behind the pre-grasp (turning there, away from
  /// the table, and driving straight in) unless that turns
  /// move_via_recovery_extra_rad more than the direct way. At most
  /// max_bumper_recoveries times per task; any other contact fails the task.
  int max_bumper_recoveries = 3;
  double backoff_cm = 15.0;
  /// A held arm pushed off its position by more than this while SEARCH turns
  /// in place (the survey or kTurn) is a contact like a front bumper's: the
  /// gripper, ~48 cm out in the search posture, swept into a wall the base
  /// clears (no bumper sees it). It counts against max_bumper_recoveries and
  /// is recovered from in the same way (back off, turn the other way, a
  /// survey over again). Unnoticed, the tracks go on turning while the base
  /// stalls, and the heading lost (tens of degrees) is one no later
  /// correction sees (the survey re-bases the yaw from its start, or measures
  /// its scale across the stall): the object is released that far from the
  /// delivery pose. In the simulation the held modules move ~10 mrad in such a
  /// contact and < 0.01 mrad in a free turn; <= 0 disables the check.
  double arm_contact_rad = 0.004;
  double backoff_timeout_s = 10.0;
  /// After a ring turns out to be another object's (or unreachable), or a
  /// whole revolution in place finds nothing to approach, SEARCH looks at the
  /// next ring it remembers (SearchMemory::Best) from where it first saw the
  /// rings, the vantage point (where SEARCH began), driving back there when
  /// it is more than this far away: beside the rejected ring the next one is
  /// often out of view (below the camera, a table's width off).
  double vantage_return_cm = 30.0;
  /// Ring diameter assumed for the depth estimate of a ring whose code is not
  /// read yet (the scene's marks are 36-64 mm).
  double undecoded_diameter_mm = 50.0;
  /// Give up on a ring whose code never decodes once it covers this image fraction.
  double undecoded_max_area_fraction = 0.12;
  double law_failure_timeout_s = 0.5;
  /// LOOK starts only with the ring's centre at least this many outer radii
  /// (from its area) inside the image, and the ring not flagged as cut.
  double look_border_margin = 1.3;
  double approach_timeout_s = 120.0;

  // LOOK.
  /// The known arm movement q_c' - q_c (theta4..6). theta4 and theta6 by the same
  /// angle translates the camera by ~28.5 cm * angle at nearly constant attitude.
  Eigen::Vector3d look_delta_rad = Eigen::Vector3d(0.2, 0.0, 0.2);
  /// The other known movement, when look_delta_rad would lower the gripper or
  /// lose the ring: the roll theta5 swings the bent forearm, and the camera,
  /// sideways by a few cm.
  Eigen::Vector3d look_delta_alt_rad = Eigen::Vector3d(0.0, 0.25, 0.0);
  double settle_s = 0.3;
  /// Frames averaged per snapshot: pixel noise drops by sqrt(frames), and the
  /// tilt of a small mark is what noise hurts most in docs/method.md §4.2.
  int snapshot_frames = 8;
  int min_points = 6;
  double look_timeout_s = 15.0;
  int snapshot_attempts = 3;

  // MOVE.
  double arm_tolerance_rad = 0.01;
  double arm_rest_rad_s = 0.02;
  /// A motion (or a stage of one) taking longer than this fails; MOVE as a
  /// whole, its corrections and sweeps included, gets move_phase_timeout_s.
  double move_timeout_s = 60.0;
  double move_phase_timeout_s = 150.0;
  /// Verification snapshots at the pre-grasp and corrective moves (an
  /// iterative look-and-move: each measures the camera's error to c* afresh).
  int max_corrections = 3;
  double correction_tolerance_cm = 0.5;
  double correction_tolerance_rad = 0.02;
  /// MOVE drives an IK answer (theta1, d2, theta3) as FewestTurns does: a goal
  /// behind the base is reached by reversing instead of two turns of ~pi. A
  /// track's slip makes the turns the least accurate part of a move on
  /// odometry: a turn of ~pi there and back on a yaw scale 10 % off leaves the
  /// camera cm and tens of degrees from c*, the mark out of view.
  bool move_may_reverse = true;
  /// MOVE's motions to the pre-grasp (the first and each correction) take
  /// RouteWithFewestTurns with this back_cm (0: the direct move always) and
  /// min_saving_rad. A lateral correction of a few cm the direct way is a
  /// turn of ~85 deg there and back, each adding the tracks' slip, and a turn
  /// in place beside the table can sweep the base's corner into it.
  double move_via_back_cm = 20.0;
  double move_via_min_saving_rad = 0.2;
  double move_via_recovery_extra_rad = 1.0;
  /// When the verification at the pre-grasp sees no frame of the mark for
  /// verify_look_s, the base backs off verify_backoff_cm (straight, 0: not),
  /// then turns in place to look around the planned heading, by
  /// +-verify_sweep_step_rad, +-2x, ... +-verify_sweep_steps x, waiting
  /// verify_sweep_look_s at each stop for a frame of the mark, then verifies
  /// and corrects from the first view of it. Seen nowhere: FAILED (a grasp
  /// without a view closed the gripper on nothing). The defaults reach +-0.51
  /// rad, more than the image's half width (0.37 rad), in ~25 s. Why back off
  /// first: at the pre-grasp the mark is 20-30 cm from the camera, which the
  /// arm holds ~50 cm ahead of the turning axis; a mark ~10 cm beside its
  /// place can stay out of view with the base turned 30-odd deg toward it,
  /// and is in view 15 cm further back.
  double verify_backoff_cm = 15.0;
  /// The verification takes the mark's plane from its own view when the
  /// payload gives the printed diameter (PlaneFromMetricHomography): no
  /// odometry between LOOK and the pre-grasp enters the camera's error.
  bool verify_plane_from_view = true;
  /// LOOK likewise takes the plane from its second view alone, when the
  /// payload gives the printed diameter, instead of from the two views and the
  /// arm's movement between them (docs/method.md §4.2 step 1, the reference's way).
  bool look_plane_from_view = true;
  double verify_look_s = 3.0;
  int verify_sweep_steps = 3;
  double verify_sweep_step_rad = 0.17;
  double verify_sweep_look_s = 0.6;
  /// Before that: a ring cut by the image border where the mark should show
  /// whole is taken for the mark, its offset from c*'s image of the mark (at
  /// c*'s depth) for the move's miss, and the grasp planned again for the mark
  /// shifted by it, up to max_recenters times a task, when the shift is at most
  /// recenter_max_cm (beyond that the ring is another's, or the view too wrong).
  int max_recenters = 3;
  double recenter_max_cm = 12.0;
  /// Beyond this camera error after the last correction the grasp would miss
  /// (the jaws leave ~1 cm each side): FAILED instead of a blind grasp.
  double grasp_max_error_cm = 1.5;

  // GRASP.
  double gripper_speed_cm_s = 4.0;
  double gripper_timeout_s = 8.0;
  double width_tolerance_cm = 0.3;
  /// Closing below this width without object_detected: nothing was grasped.
  double empty_width_cm = 0.3;

  // LIFT.
  double lift_cm = 8.0;
  double hold_s = 2.0;

  // DELIVER.
  double deliver_timeout_s = 120.0;
  /// Drive back along the path the base came by (Breadcrumbs), reversing
  /// away from the table, to where the task began, then to the delivery pose;
  /// false drives there in a straight line after a turn in place.
  bool deliver_retrace = true;
  /// A leg of the way back skips crumbs within this distance of it; the
  /// waypoints between legs are reached to 3 cm and 0.05 rad, not stopped at.
  double retrace_tolerance_cm = 8.0;
};

}  // namespace vsgrasp
