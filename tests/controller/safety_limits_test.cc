// ApplySafetyLimits (controller/safety.h): what the outputs are when stopped,
// held or idle, that every number is limited and finite, and the gripper's
// send-on-change rule.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "controller/driver_bits.h"
#include "controller/safety.h"

namespace vsgrasp {
namespace {

class SafetyLimitsTest : public ::testing::Test {
 protected:
  void Apply(const OutputGate& gate, std::int64_t now_utime = 1'000'000) {
    ApplySafetyLimits(in_, requested_, gate, arm_limits_, base_limits_, 0.01, now_utime, &memory_,
                      &out_);
  }
  ControllerInputs in_;
  MotionCommands requested_;
  PowercubeLimits arm_limits_;
  BaseLimits base_limits_;
  SafetyLimitsMemory memory_;
  ControllerOutputs out_;
};

TEST_F(SafetyLimitsTest, AStopHaltsEverythingAndAnEstopHaltsTheGripperToo) {
  requested_.v_cm_s = 10.0;
  requested_.w_rad_s = 0.5;
  for (auto& a : requested_.arm) {
    a.mode = ArmMode::kVelocity;
    a.velocity_rad_s = 0.3;
  }
  requested_.gripper = GripperCommandOutput{true, GripperMode::kMove, 5.0, 4.0, 0.0};
  OutputGate failed;
  failed.stopped = true;
  Apply(failed);
  EXPECT_EQ(out_.base.mode, BaseMode::kStop);
  EXPECT_EQ(out_.base.v_cm_s, 0.0);
  for (const auto& a : out_.arm) EXPECT_EQ(a.mode, ArmMode::kHalt);
  EXPECT_EQ(out_.gripper.mode, GripperMode::kMove);  // a failed task leaves the gripper be

  OutputGate estop;
  estop.estop = estop.stopped = true;
  Apply(estop, 2'000'000);
  EXPECT_TRUE(out_.gripper.active);
  EXPECT_EQ(out_.gripper.mode, GripperMode::kHalt);
  // The e-stop's HALT is repeated at 10 Hz, not every cycle.
  Apply(estop, 2'050'000);
  EXPECT_FALSE(out_.gripper.active);
  Apply(estop, 2'110'000);
  EXPECT_TRUE(out_.gripper.active);
}

TEST_F(SafetyLimitsTest, HeldOrIdleOutputsAreZeroVelocities) {
  requested_.v_cm_s = 10.0;
  requested_.base_mode = BaseMode::kEnable;
  for (auto& a : requested_.arm) {
    a.mode = ArmMode::kPositionRamp;
    a.position_rad = 1.0;
  }
  for (bool hold : {true, false}) {
    OutputGate gate;
    gate.hold = hold;
    gate.idle = !hold;
    Apply(gate);
    EXPECT_EQ(out_.base.mode, BaseMode::kVelocity);
    EXPECT_EQ(out_.base.v_cm_s, 0.0);
    for (const auto& a : out_.arm) {
      EXPECT_EQ(a.mode, ArmMode::kVelocity);
      EXPECT_EQ(a.velocity_rad_s, 0.0);
    }
  }
  // Active: ENABLE passes with zero numbers; the ramp is clamped and rated.
  Apply(OutputGate{});
  EXPECT_EQ(out_.base.mode, BaseMode::kEnable);
  EXPECT_EQ(out_.base.v_cm_s, 0.0);
  EXPECT_EQ(out_.arm[0].mode, ArmMode::kPositionRamp);
  EXPECT_DOUBLE_EQ(out_.arm[0].position_rad, 1.0);
  EXPECT_DOUBLE_EQ(out_.arm[0].max_velocity_rad_s,
                   arm_limits_.rate_fraction * arm_limits_.modules[0].max_velocity_rad_s);
}

TEST_F(SafetyLimitsTest, CommandsAreSaturatedAndNonFiniteOnesZeroedAndCounted) {
  requested_.v_cm_s = 1000.0;
  requested_.w_rad_s = std::numeric_limits<double>::quiet_NaN();
  requested_.arm[0].mode = ArmMode::kVelocity;
  requested_.arm[0].velocity_rad_s = 100.0;
  requested_.arm[1].mode = ArmMode::kPositionRamp;
  requested_.arm[1].position_rad = 100.0;
  requested_.arm[2].mode = ArmMode::kVelocity;
  requested_.arm[2].velocity_rad_s = std::numeric_limits<double>::infinity();
  Apply(OutputGate{});
  // From rest, one 10 ms cycle: the acceleration limits bound the step.
  EXPECT_DOUBLE_EQ(out_.base.v_cm_s, base_limits_.max_acc_cm_s2 * 0.01);
  EXPECT_EQ(out_.base.w_rad_s, 0.0);
  EXPECT_NEAR(out_.arm[0].velocity_rad_s,
              arm_limits_.rate_fraction * arm_limits_.modules[0].max_acceleration_rad_s2 * 0.01,
              1e-12);
  EXPECT_DOUBLE_EQ(out_.arm[1].position_rad,
                   arm_limits_.modules[1].max_position_rad - arm_limits_.position_margin_rad);
  EXPECT_EQ(out_.arm[2].velocity_rad_s, 0.0);
  // w is zeroed by SaturateBase, theta6's velocity by SaturateModuleVelocity:
  // nothing non-finite reaches SanitizeFinite, so nothing is counted.
  EXPECT_EQ(memory_.sanitized, 0);
  requested_.gripper = GripperCommandOutput{true, GripperMode::kMove,
                                            std::numeric_limits<double>::quiet_NaN(), 4.0, 0.0};
  Apply(OutputGate{});
  EXPECT_EQ(out_.gripper.width_cm, 0.0);
  EXPECT_EQ(memory_.sanitized, 1);
}

TEST_F(SafetyLimitsTest, AnUnchangedGripperCommandIsRepeatedOnlyWhileNotObeyed) {
  requested_.gripper = GripperCommandOutput{true, GripperMode::kGrip, 0.0, 4.0, 30.0};
  Apply(OutputGate{}, 1'000'000);
  EXPECT_TRUE(out_.gripper.active);  // new: sent
  Apply(OutputGate{}, 1'010'000);
  EXPECT_FALSE(out_.gripper.active);       // unchanged
  in_.gripper.state = kModuleStateMotion;  // obeying: not repeated
  Apply(OutputGate{}, 1'600'000);
  EXPECT_FALSE(out_.gripper.active);
  in_.gripper.state = 0;  // not obeying after 0.5 s: repeated
  Apply(OutputGate{}, 1'600'000);
  EXPECT_TRUE(out_.gripper.active);
  requested_.gripper.force_n = 20.0;  // changed: sent at once
  Apply(OutputGate{}, 1'610'000);
  EXPECT_TRUE(out_.gripper.active);
  EXPECT_EQ(out_.gripper.force_n, 20.0);
}

}  // namespace
}  // namespace vsgrasp
