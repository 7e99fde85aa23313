#pragma once

// What the phases of ServoController (controller/phases/) share: the task, the
// phase clock, the corrected odometry, the mark being servoed, SEARCH's memory,
// the grasp plan, the motion goals and the commands being built this cycle.
// A phase's own state lives in its phase object and is reset when the phase
// is entered; what outlives a phase lives here, in named groups, each saying
// when it is reset.
//
// Units and frames as everywhere in the controller: cm, rad, s; poses in the
// corrected odometry frame ("odom", OdometryCorrector) unless named otherwise;
// image points in normalized coordinates. Nothing here allocates or throws.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "common/math/approach_law.h"
#include "common/math/homography.h"
#include "common/math/kinematics.h"
#include "controller/base_motion.h"
#include "controller/breadcrumbs.h"
#include "controller/controller_io.h"
#include "controller/desired_grasp.h"
#include "controller/driver_bits.h"
#include "controller/look_and_move.h"
#include "controller/odometry_calibration.h"
#include "controller/phase.h"
#include "controller/safety.h"
#include "controller/search_memory.h"
#include "controller/servo_config.h"

namespace vsgrasp {

/// theta4..6 of an arm status, rad.
Eigen::Vector3d ArmJoints(const ControllerInputs& in);

/// M5 error code names ("tracking", "watchdog", ...), for reasons.
const char* ArmErrorName(std::int32_t code);

/// The phase machine's clock: the current cycle's time and when the current
/// phase and its current stage began (microseconds, the inputs' clock).
struct PhaseClock {
  std::int64_t now_utime = 0;
  Phase phase = Phase::kIdle;
  std::int64_t phase_start_utime = 0;
  std::int64_t stage_start_utime = 0;

  /// Seconds from since_utime to now.
  double Elapsed(std::int64_t since_utime) const {
    return static_cast<double>(now_utime - since_utime) * 1e-6;
  }
  double PhaseTime() const { return Elapsed(phase_start_utime); }
  double StageTime() const { return Elapsed(stage_start_utime); }
  /// A phase begins (with its first stage).
  void EnterPhase(Phase p) {
    phase = p;
    phase_start_utime = now_utime;
    stage_start_utime = now_utime;
  }
  void EnterStage() { stage_start_utime = now_utime; }
};

/// The FETCH task being carried out (set when it is accepted).
struct TaskState {
  bool active = false;
  std::int64_t id = 0;
  char name[3] = {0, 0, 0};
  char serial = 0;
  /// The delivery pose, in the driver's odometry frame (cm, rad).
  double deliver_x_cm = 0.0, deliver_y_cm = 0.0, deliver_yaw_rad = 0.0;
};

/// The track odometry, corrected (odometry_calibration.h): base_pose replaces
/// the driver's x, y, yaw everywhere in the phase logic. Reset per task,
/// except yaw_scale_measured.
struct OdometryState {
  OdometryCorrector corrector;
  PlanarPose base_pose;
  /// A yaw scale was measured (by the survey or a later turn); set once, not
  /// reset by a new task.
  bool yaw_scale_measured = false;
};

/// The mark being servoed on (FindTarget, target_tracking.h) and the
/// approach law's view of it. What the task start resets is listed in
/// ServoController::HandleTask; the rest carries over.
struct TrackedMark {
  /// The task's object was decoded (its code read) this task.
  bool identified = false;
  /// A ring is being followed from frame to frame.
  bool tracking = false;
  /// The tracked ring in the newest frame that showed it: centre
  /// (normalized), area (px^2), outer ellipse axis ratio, and whether it lies
  /// wholly in view (RingWhollyInView).
  Eigen::Vector2d last_center = Eigen::Vector2d::Zero();
  double last_m00_px = 0.0;
  double last_axis_ratio = 1.0;
  bool last_whole = true;
  /// Capture time of the newest frame that showed it, and of the newest frame
  /// looked at (SEARCH and APPROACH look at each frame once).
  std::int64_t last_seen_utime = -1;
  std::int64_t last_frame_utime = -1;
  /// FindTarget: the ring being tracked decoded as another object's this frame.
  bool tracked_rejected = false;
  /// The target's position from its last decoded sighting (odom, cm).
  bool have_target_position = false;
  Eigen::Vector3d target_odom_cm = Eigen::Vector3d::Zero();
  /// The target's decoded payload (IdentifyTarget).
  PayloadInput payload;
  /// The approach law's goal (DesiredGrasp's or the taught image's
  /// features) and Z* (cm).
  ApproachFeatures desired_features;
  double desired_depth_cm = 25.0;
  /// The approach law's last command, and since when it has been failing
  /// (-1: not failing; reset with the task, not per APPROACH).
  ApproachCommand last_law;
  std::int64_t law_failing_since_utime = -1;
};

/// SEARCH's memory across its visits (reset per task): the rings seen
/// (SearchMemory), where to look next (the aim), where SEARCH began (the
/// vantage point) and which way it turns.
struct SearchContext {
  SearchMemory memory;
  /// Where SEARCH looks next (AimNext): aim_index is the candidate's in
  /// `memory`, -1 the target's position.
  bool have_aim = false;
  int aim_index = -1;
  Eigen::Vector3d aim_odom_cm = Eigen::Vector3d::Zero();
  /// The target's position was looked for in a whole revolution, and (then)
  /// from the vantage point.
  bool target_aim_tried = false;
  bool target_aim_returned = false;
  /// Where SEARCH began (the survey's place): the rings were seen from here.
  bool have_vantage = false;
  Eigen::Vector2d vantage_cm = Eigen::Vector2d::Zero();
  /// +1 turns left (w > 0), -1 right.
  double turn_sign = 1.0;
  /// Returns to SEARCH after losing the mark in APPROACH (max_search_returns).
  int search_attempts = 0;
};

/// Recoveries from a contact (max_bumper_recoveries), reset per task.
struct ContactRecovery {
  int count = 0;
  /// The contact being backed off from was the rear bumper's.
  bool rear = false;
};

/// The grasp as planned (grasp_planning.h), from IdentifyTarget to DELIVER.
struct GraspPlan {
  DesiredGrasp desired;
  Transform odom_T_ee_pregrasp = Transform::Identity();
  Transform odom_T_ee_grasp = Transform::Identity();
  /// LOOK's second view c' (docs/method.md §4.2) and the mark's plane in it.
  Transform odom_T_cam_prime = Transform::Identity();
  Plane plane_in_cam_prime;
  /// The camera's last measured error to c* (-1: none yet this task).
  double cam_error_cm = -1.0, cam_error_rad = -1.0;
  /// theta4..6 at the grasp: DELIVER lowers the object back to them.
  Eigen::Vector3d arm_at_grasp_rad = Eigen::Vector3d::Zero();
};

/// The commands the phase logic builds in a cycle, before the safety limits
/// (ApplySafetyLimits, safety.h). BeginCycle zeroes the motion commands; of
/// the gripper's, only `active` is cleared (the rest keeps the last command).
struct CycleCommands : MotionCommands {
  /// The generalized joint rates of the approach law (docs/method.md §4.1).
  Eigen::Matrix<double, 6, 1> joint_rates = Eigen::Matrix<double, 6, 1>::Zero();
  /// Why the outputs are held at zero this cycle ("" when not).
  const char* hold_reason = "";

  void BeginCycle();
  void Base(double v, double w) {
    base_mode = BaseMode::kVelocity;
    v_cm_s = v;
    w_rad_s = w;
  }
  void ArmRamp(const Eigen::Vector3d& target_rad);
  void ArmVelocity(const Eigen::Vector3d& rates_rad_s);
  void ArmHold() { ArmVelocity(Eigen::Vector3d::Zero()); }
};

/// Scratch for docs/method.md §4.2, held so that a cycle never allocates (~5 KB).
struct PlanningScratch {
  Correspondences correspondences;
  std::array<Eigen::Vector2d, kMaxMarkPoints> mark_cm{};
  std::array<Eigen::Vector2d, kMaxMarkPoints> image_normalized{};
};

/// Everything the phases share, passed to each of them.
struct ControllerContext {
  /// `config` must outlive the context; `solver` is borrowed.
  ControllerContext(const ServoConfig& config, LookAndMoveSolver* solver);

  const ServoConfig& config;
  /// The IK's joint ranges (the arm's limits less the safety margin).
  JointLimits ik_limits;
  LookAndMoveSolver* solver;

  PhaseClock clock;
  TaskState task;
  OdometryState odometry;
  TrackedMark mark;
  SearchContext search;
  ContactRecovery contact;
  GraspPlan grasp;
  /// The motion being driven: the base's goal and the arm's ramp target (rad).
  BaseGoal base_goal;
  Eigen::Vector3d arm_target_rad = Eigen::Vector3d::Zero();
  /// The base's path in this task, until DELIVER (its way back).
  Breadcrumbs path;
  CycleCommands commands;
  PlanningScratch scratch;
  /// The failure reason (and the planners' last error), one line.
  char reason[kReasonCapacity] = {};

  /// Ends the task: reason from printf-style arguments, phase FAILED.
  void Fail(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  /// Fail with the planners' last error (`reason`) as the whole reason,
  /// prefixed by `prefix` (may be "").
  void FailWithReason(const char* prefix);

  const PlanarPose& base_pose() const { return odometry.base_pose; }
  Transform OdomTBase() const;
  /// The camera in the base frame for arm joints theta4..6.
  Transform BaseTCam(const Eigen::Vector3d& arm_rad) const;
  bool MatchesTask(const PayloadInput& payload) const;
  bool BaseAtRest(const ControllerInputs& in) const;
  bool ArmAtRest(const ControllerInputs& in) const;
  /// Every module within arm_tolerance_rad of its (clamped) target, at rest.
  bool ArmReached(const ControllerInputs& in, const Eigen::Vector3d& target_rad) const;
  /// One cycle of base_goal (BaseGoal::Track), commanding the base; true once reached.
  bool TrackBaseGoal(const ControllerInputs& in);
};

}  // namespace vsgrasp
