#pragma once

// The switching visual servo of METHOD §4 as a phase machine, stepped once per
// control cycle with plain inputs (controller_io.h) and returning plain
// outputs. No LCM, no I/O, no heap allocation inside Step (everything is
// preallocated; detections and points live in fixed-size arrays). Step never
// throws; a problem becomes a held or stopped output and, when it ends the
// task, PHASE_FAILED with a one-line reason.
//
// Phases (phase.h):
//   IDLE      zero commands until a FETCH task.
//   SEARCH    prepare (RESET modules in error or halt, HOME unhomed ones, enable
//             the base), ramp the arm to the search posture, turn once in place
//             to measure the tracks' yaw slip (survey_turn: TurnSurvey in
//             odometry_calibration.h; from then on every pose the controller
//             plans and tracks on is the corrected odometry), remembering every
//             ring it passes (SearchMemory, search_memory.h); then turn toward the
//             best of them and approach it; bounded by search_timeout_s -> FAILED.
//             A ring whose code is not decoded yet is approached too (codes
//             decode only from close by); a decoded mark of another object is
//             remembered by its position and ignored, and SEARCH drives back to
//             where it began (the vantage point) to look at the next ring.
//   APPROACH  METHOD §4.1 (ComputeUnicycleApproach) toward the desired features
//             of DesiredGrasp (desired_grasp.h) or a taught image, until
//             m00 >= alpha m00* on an identified mark. A mark unseen for
//             lost_timeout_s goes back to SEARCH, at most max_search_returns times.
//   LOOK      base still; snapshot 1; the known arm movement q_c -> q_c'
//             (look_delta_rad, sign chosen to keep the mark in view); snapshot 2;
//             METHOD §4.2 steps 1 and 2 through a LookAndMoveSolver (step 1's
//             plane from snapshot 2 alone when the printed size is known:
//             look_plane_from_view).
//   MOVE      IK (InverseKinematics + SelectSolution) of the pre-grasp pose from
//             the current base pose: the base turns theta1, drives d2, turns
//             theta3 on odometry feedback while the arm ramps to theta4..6; then a
//             verification snapshot measures the camera's error to c* and, above
//             tolerance, corrects (max_corrections times). A mark that shows
//             only cut by the border moves the plan by the cut ring's offset
//             (max_recenters); none at all: back off, then turn to look.
//   GRASP     open to the payload's length + clearance; insert along z_E to the
//             grasp pose (the same turn/drive/turn + ramp); close with the
//             payload's force (H/L/M/S/T -> N, GraspConfig::force_n).
//   LIFT      raise the grasp centre lift_cm straight up (arm only), hold hold_s.
//   DELIVER   back along the path the base came by (Breadcrumbs, breadcrumbs.h),
//             reversing, then to the task's delivery pose; lower, open.
//   DONE / FAILED.
//
// Safety (every cycle, after the phase logic, in this order):
//   e-stop engaged        -> base STOP, arm HALT, gripper HALT, this very cycle;
//                            an active task FAILS ("e-stop engaged").
//   detection older than max_detection_age_s during APPROACH -> base zero, arm zero.
//   base or arm status older than max_status_age_s -> all motion zero; longer
//                            than stale_status_fail_s -> FAILED.
//   arm module error      -> FAILED "arm module <id> error <code> (<name>)", safe stop.
//   bumper contact        -> FAILED "bumper contact in <phase>", base STOP; except a
//                            front contact while approaching a ring not decoded
//                            yet, or either while SEARCH turns: move away and
//                            search on (max_bumper_recoveries).
//                            (GRASP ignores the bumpers: its insertion may touch.)
//   held arm pushed off   while SEARCH turns in place (arm_contact_rad): like a
//                            front bumper contact there; once the recoveries are
//                            spent, FAILED "arm contact while turning in SEARCH".
//   limits                -> every arm velocity saturated (position braking
//                            bound, velocity, acceleration: safety.h), every ramp
//                            target and ramp rate clamped, base (v, w) saturated.
//   non-finite values     -> replaced by 0 at the output and counted
//                            (ServoStatusOutput::sanitized).

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "controller/controller_io.h"
#include "controller/breadcrumbs.h"
#include "controller/desired_grasp.h"
#include "controller/look_and_move.h"
#include "controller/odometry_calibration.h"
#include "controller/search_memory.h"
#include "common/math/approach_law.h"
#include "common/math/kinematics.h"
#include "controller/phase.h"
#include "controller/safety.h"
#include "controller/servo_config.h"

namespace vsgrasp {

/// A base motion of the generalized manipulator (METHOD §2's theta1, d2,
/// theta3): turn theta1 in place, drive d2 cm (negative: in reverse), turn
/// theta3.
struct BaseMove {
  double theta1_rad = 0.0;
  double d2_cm = 0.0;
  double theta3_rad = 0.0;
};

/// Of `move` and (theta1 -+ pi, -d2, theta3 +- pi), which end at the same
/// pose, the one that turns less in all (|theta1| + |theta3|, wrapped): a
/// goal behind the base is reached by reversing instead of two turns of ~pi.
/// The IK's d2 is never negative, so MOVE asks this of every answer.
BaseMove FewestTurns(const BaseMove& move);

/// MOVE's route to the end pose of `move` (from the base's pose): `first`,
/// then, when then_drive_cm > 0, a straight drive of that length along the
/// final heading. Either `move` as FewestTurns drives it (then_drive_cm 0),
/// or, when that turns at least min_saving_rad less in all, a first leg to the
/// point back_cm behind the end pose on its final heading (in reverse when
/// that point lies behind) and a straight drive into the end pose. A goal a
/// few cm to the side costs ~pi of turning the direct way (a quarter turn,
/// a few cm, a quarter turn back) and 2 atan(offset / back_cm) this way; and
/// what the tracks' slip does to the out-and-back drive cancels, since the
/// controller drives both legs on the same odometry.
struct BaseRoute {
  BaseMove first;
  double then_drive_cm = 0.0;
};
BaseRoute RouteWithFewestTurns(const BaseMove& move, double back_cm, double min_saving_rad);

class ServoController {
 public:
  /// `solver` is borrowed (tests pass a fake); nullptr uses the built-in
  /// HomographyLookAndMove with config.look_and_move.
  explicit ServoController(const ServoConfig& config, LookAndMoveSolver* solver = nullptr);

  /// One control cycle. Never throws, never allocates.
  const ControllerOutputs& Step(const ControllerInputs& in);

  Phase phase() const { return phase_; }
  const ServoConfig& config() const { return config_; }
  const DesiredGrasp& desired_grasp() const { return desired_; }
  bool target_identified() const { return identified_; }
  /// The track odometry's yaw scale (1 until the survey measured it) and
  /// the corrected pose the controller works on.
  double odometry_yaw_scale() const { return odom_.yaw_scale(); }
  const PlanarPose& base_pose() const { return base_pose_; }
  /// The pre-grasp end-effector pose in the odometry frame, as last planned.
  const Transform& odom_T_ee_pregrasp() const { return odom_T_ee_pre_; }
  const ControllerOutputs& outputs() const { return out_; }

 private:
  enum class Stage : std::int8_t {
    kNone,
    // SEARCH
    kPrepare, kPosture, kSurvey, kTurn, kBackOff, kReturn,
    // LOOK and verification
    kSettle1, kArmMove, kSettle2,
    // MOVE
    kMotion, kVerifySettle, kVerifySweep, kMoveBackOff,
    // GRASP
    kOpen, kInsert, kClose,
    // LIFT
    kRaise, kHold,
    // DELIVER
    kDrive, kLower, kRelease,
  };

  // Turn theta1, drive d2, turn to the final heading, on odometry.
  struct BaseGoal {
    double heading1 = 0.0;
    double x_cm = 0.0, y_cm = 0.0;
    double heading3 = 0.0;
    int stage = 0;  // 0 turn, 1 drive, 2 turn, 3 done
    bool coarse = false;  // a waypoint: 3 cm, 0.05 rad, no stop
    // A second leg (BaseRoute::then_drive_cm): once this goal is reached,
    // SetBaseGoalTo(next_xy_cm, next_heading) follows.
    bool has_next = false;
    Eigen::Vector2d next_xy_cm = Eigen::Vector2d::Zero();
    double next_heading = 0.0;
  };

  // One snapshot of the mark for METHOD §4.2: the identified points averaged
  // over `frames` frames of a robot at rest (only ids seen in every frame).
  struct Snapshot {
    std::int64_t image_utime = -1;
    int frames = 0;
    int count = 0;
    std::array<int, kMaxMarkPoints> hits{};
    std::array<std::int32_t, kMaxMarkPoints> ids{};
    std::array<Eigen::Vector2d, kMaxMarkPoints> normalized{};
    std::array<Eigen::Vector2d, kMaxMarkPoints> mark_mm{};
    Transform odom_T_base = Transform::Identity();
    Eigen::Vector3d arm = Eigen::Vector3d::Zero();
  };

  // Phase machine.
  void Enter(Phase phase, Stage stage = Stage::kNone);
  void EnterStage(Stage stage);
  void Fail(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  void HandleTask(const ControllerInputs& in);
  bool CheckFaults(const ControllerInputs& in);
  void StepSearch(const ControllerInputs& in);
  void StepSurvey(const ControllerInputs& in);
  /// Anchored at the current raw and corrected yaw, or (keep_anchor: a
  /// survey started over after a contact) where the first one began.
  void StartSurvey(bool keep_anchor = false);
  bool HoldWhileBlind(const ControllerInputs& in);
  /// Starts the back-off after a front bumper contact (see
  /// max_bumper_recoveries); false when it does not apply.
  bool BeginBumperRecovery(const ControllerInputs& in);
  /// SEARCH's turn in place touched something (a bumper, or the held arm
  /// pushed off: ArmContactWhileTurning): backs off from it, away from the
  /// rear bumper when `rear`, and turns the other way.
  void BackOffFromTurnContact(bool rear);
  /// The held arm moved more than arm_contact_rad from where it first came to
  /// rest in this stage (kSurvey, kTurn); writes the largest deviation, rad.
  bool ArmContactWhileTurning(const ControllerInputs& in, double* deviation_rad);
  /// In a turning stage: true when ArmContactWhileTurning (then backing off,
  /// or FAILED once max_bumper_recoveries are spent), else false.
  bool HandleArmContact(const ControllerInputs& in);
  bool RingWhollyInView(const MarkInput& mark) const;
  void StepApproach(const ControllerInputs& in);
  void StepLook(const ControllerInputs& in);
  void StepMove(const ControllerInputs& in);
  void StepGrasp(const ControllerInputs& in);
  void StepLift(const ControllerInputs& in);
  void StepDeliver(const ControllerInputs& in);
  void Finalize(const ControllerInputs& in);

  // Helpers.
  double Elapsed(std::int64_t since) const;
  double PhaseTime() const { return Elapsed(phase_start_utime_); }
  double StageTime() const { return Elapsed(stage_start_utime_); }
  Eigen::Vector3d ArmJoints(const ControllerInputs& in) const;
  Transform OdomTBase() const;
  Transform BaseTCam(const Eigen::Vector3d& arm) const;
  int FindTarget(const ControllerInputs& in, bool* identified_now);
  bool MatchesTask(const PayloadInput& p) const;
  double MarkBearing(const ControllerInputs& in, const MarkInput& mark) const;
  bool IsRejected(const ControllerInputs& in, const MarkInput& mark) const;
  /// How far (cm) the viewing ray through the mark's centre passes from a point
  /// of the odometry frame; huge when the point is behind the camera.
  double RayMissCm(const ControllerInputs& in, const MarkInput& mark,
                   const Eigen::Vector3d& odom_p_cm) const;
  void Reject(const ControllerInputs& in, const MarkInput& mark);
  /// The camera's viewing ray through the mark's centre, odometry frame.
  void ViewingRay(const ControllerInputs& in, const MarkInput& mark, Eigen::Vector3d* origin_cm,
                  Eigen::Vector3d* dir) const;
  /// +1 turns left (w > 0), -1 right: toward where a mark may still be.
  void SetSearchTurn(bool after_rejection);
  /// The survey turn's rings, filed once its yaw scale is known (SearchMemory).
  void FileSurveySightings();
  /// Sets the aim: the target's last decoded position (unless tried), else
  /// the best remembered candidate ring (while not identified); none if neither.
  void AimNext();
  /// Whether the ring lies on a ray through the aim (SearchMemory's spread).
  bool MatchesAim(const ControllerInputs& in, const MarkInput& mark) const;
  /// SEARCH goes on after a rejection: aims at the next ring, from the
  /// vantage point when far from it (kReturn), else turns here.
  void SearchOn();
  /// Drives back to the vantage point, ending turned toward the aim; false
  /// (nothing planned) when within vantage_return_cm of it.
  bool PlanReturnToVantage();
  bool IdentifyTarget(const ControllerInputs& in, const MarkInput& mark);
  bool BaseAtRest(const ControllerInputs& in) const;
  bool ArmAtRest(const ControllerInputs& in) const;
  bool ArmReached(const ControllerInputs& in, const Eigen::Vector3d& target) const;
  void CommandArmRamp(const Eigen::Vector3d& target);
  void CommandArmVelocity(const Eigen::Vector3d& rates);
  void CommandArmHold();
  void CommandBase(double v_cm_s, double w_rad_s);
  void SetBaseGoal(double theta1, double d2_cm, double theta3);
  /// The base joints of an IK answer, as FewestTurns drives them
  /// (ServoConfig::move_may_reverse).
  /// How SetBaseGoalFromIk may drive a MOVE to the pre-grasp
  /// (RouteWithFewestTurns): never through the point behind it; when that
  /// saves move_via_min_saving_rad of turning; or unless it turns
  /// move_via_recovery_extra_rad more (after a bumper contact in MOVE).
  enum class Route : std::int8_t { kDirect, kWhenShorter, kPreferred };
  void SetBaseGoalFromIk(double theta1, double d2_cm, double theta3, Route route = Route::kDirect);
  /// A goal at xy_cm reached by reversing when it lies behind the base (no
  /// turn in place), else by turning toward it; then turning to
  /// final_heading_rad (NaN: none).
  void SetBaseGoalTo(const Eigen::Vector2d& xy_cm, double final_heading_rad, bool coarse);
  /// DELIVER's next leg of route_ (the last one ends at the delivery pose).
  void StartDeliverLeg();
  bool TrackBaseGoal(const ControllerInputs& in);  // true when done
  /// The rings of the newest frame for a TurnSurvey; returns how many.
  int SurveyRingsOf(const ControllerInputs& in, SurveyRing* rings) const;
  /// Feeds a frame of a turn in place to resurvey_ (resurvey_turns).
  void FeedResurvey(const ControllerInputs& in);
  /// Adds the newest frame (if captured after not_before_utime and new) to
  /// *snap; true once it holds config.snapshot_frames frames (then averaged).
  bool TakeSnapshot(const ControllerInputs& in, std::int64_t not_before_utime, Snapshot* snap);
  /// At a pre-grasp that shows the mark only cut by the image border: plans
  /// the grasp again for the mark shifted by where that ring is seen against
  /// where c* shows the mark (ServoConfig::max_recenters).
  bool RecenterOnCutRing(const ControllerInputs& in);
  bool PlanLookMove(const ControllerInputs& in);
  bool PlanToPregrasp(const ControllerInputs& in);
  bool PlanMotionTo(const ControllerInputs& in, const Transform& odom_T_ee_goal,
                    const char* what, Route route = Route::kDirect);
  bool PlanFromView(const ControllerInputs& in, const Snapshot& view, const Plane& plane_in_view);
  /// Chooses the style again for the mark at odom_T_mark and plans the motion
  /// to its pre-grasp; the error reported is odom_T_cam_now's to its c*.
  bool PlanForMark(const ControllerInputs& in, const Transform& odom_T_mark,
                   const Transform& odom_T_cam_now);
  /// The mark's plane from the snapshot's view alone (PlaneFromMetricHomography);
  /// false when its points have no place on the print.
  bool PlaneFromSnapshot(const Snapshot& snap, Plane* plane_in_cam);
  bool ComputeDesiredPose(const Snapshot& snap, const Plane& plane_in_cam,
                          const DesiredGrasp& grasp, Transform* cam_star_T_cam);
  bool PlanInsertion(const ControllerInputs& in);
  bool PlanLift(const ControllerInputs& in);

  ServoConfig config_;
  // The acceleration limits' time step: the time since the previous Step,
  // at most two periods (nominal_dt_s_ on the first Step, or when the time
  // did not advance). vsgrasp-controller runs a period's cycle early when a
  // detection arrives, so two commands may follow each other by much less
  // than a period, and a fixed 1/rate would let the base accelerate up to
  // period / gap times its limit between them.
  double nominal_dt_s_;
  double dt_s_;
  std::int64_t prev_step_utime_ = -1;
  JointLimits ik_limits_;
  HomographyLookAndMove default_solver_;
  LookAndMoveSolver* solver_;
  ControllerOutputs out_;

  Phase phase_ = Phase::kIdle;
  Stage stage_ = Stage::kNone;
  std::int64_t now_utime_ = 0;
  std::int64_t phase_start_utime_ = 0;
  std::int64_t stage_start_utime_ = 0;
  std::int64_t rest_since_utime_ = -1;

  // Odometry, corrected (odometry_calibration.h): base_pose_ replaces the
  // driver's x, y, yaw everywhere in the phase logic.
  OdometryCorrector odom_;
  PlanarPose base_pose_;
  TurnSurvey survey_;
  // The raw unwrapped and the corrected yaw where the survey started (the
  // first one, when it started over after a contact).
  double survey_anchor_raw_ = 0.0;
  double survey_anchor_yaw_ = 0.0;
  std::int64_t survey_frame_utime_ = -1;
  std::array<SurveyRing, TurnSurvey::kMaxRings> survey_rings_{};
  // The survey of SEARCH's later turns in place (resurvey_turns), restarted
  // with each stage or turn direction.
  TurnSurvey resurvey_;
  double resurvey_anchor_yaw_ = 0.0;
  std::int64_t resurvey_stage_utime_ = -1;
  std::int64_t resurvey_frame_utime_ = -1;
  double resurvey_sign_ = 0.0;
  bool yaw_scale_measured_ = false;  // by the survey or a later turn, this task

  // Task.
  bool task_active_ = false;
  std::int64_t task_id_ = 0;
  char task_name_[3] = {0, 0, 0};
  char task_serial_ = 0;
  double deliver_x_cm_ = 0.0, deliver_y_cm_ = 0.0, deliver_yaw_rad_ = 0.0;

  // Target.
  bool identified_ = false;
  bool tracking_ = false;
  Eigen::Vector2d last_center_ = Eigen::Vector2d::Zero();
  std::int64_t last_seen_utime_ = -1;
  std::int64_t last_frame_utime_ = -1;
  int search_attempts_ = 0;
  int bumper_recoveries_ = 0;
  // Where the arm was held when the current turning stage began
  // (ArmContactWhileTurning), and that stage's start.
  Eigen::Vector3d arm_hold_ref_ = Eigen::Vector3d::Zero();
  std::int64_t arm_hold_stage_utime_ = -1;
  Eigen::Vector3d target_odom_cm_ = Eigen::Vector3d::Zero();  // last decoded sighting
  bool have_target_position_ = false;
  bool backoff_from_approach_ = false;  // else from a SEARCH turn
  bool backoff_from_survey_ = false;    // from the survey turn: it starts over
  bool backoff_rear_ = false;           // the contact was the rear bumper's
  MarkInput blocked_ring_;  // scratch for BeginBumperRecovery (a member: ~5 KB)
  /// FindTarget: the ring being tracked decoded as another object's this frame.
  bool tracked_rejected_ = false;
  /// Other objects' marks, undecoded rings still to look at, the survey's rings.
  SearchMemory memory_;
  void RememberCandidate(const ControllerInputs& in, const MarkInput& mark);
  /// Where SEARCH looks next (AimNext): aim_index_ is the candidate's, -1 the
  /// target's position.
  bool have_aim_ = false;
  int aim_index_ = -1;
  Eigen::Vector3d aim_odom_cm_ = Eigen::Vector3d::Zero();
  bool target_aim_tried_ = false;  // looked for there in a whole revolution
  bool target_aim_returned_ = false;  // ... and from the vantage point
  /// Where SEARCH began (the survey's place): the rings were seen from here.
  bool have_vantage_ = false;
  Eigen::Vector2d vantage_cm_ = Eigen::Vector2d::Zero();
  bool backoff_from_return_ = false;
  /// Turn made in kTurn since it began (corrected odometry), rad.
  double turn_accum_rad_ = 0.0;
  double turn_prev_yaw_ = 0.0;
  double search_turn_sign_ = 1.0;
  DesiredGrasp desired_;
  PayloadInput task_payload_;
  Correspondences corr_;  // scratch for METHOD §4.2 (a member: ~3 KB)
  ApproachFeatures desired_features_;
  double desired_depth_cm_ = 25.0;
  std::int64_t law_failing_since_ = -1;
  ApproachCommand last_law_;
  double last_m00_ = 0.0;
  bool last_whole_ = true;  // the tracked ring wholly in view (RingWhollyInView)
  double last_axis_ratio_ = 1.0;

  // LOOK / MOVE.
  Snapshot snap1_, snap2_, snap_verify_;
  int snapshot_failures_ = 0;
  Eigen::Vector3d arm_target_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d predicted_center_ = Eigen::Vector2d::Zero();
  Plane plane_in_cam_prime_;
  // PlaneFromSnapshot's point lists, held so a cycle never allocates.
  std::array<Eigen::Vector2d, kMaxMarkPoints> mark_cm_{};
  std::array<Eigen::Vector2d, kMaxMarkPoints> image_normalized_{};
  Transform odom_T_cam_prime_ = Transform::Identity();
  Transform odom_T_ee_pre_ = Transform::Identity();
  Transform odom_T_ee_grasp_ = Transform::Identity();
  BaseGoal base_goal_;
  Breadcrumbs path_;  // the base's path in this task, until DELIVER
  std::array<Eigen::Vector2d, 17> route_{};  // DELIVER's waypoints
  int route_count_ = 0;
  int route_next_ = 0;
  int corrections_ = 0;
  int recenters_ = 0;  // RecenterOnCutRing moves this task
  // The verification's sweep: stops made (0: none), and the heading it is about.
  int sweep_stop_ = 0;
  double sweep_yaw0_ = 0.0;
  Eigen::Vector3d grasp_arm_ = Eigen::Vector3d::Zero();

  // Commands being built this cycle (before safety).
  BaseMode base_mode_ = BaseMode::kVelocity;
  double cmd_v_cm_s_ = 0.0, cmd_w_rad_s_ = 0.0;
  std::array<ArmModuleCommandOutput, 3> arm_cmd_{};
  GripperCommandOutput gripper_cmd_;
  GripperCommandOutput gripper_last_;
  std::int64_t gripper_sent_utime_ = -1;
  std::int64_t enable_sent_utime_ = -1;
  Eigen::Matrix<double, 6, 1> qdot_ = Eigen::Matrix<double, 6, 1>::Zero();

  // Memory for the acceleration limits.
  double prev_v_cm_s_ = 0.0, prev_w_rad_s_ = 0.0;
  std::array<double, 3> prev_arm_v_{};
  std::int64_t sanitized_ = 0;
  std::int64_t stale_since_utime_ = -1;
  char reason_[kReasonCapacity] = {};
  const char* hold_reason_ = "";
  double cam_error_cm_ = -1.0, cam_error_rad_ = -1.0;
};

/// Validates a task (name two letters, serial [1-9A-Za-z], task_id > 0, known
/// action, finite delivery pose). Writes a one-line reason when it fails.
bool ValidateTask(const TaskInput& task, char* reason);

/// M5 error code names ("tracking", "watchdog", ...), for reasons.
const char* ArmErrorName(std::int32_t code);

}  // namespace vsgrasp
