#include "controller/phases/search.h"

#include <cmath>
#include <limits>

#include "common/math/rotation.h"
#include "controller/phases/phases.h"
#include "controller/safety.h"
#include "controller/target_tracking.h"

namespace vsgrasp {

namespace {

// m00* while the ring's code is unread: large enough that e2 < 0 (drive on)
// for any ring the camera can see.
constexpr double kUndecodedGoalArea = 1e12;

// The rings of the newest frame for a TurnSurvey; returns how many.
int SurveyRingsOf(const ControllerInputs& in, SurveyRing* rings) {
  int n = 0;
  for (int i = 0; i < in.detections.num_marks && i < kMaxMarks && n < TurnSurvey::kMaxRings; ++i) {
    const MarkInput& m = in.detections.marks[i];
    if (!(m.m00_px > 0.0) || !m.center_px.allFinite() || !m.center_normalized.allFinite()) continue;
    rings[n++] = SurveyRing{m.center_px.x(), m.center_px.y(), m.m00_px};
  }
  return n;
}

}  // namespace

SearchPhase::SearchPhase(const ServoConfig& config)
    : survey_(config.survey, config.camera.cx, config.camera.fx),
      resurvey_(config.survey, config.camera.cx, config.camera.fx) {}

void SearchPhase::Enter(ControllerContext& ctx, Stage stage) {
  ctx.clock.EnterPhase(Phase::kSearch);
  state_ = State{};
  EnterStage(ctx, stage);
}

void SearchPhase::EnterStage(ControllerContext& ctx, Stage stage) {
  state_.stage = stage;
  ctx.clock.EnterStage();
  state_.turn_accum_rad = 0.0;
  state_.turn_prev_yaw_rad = ctx.base_pose().yaw_rad;
}

void SearchPhase::Step(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  switch (state_.stage) {
    case Stage::kPrepare:
      StepPrepare(ctx, in);
      return;
    case Stage::kPosture:
      StepPosture(ctx, in);
      return;
    case Stage::kSurvey:
      StepSurvey(ctx, in);
      return;
    case Stage::kBackOff:
      StepBackOff(ctx, in);
      return;
    case Stage::kReturn:
      StepReturn(ctx, in);
      return;
    case Stage::kTurn:
      StepTurn(ctx, phases, in);
      return;
  }
}

void SearchPhase::StepPrepare(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  CycleCommands& cmd = ctx.commands;
  // RESET modules in error or halt, HOME unhomed ones, enable the base.
  bool ready = true;
  for (int i = 0; i < 3; ++i) {
    const ArmModuleInput& m = in.arm.modules[i];
    cmd.arm[i] = ArmModuleCommandOutput{};
    if (m.state & (kModuleStateError | kModuleStateHalt)) {
      cmd.arm[i].mode = ArmMode::kReset;
      ready = false;
    } else if (!(m.state & kModuleStateHome)) {
      cmd.arm[i].mode = ArmMode::kHome;
      ready = false;
    } else {
      cmd.arm[i].mode = ArmMode::kVelocity;
    }
  }
  if (in.gripper.state & kModuleStateError) {
    cmd.gripper = GripperCommandOutput{true, GripperMode::kReset, 0, 0, 0};
    ready = false;
  } else if (!(in.gripper.state & kModuleStateHome)) {
    cmd.gripper = GripperCommandOutput{true, GripperMode::kHome, 0, 0, 0};
    ready = false;
  }
  if (!in.base.motors_enabled || in.base.estopped) {
    ready = false;
    if (enable_sent_utime_ < 0 || ctx.clock.Elapsed(enable_sent_utime_) > 0.5) {
      cmd.base_mode = BaseMode::kEnable;
      enable_sent_utime_ = ctx.clock.now_utime;
    }
  }
  if (ready) {
    EnterStage(ctx, Stage::kPosture);
  } else if (ctx.clock.StageTime() > config.prepare_timeout_s) {
    int bad = -1;
    for (int i = 0; i < 3; ++i)
      if (in.arm.modules[i].state & kModuleStateError) bad = i;
    if (bad >= 0) {
      ctx.Fail("arm module %d (theta%d) error %d (%s) persists after RESET", kArmModuleIds[bad],
               4 + bad, in.arm.modules[bad].error_code,
               ArmErrorName(in.arm.modules[bad].error_code));
    } else {
      ctx.Fail("not ready after %.0f s (arm homing, gripper or base enable)",
               config.prepare_timeout_s);
    }
  }
}

void SearchPhase::StepPosture(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  ctx.commands.ArmRamp(config.search_arm_rad);
  if (ctx.ArmReached(in, config.search_arm_rad)) {
    if (config.survey_turn && ctx.odometry.corrector.started()) {
      StartSurvey(ctx);
    } else {
      ctx.search.have_vantage = true;
      ctx.search.vantage_cm = Eigen::Vector2d(ctx.base_pose().x_cm, ctx.base_pose().y_cm);
      EnterStage(ctx, Stage::kTurn);
    }
  } else if (ctx.clock.StageTime() > config.move_timeout_s) {
    ctx.Fail("arm did not reach the search posture in %.0f s", config.move_timeout_s);
  }
}

void SearchPhase::StepBackOff(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  ctx.commands.ArmHold();
  if (ctx.TrackBaseGoal(in)) {
    switch (state_.backoff_cause) {
      case BackOffCause::kApproachBlocked:
      case BackOffCause::kReturnContact:
        SearchOn(ctx);  // the next ring, from the vantage point (again)
        return;
      case BackOffCause::kSurveyContact:
        // Over again, the other way round, from here; its scale re-bases
        // the yaw from where the first one began, so the turn made before
        // the contact (on the raw scale so far) is corrected too.
        StartSurvey(ctx, /*keep_anchor=*/true);
        return;
      case BackOffCause::kTurnContact:
        EnterStage(ctx, Stage::kTurn);
        return;
    }
  } else if (ctx.clock.StageTime() > config.backoff_timeout_s) {
    ctx.Fail("bumper contact in %s, and backing off %.0f cm did not finish in %.0f s",
             state_.backoff_cause == BackOffCause::kApproachBlocked ? "APPROACH" : "SEARCH",
             config.backoff_cm, config.backoff_timeout_s);
  }
}

void SearchPhase::StepReturn(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  // Back to the vantage point, the arm back in the search posture (the
  // approach moved it), ending turned toward the aim.
  ctx.commands.ArmRamp(config.search_arm_rad);
  const bool arm_ready = ctx.ArmReached(in, config.search_arm_rad);
  if (ctx.TrackBaseGoal(in) && arm_ready) {
    SetSearchTurn(ctx, true);
    EnterStage(ctx, Stage::kTurn);
  } else if (ctx.clock.StageTime() > config.move_timeout_s) {
    ctx.Fail("driving back to where SEARCH began did not finish in %.0f s", config.move_timeout_s);
  }
}

void SearchPhase::StepTurn(ControllerContext& ctx, Phases& phases, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  SearchContext& search = ctx.search;
  TrackedMark& tracked = ctx.mark;
  // Look at every fresh frame while turning in place.
  ctx.commands.ArmHold();
  if (HandleArmContact(ctx, in)) return;
  if (HoldWhileBlind(ctx, in)) return;
  if (config.resurvey_turns && config.survey_turn) FeedResurvey(ctx, in);
  const double yaw = ctx.base_pose().yaw_rad;
  state_.turn_accum_rad += std::abs(WrapAngle(yaw - state_.turn_prev_yaw_rad));
  state_.turn_prev_yaw_rad = yaw;
  if (search.have_aim && state_.turn_accum_rad > 2.0 * M_PI + 0.5) {
    // A whole revolution without the aim in view. The target's position is
    // looked for once more from the vantage point; a candidate ring is given
    // up (it was already looked for from there) and the next one taken.
    if (search.aim_index < 0 && !search.target_aim_returned) {
      search.target_aim_returned = true;
      if (PlanReturnToVantage(ctx)) return;
    }
    if (search.aim_index < 0) {
      search.target_aim_tried = true;
    } else {
      search.memory.MarkTried(search.aim_index);
    }
    AimNext(ctx);
    if (search.have_aim && PlanReturnToVantage(ctx)) return;
    SetSearchTurn(ctx, true);
    state_.turn_accum_rad = 0.0;
  }
  if (in.detections.image_utime != tracked.last_frame_utime) {
    tracked.last_frame_utime = in.detections.image_utime;
    tracked.tracking = false;
    bool identified_now = false;
    const int i = FindTarget(ctx, in, &identified_now);
    if (i >= 0) {
      const MarkInput& m = in.detections.marks[i];
      if (identified_now && !tracked.identified) {
        if (!IdentifyTarget(ctx, in, m)) return;
      }
      if (!identified_now && !tracked.identified) {
        // Drive on: e2 = m00 - alpha m00* < 0 keeps the base driving (no switch
        // before the code is read; the law's switch is ignored unidentified).
        // APPROACH sets Z* so that Z_hat is the depth of a ring of
        // undecoded_diameter_mm, not the 25 cm guess scaled by 1e12.
        tracked.desired_features.center_normalized = Eigen::Vector2d::Zero();
        tracked.desired_features.area = kUndecodedGoalArea;
      }
      tracked.tracking = true;
      tracked.last_center = m.center_normalized;
      tracked.last_seen_utime = in.detections.image_utime;
      tracked.last_whole = RingWhollyInView(config, m);
      phases.approach.Enter(ctx);
      phases.approach.Step(ctx, phases, in);
      return;
    }
  }
  if (ctx.clock.StageTime() > config.search_timeout_s) {
    ctx.Fail("mark %c%c%c not found in %.0f s of search%s", ctx.task.name[0], ctx.task.name[1],
             ctx.task.serial, config.search_timeout_s,
             search.search_attempts > 0 ? " (after losing it)" : "");
    return;
  }
  ctx.commands.Base(0.0, search.turn_sign * config.search_w_rad_s);
}

bool SearchPhase::HoldWhileBlind(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  if (!IsStale(ctx.clock.now_utime, in.detections.image_utime, config.max_detection_age_s))
    return false;
  ctx.commands.hold_reason = "detection stale";
  if (ctx.clock.StageTime() > config.search_timeout_s) {
    ctx.Fail("no detections for %.0f s of search (is perception running?)",
             config.search_timeout_s);
  }
  return true;
}

void SearchPhase::SearchOn(ControllerContext& ctx) {
  ctx.mark.tracking = false;
  AimNext(ctx);
  if (ctx.search.have_aim && PlanReturnToVantage(ctx)) return;
  SetSearchTurn(ctx, true);
  Enter(ctx, Stage::kTurn);
}

bool SearchPhase::PlanReturnToVantage(ControllerContext& ctx) {
  const SearchContext& search = ctx.search;
  if (!search.have_vantage) return false;
  const Eigen::Vector2d to_vantage =
      search.vantage_cm - Eigen::Vector2d(ctx.base_pose().x_cm, ctx.base_pose().y_cm);
  const double d_cm = to_vantage.norm();
  if (d_cm < ctx.config.vantage_return_cm) return false;
  // Back straight up the way the approach came when facing away from the
  // vantage point (no turn in place beside the furniture), else drive there.
  double heading3 = std::numeric_limits<double>::quiet_NaN();
  if (search.have_aim) {
    const Eigen::Vector2d v = search.aim_odom_cm.head<2>() - search.vantage_cm;
    heading3 = std::atan2(v.y(), v.x());
  }
  ctx.base_goal.SetTo(ctx.base_pose(), search.vantage_cm, heading3, false);
  ctx.mark.tracking = false;
  Enter(ctx, Stage::kReturn);
  return true;
}

void SearchPhase::StartSurvey(ControllerContext& ctx, bool keep_anchor) {
  OdometryCorrector& odom = ctx.odometry.corrector;
  survey_.Start(odom.raw_unwrapped_yaw());
  ctx.search.memory.StartSurvey();
  ctx.search.have_vantage = true;
  ctx.search.vantage_cm = Eigen::Vector2d(ctx.base_pose().x_cm, ctx.base_pose().y_cm);
  if (!keep_anchor) {
    state_.survey_anchor_raw_rad = odom.raw_unwrapped_yaw();
    state_.survey_anchor_yaw_rad = ctx.base_pose().yaw_rad;
  }
  state_.survey_frame_utime = -1;
  EnterStage(ctx, Stage::kSurvey);
}

void SearchPhase::FeedResurvey(ControllerContext& ctx, const ControllerInputs& in) {
  OdometryState& odometry = ctx.odometry;
  if (state_.resurvey_stage_utime != ctx.clock.stage_start_utime ||
      state_.resurvey_sign != ctx.search.turn_sign) {
    resurvey_.Start(odometry.corrector.raw_unwrapped_yaw());
    state_.resurvey_anchor_yaw_rad = odometry.base_pose.yaw_rad;
    state_.resurvey_stage_utime = ctx.clock.stage_start_utime;
    state_.resurvey_sign = ctx.search.turn_sign;
    state_.resurvey_frame_utime = -1;
  }
  if (resurvey_.done() || in.detections.image_utime == state_.resurvey_frame_utime) return;
  state_.resurvey_frame_utime = in.detections.image_utime;
  const int n = SurveyRingsOf(in, survey_rings_.data());
  if (resurvey_.AddFrame(odometry.corrector.RawUnwrappedYawAt(in.detections.image_utime),
                         survey_rings_.data(), n) &&
      (!odometry.yaw_scale_measured ||
       resurvey_.k_yaw() > odometry.corrector.yaw_scale() + ctx.config.resurvey_min_gain)) {
    odometry.yaw_scale_measured = true;
    // Re-based on this turn: its own yaw is recomputed with the new scale.
    odometry.corrector.SetYawScale(resurvey_.k_yaw(), resurvey_.start_raw_yaw(),
                                   state_.resurvey_anchor_yaw_rad);
    odometry.base_pose = odometry.corrector.corrected();
    state_.turn_prev_yaw_rad = odometry.base_pose.yaw_rad;
  }
}

// One revolution in place with the arm still, every fresh frame's rings fed
// with the odometry yaw at its capture time. Which marks they are does not
// matter here; the search proper (kTurn) starts afterwards on the corrected
// odometry, so the bearings and positions it remembers are not skewed by the
// slip.
void SearchPhase::StepSurvey(ControllerContext& ctx, const ControllerInputs& in) {
  const ServoConfig& config = ctx.config;
  OdometryState& odometry = ctx.odometry;
  ctx.commands.ArmHold();
  if (HandleArmContact(ctx, in)) return;
  if (HoldWhileBlind(ctx, in)) return;
  if (in.detections.image_utime != state_.survey_frame_utime) {
    state_.survey_frame_utime = in.detections.image_utime;
    const double frame_raw_yaw = odometry.corrector.RawUnwrappedYawAt(in.detections.image_utime);
    const Transform base_T_cam = ctx.BaseTCam(ArmJoints(in));
    const int n = SurveyRingsOf(in, survey_rings_.data());
    for (int i = 0; i < in.detections.num_marks && i < kMaxMarks; ++i) {
      const MarkInput& m = in.detections.marks[i];
      if (!(m.m00_px > 0.0) || !m.center_px.allFinite() || !m.center_normalized.allFinite())
        continue;
      // The panorama SEARCH chooses from afterwards (SearchMemory).
      const SurveySightingKind kind = ctx.MatchesTask(m.payload) ? SurveySightingKind::kTarget
                                      : m.payload.valid          ? SurveySightingKind::kOther
                                                                 : SurveySightingKind::kUndecoded;
      const double diameter = kind == SurveySightingKind::kUndecoded ? config.undecoded_diameter_mm
                              : m.payload.diameter_mm > 0.0          ? m.payload.diameter_mm
                                                            : config.grasp.default_diameter_mm;
      ctx.search.memory.AddSurveySighting(
          kind, frame_raw_yaw,
          EstimateBaseTMark(m, base_T_cam, diameter, config.camera).translation(),
          base_T_cam.translation().head<2>(), m.m00_px,
          m.axis_ratio < std::cos(config.oblique_candidate_rad), m.center_normalized.x());
    }
    if (survey_.AddFrame(frame_raw_yaw, survey_rings_.data(), n)) {
      odometry.yaw_scale_measured = true;
      odometry.corrector.SetYawScale(survey_.k_yaw(), state_.survey_anchor_raw_rad,
                                     state_.survey_anchor_yaw_rad);
      odometry.base_pose = odometry.corrector.corrected();
      FileSurveySightings(ctx);
      return;
    }
  }
  const double raw_yaw = odometry.corrector.raw_unwrapped_yaw();
  if (survey_.exhausted(raw_yaw) || survey_.turned(raw_yaw) > config.survey_max_turn_rad) {
    FileSurveySightings(ctx);  // no ring came round twice: the yaw scale stays 1
    return;
  }
  ctx.commands.Base(0.0, ctx.search.turn_sign * config.survey_w_rad_s);
}

void SearchPhase::FileSurveySightings(ControllerContext& ctx) {
  Eigen::Vector3d target;
  if (ctx.search.memory.FinishSurvey(ctx.odometry.corrector.yaw_scale(),
                                     state_.survey_anchor_raw_rad, state_.survey_anchor_yaw_rad,
                                     Eigen::Vector2d(ctx.base_pose().x_cm, ctx.base_pose().y_cm),
                                     ctx.config.reject_radius_cm, &target)) {
    ctx.mark.target_odom_cm = target;
    ctx.mark.have_target_position = true;
  }
  AimNext(ctx);
  SetSearchTurn(ctx, true);
  EnterStage(ctx, Stage::kTurn);
}

void SearchPhase::BackOffFromTurnContact(ControllerContext& ctx, bool rear) {
  // Turning in place swept a corner of the base (or the arm) into something:
  // move away from it (back off from a front contact, forward from a rear
  // one) and turn the other way.
  ++ctx.contact.count;
  state_.backoff_cause = state_.stage == Stage::kSurvey   ? BackOffCause::kSurveyContact
                         : state_.stage == Stage::kReturn ? BackOffCause::kReturnContact
                                                          : BackOffCause::kTurnContact;
  ctx.contact.rear = rear;
  ctx.search.turn_sign = -ctx.search.turn_sign;
  ctx.base_goal.Set(ctx.base_pose(), 0.0,
                    ctx.contact.rear ? ctx.config.backoff_cm : -ctx.config.backoff_cm, 0.0);
  EnterStage(ctx, Stage::kBackOff);
}

void SearchPhase::EnterBackOffFromApproach(ControllerContext& ctx) {
  ctx.base_goal.Set(ctx.base_pose(), 0.0, -ctx.config.backoff_cm, 0.0);
  Enter(ctx, Stage::kBackOff);
  state_.backoff_cause = BackOffCause::kApproachBlocked;
}

bool SearchPhase::RecoverFromBumper(ControllerContext& ctx, bool rear) {
  const bool turning = state_.stage == Stage::kTurn || state_.stage == Stage::kSurvey ||
                       state_.stage == Stage::kReturn;
  if (!turning) return false;
  BackOffFromTurnContact(ctx, rear);
  return true;
}

bool SearchPhase::ArmContactWhileTurning(ControllerContext& ctx, const ControllerInputs& in,
                                         double* deviation_rad) {
  *deviation_rad = 0.0;
  if (!(ctx.config.arm_contact_rad > 0.0)) return false;
  const Eigen::Vector3d q = ArmJoints(in);
  if (!q.allFinite()) return false;
  if (state_.arm_hold_stage_utime != ctx.clock.stage_start_utime) {
    // Held from where it comes to rest: an arm still braking from the
    // previous phase's motion moves by itself.
    if (!ctx.ArmAtRest(in)) return false;
    state_.arm_hold_stage_utime = ctx.clock.stage_start_utime;
    state_.arm_hold_ref_rad = q;
    return false;
  }
  *deviation_rad = (q - state_.arm_hold_ref_rad).cwiseAbs().maxCoeff();
  return *deviation_rad > ctx.config.arm_contact_rad;
}

bool SearchPhase::HandleArmContact(ControllerContext& ctx, const ControllerInputs& in) {
  double deviation_rad = 0.0;
  if (!ArmContactWhileTurning(ctx, in, &deviation_rad)) return false;
  if (ctx.contact.count >= ctx.config.max_bumper_recoveries) {
    ctx.Fail(
        "arm contact while turning in SEARCH (the held arm moved %.1f mrad) after %d recoveries",
        1e3 * deviation_rad, ctx.contact.count);
    return true;
  }
  // The gripper leads in the search posture: a contact is in front.
  BackOffFromTurnContact(ctx, false);
  return true;
}

}  // namespace vsgrasp
