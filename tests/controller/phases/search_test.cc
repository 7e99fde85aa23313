// SearchPhase (controller/phases/search.h) on its own: the stages of getting
// ready, the survey or the turn after the posture, and the back-off after a
// contact while turning.

#include "controller/phases/search.h"

#include <gtest/gtest.h>

#include <cstring>

#include "tests/controller/phases/phase_fixture.h"

namespace vsgrasp {
namespace {

using Stage = SearchPhase::Stage;

class SearchPhaseTest : public PhaseTest {};

TEST_F(SearchPhaseTest, PrepareResetsHomesAndEnablesUntilReady) {
  in_->arm.modules[0].state = kModuleStateHome | kModuleStateError;
  in_->arm.modules[1].state = 0;  // not homed
  in_->gripper.state = 0;
  in_->base.motors_enabled = false;
  ctx_->clock.now_utime = 0;
  phases_->search.Enter(*ctx_, Stage::kPrepare);
  StepAt(0.0);
  EXPECT_EQ(ctx_->commands.arm[0].mode, ArmMode::kReset);
  EXPECT_EQ(ctx_->commands.arm[1].mode, ArmMode::kHome);
  EXPECT_EQ(ctx_->commands.arm[2].mode, ArmMode::kVelocity);
  EXPECT_TRUE(ctx_->commands.gripper.active);
  EXPECT_EQ(ctx_->commands.gripper.mode, GripperMode::kHome);
  EXPECT_EQ(ctx_->commands.base_mode, BaseMode::kEnable);
  // The enable is repeated at most every 0.5 s.
  StepAt(0.2);
  EXPECT_EQ(ctx_->commands.base_mode, BaseMode::kVelocity);
  StepAt(0.6);
  EXPECT_EQ(ctx_->commands.base_mode, BaseMode::kEnable);
  EXPECT_EQ(phases_->search.stage(), Stage::kPrepare);
  EXPECT_TRUE(phases_->search.preparing());

  Rebuild();  // all ready
  phases_->search.Enter(*ctx_, Stage::kPrepare);
  StepAt(0.0);
  EXPECT_EQ(phases_->search.stage(), Stage::kPosture);
  EXPECT_FALSE(phases_->search.preparing());
}

TEST_F(SearchPhaseTest, APersistingModuleErrorFailsAfterThePrepareTimeout) {
  in_->arm.modules[2].state = kModuleStateError;
  in_->arm.modules[2].error_code = 4;
  phases_->search.Enter(*ctx_, Stage::kPrepare);
  StepAt(config_.prepare_timeout_s - 1.0);
  EXPECT_EQ(ctx_->clock.phase, Phase::kSearch);
  StepAt(config_.prepare_timeout_s + 0.1);
  EXPECT_EQ(ctx_->clock.phase, Phase::kFailed);
  EXPECT_FALSE(ctx_->task.active);
  EXPECT_STREQ(ctx_->reason, "arm module 4 (theta6) error 4 (tracking) persists after RESET");
}

TEST_F(SearchPhaseTest, ThePostureLeadsToTheSurveyOrWithoutItToTheTurn) {
  for (bool survey : {true, false}) {
    config_.survey_turn = survey;
    Rebuild();
    ctx_->odometry.corrector.Reset(PlanarPose{20.0, 10.0, 0.5}, 0);
    ctx_->odometry.base_pose = ctx_->odometry.corrector.corrected();
    phases_->search.Enter(*ctx_, Stage::kPosture);
    SetArm(Eigen::Vector3d::Zero());
    StepAt(0.0);
    EXPECT_EQ(phases_->search.stage(), Stage::kPosture);
    EXPECT_EQ(ctx_->commands.arm[0].mode, ArmMode::kPositionRamp);
    EXPECT_DOUBLE_EQ(ctx_->commands.arm[0].position_rad, config_.search_arm_rad[0]);
    SetArm(config_.search_arm_rad);
    StepAt(1.0);
    EXPECT_EQ(phases_->search.stage(), survey ? Stage::kSurvey : Stage::kTurn);
    EXPECT_TRUE(ctx_->search.have_vantage);
    EXPECT_DOUBLE_EQ(ctx_->search.vantage_cm.x(), 20.0);
    EXPECT_DOUBLE_EQ(ctx_->search.vantage_cm.y(), 10.0);
  }
}

TEST_F(SearchPhaseTest, AContactWhileTurningBacksOffAndTurnsTheOtherWay) {
  ctx_->odometry.base_pose = PlanarPose{0.0, 0.0, 0.0};
  phases_->search.Enter(*ctx_, Stage::kPosture);
  EXPECT_FALSE(phases_->search.RecoverFromBumper(*ctx_, false));  // not turning

  phases_->search.Enter(*ctx_, Stage::kTurn);
  ctx_->search.turn_sign = 1.0;
  ASSERT_TRUE(phases_->search.RecoverFromBumper(*ctx_, /*rear=*/true));
  EXPECT_EQ(phases_->search.stage(), Stage::kBackOff);
  EXPECT_TRUE(phases_->search.backing_off());
  EXPECT_EQ(ctx_->contact.count, 1);
  EXPECT_TRUE(ctx_->contact.rear);
  EXPECT_EQ(ctx_->search.turn_sign, -1.0);
  // Away from the rear bumper: forward.
  EXPECT_NEAR(ctx_->base_goal.goal_xy_cm().x(), config_.backoff_cm, 1e-12);

  // Backed off: the turn goes on, the other way.
  ctx_->odometry.base_pose = PlanarPose{config_.backoff_cm, 0.0, 0.0};
  SetArm(config_.search_arm_rad);
  in_->detections.image_utime = 1'000'000;  // a fresh, empty frame
  StepAt(1.0);
  EXPECT_EQ(phases_->search.stage(), Stage::kTurn);
  StepAt(1.01);
  EXPECT_EQ(phases_->search.stage(), Stage::kTurn);
  EXPECT_EQ(ctx_->commands.w_rad_s, -config_.search_w_rad_s);
}

TEST_F(SearchPhaseTest, ABlindTurnHoldsAndFailsAfterTheSearchTimeout) {
  phases_->search.Enter(*ctx_, Stage::kTurn);
  SetArm(config_.search_arm_rad);
  StepAt(1.0);  // no frame yet: stale
  EXPECT_STREQ(ctx_->commands.hold_reason, "detection stale");
  EXPECT_EQ(ctx_->commands.w_rad_s, 0.0);
  StepAt(config_.search_timeout_s + 0.5);
  EXPECT_EQ(ctx_->clock.phase, Phase::kFailed);
  EXPECT_NE(std::strstr(ctx_->reason, "is perception running?"), nullptr);
}

}  // namespace
}  // namespace vsgrasp
