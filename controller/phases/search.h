#pragma once

// SEARCH (docs/method.md §4, phase 1): get the robot ready, measure the odometry's
// yaw scale, and find a ring to approach.
//
// Stages:
//   kPrepare  RESET modules in error or halt, HOME unhomed ones (the gripper
//             too), enable the base; prepare_timeout_s -> FAILED.
//   kPosture  ramp the arm to search_arm_rad.
//   kSurvey   one revolution in place (survey_turn, survey_w_rad_s): the yaw
//             scale of the track odometry from rings that cross the image
//             twice (TurnSurvey, odometry_calibration.h), every ring seen
//             filed in SearchMemory with that scale; from then on every pose
//             the controller plans and tracks on is the corrected odometry.
//   kTurn     turn in place (search_w_rad_s) toward the aim, looking at every
//             fresh frame: a ring to servo on (FindTarget) -> APPROACH at
//             once. Each turn measures the yaw scale again (resurvey_turns).
//             A whole revolution without the aim in view gives it up and
//             takes the next (from the vantage point when far from it).
//             search_timeout_s -> FAILED.
//   kBackOff  after a contact (a bumper, or the held arm pushed off while
//             turning: arm_contact_rad): drive backoff_cm away from it, then
//             go on (the survey over again, the other way round; or the
//             next ring; or the turn, the other way).
//   kReturn   drive back to the vantage point (where SEARCH began), the arm
//             back in the search posture, ending turned toward the aim.
//
// Units: rad, rad/s, cm; poses in the corrected odometry frame.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "controller/controller_context.h"
#include "controller/odometry_calibration.h"

namespace vsgrasp {

struct Phases;

class SearchPhase {
 public:
  enum class Stage : std::int8_t { kPrepare, kPosture, kSurvey, kTurn, kBackOff, kReturn };
  /// What a back-off (kBackOff) recovers from, which says how SEARCH goes on.
  enum class BackOffCause : std::int8_t {
    kTurnContact,      ///< kTurn touched something: turn on, the other way
    kSurveyContact,    ///< the survey touched something: the survey over again
    kReturnContact,    ///< kReturn touched something: the next ring
    kApproachBlocked,  ///< a front contact approaching an undecoded ring: the next ring
  };

  explicit SearchPhase(const ServoConfig& config);

  /// Enters SEARCH at `stage`, its state reset.
  void Enter(ControllerContext& ctx, Stage stage);
  void Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);

  /// SEARCH goes on after a rejection: aims at the next ring, from the
  /// vantage point when far from it (kReturn), else turns here (kTurn).
  void SearchOn(ControllerContext& ctx);
  /// Enters SEARCH backing off from a front bumper contact in APPROACH.
  void EnterBackOffFromApproach(ControllerContext& ctx);
  /// A bumper contact: while turning (kSurvey, kTurn, kReturn), backs off
  /// from it and returns true; false otherwise. The caller checks
  /// max_bumper_recoveries.
  bool RecoverFromBumper(ControllerContext& ctx, bool rear);

  Stage stage() const { return state_.stage; }
  bool preparing() const { return state_.stage == Stage::kPrepare; }
  bool backing_off() const { return state_.stage == Stage::kBackOff; }

 private:
  struct State {
    Stage stage = Stage::kPrepare;
    BackOffCause backoff_cause = BackOffCause::kTurnContact;
    /// The raw unwrapped and the corrected yaw where the survey started (the
    /// first one, when it started over after a contact); the newest frame fed.
    double survey_anchor_raw_rad = 0.0;
    double survey_anchor_yaw_rad = 0.0;
    std::int64_t survey_frame_utime = -1;
    /// The survey of the later turns in place (resurvey_turns), restarted
    /// with each stage or turn direction: the stage start and direction it
    /// belongs to, its corrected yaw at the start, the newest frame fed.
    double resurvey_anchor_yaw_rad = 0.0;
    std::int64_t resurvey_stage_utime = -1;
    std::int64_t resurvey_frame_utime = -1;
    double resurvey_sign = 0.0;
    /// Where the arm came to rest when the current turning stage began
    /// (ArmContactWhileTurning), and that stage's start.
    Eigen::Vector3d arm_hold_ref_rad = Eigen::Vector3d::Zero();
    std::int64_t arm_hold_stage_utime = -1;
    /// Turn made in kTurn since it began (corrected odometry), rad.
    double turn_accum_rad = 0.0;
    double turn_prev_yaw_rad = 0.0;
  };

  void EnterStage(ControllerContext& ctx, Stage stage);
  void StepPrepare(ControllerContext& ctx, const ControllerInputs& in);
  void StepPosture(ControllerContext& ctx, const ControllerInputs& in);
  void StepSurvey(ControllerContext& ctx, const ControllerInputs& in);
  void StepTurn(ControllerContext& ctx, Phases& phases, const ControllerInputs& in);
  void StepBackOff(ControllerContext& ctx, const ControllerInputs& in);
  void StepReturn(ControllerContext& ctx, const ControllerInputs& in);
  /// Anchored at the current raw and corrected yaw, or (keep_anchor: a
  /// survey started over after a contact) where the first one began.
  void StartSurvey(ControllerContext& ctx, bool keep_anchor = false);
  /// Ends the survey: its rings go into the memory with the measured yaw
  /// scale, and SEARCH turns toward the best of them (or the target).
  void FileSurveySightings(ControllerContext& ctx);
  /// Feeds a frame of a turn in place to resurvey_ (resurvey_turns).
  void FeedResurvey(ControllerContext& ctx, const ControllerInputs& in);
  /// Turning without fresh frames is blind (perception dead or late: it
  /// publishes empty frames otherwise): hold still, and fail after
  /// search_timeout_s of it. True while holding.
  bool HoldWhileBlind(ControllerContext& ctx, const ControllerInputs& in);
  /// Drives back to the vantage point, ending turned toward the aim; false
  /// (nothing planned) when within vantage_return_cm of it.
  bool PlanReturnToVantage(ControllerContext& ctx);
  /// The turn in place touched something (a bumper, or the held arm pushed
  /// off): backs off from it, away from the rear bumper when `rear`, and
  /// turns the other way.
  void BackOffFromTurnContact(ControllerContext& ctx, bool rear);
  /// The held arm moved more than arm_contact_rad from where it first came to
  /// rest in this stage (kSurvey, kTurn); writes the largest deviation, rad.
  bool ArmContactWhileTurning(ControllerContext& ctx, const ControllerInputs& in,
                              double* deviation_rad);
  /// In a turning stage: true when ArmContactWhileTurning (then backing off,
  /// or FAILED once max_bumper_recoveries are spent), else false.
  bool HandleArmContact(ControllerContext& ctx, const ControllerInputs& in);

  State state_;
  // Kept across visits: the surveys are restarted (TurnSurvey::Start) before
  // each use, and the base enable is repeated at most every 0.5 s.
  TurnSurvey survey_;
  TurnSurvey resurvey_;
  std::array<SurveyRing, TurnSurvey::kMaxRings> survey_rings_{};  // scratch
  std::int64_t enable_sent_utime_ = -1;
};

}  // namespace vsgrasp
