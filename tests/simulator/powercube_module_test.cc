// The PowerCube module's M5 behaviour: trapezoidal ramps within the limits, velocity
// mode and its watchdog, limit violations raising error bits until RESET, halt, home.

#include "simulator/powercube_module.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vsgrasp::sim {
namespace {

constexpr double kDt = 0.001;

ModuleLimits Limits() {
  ModuleLimits l;
  l.soft_min_rad = -2.0;
  l.soft_max_rad = 2.0;
  l.max_velocity_rad_s = 1.5;
  l.max_acceleration_rad_s2 = 3.0;
  return l;
}

// Steps a module whose joint follows its setpoint exactly; returns the time taken to
// reach RAMP_END (or -1) and checks the velocity/acceleration bounds on the way.
double RunRamp(PowercubeModule* m, double* t, double v_limit, double a_limit, double timeout_s) {
  double v_prev = m->setpoint_velocity_rad_s();
  const double start = *t;
  while (*t - start < timeout_s) {
    m->Step(*t, kDt, m->setpoint_position_rad());
    *t += kDt;
    const double v = m->setpoint_velocity_rad_s();
    EXPECT_LE(std::abs(v), v_limit + 1e-9);
    EXPECT_LE(std::abs(v - v_prev), a_limit * kDt + 1e-9);
    v_prev = v;
    if (m->state() & M5State::kRampEnd) return *t - start;
  }
  return -1;
}

TEST(PowercubeModuleTest, RampIsATrapezoidWithinTheRampLimits) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  ASSERT_EQ(m.MoveRamp(1.5, 1.0, 2.0, t), ModuleCommandStatus::kAccepted);
  bool saw_acc = false, saw_steady = false, saw_dec = false;
  double v_prev = 0;
  for (int i = 0; i < 5000 && !(m.state() & M5State::kRampEnd); ++i) {
    m.Step(t, kDt, m.setpoint_position_rad());
    t += kDt;
    const int32_t s = m.state();
    saw_acc |= (s & M5State::kRampAcc) != 0;
    saw_steady |= (s & M5State::kRampSteady) != 0;
    saw_dec |= (s & M5State::kRampDec) != 0;
    if (!(s & M5State::kRampEnd)) {
      EXPECT_TRUE(s & M5State::kMotion);
    }
    ASSERT_LE(std::abs(m.setpoint_velocity_rad_s()), 1.0 + 1e-9);
    ASSERT_LE(std::abs(m.setpoint_velocity_rad_s() - v_prev), 2.0 * kDt + 1e-9);
    v_prev = m.setpoint_velocity_rad_s();
  }
  EXPECT_TRUE(saw_acc && saw_steady && saw_dec);
  EXPECT_DOUBLE_EQ(m.setpoint_position_rad(), 1.5);
  EXPECT_EQ(m.setpoint_velocity_rad_s(), 0.0);
  // Trapezoid time: d / v + v / a = 1.5 + 0.5 = 2.0 s.
  EXPECT_NEAR(t, 2.0, 0.02);
  EXPECT_FALSE(m.state() & M5State::kMotion);
}

TEST(PowercubeModuleTest, RampLimitsAboveTheModulesAreClampedAndShortMovesAreTriangles) {
  PowercubeModule m(Limits(), 0.5, true);
  double t = 0;
  ASSERT_EQ(m.MoveRamp(-0.5, 10.0, 100.0, t), ModuleCommandStatus::kAccepted);
  const double took = RunRamp(&m, &t, 1.5, 3.0, 5.0);
  // d = 1 rad at 1.5 rad/s and 3 rad/s^2: 1/1.5 + 0.5 = 1.1667 s.
  EXPECT_NEAR(took, 1.0 / 1.5 + 0.5, 0.02);
  // A short move never reaches the ramp speed: triangle, t = 2 sqrt(d / a).
  ASSERT_EQ(m.MoveRamp(-0.4, 0, 0, t), ModuleCommandStatus::kAccepted);
  const double took2 = RunRamp(&m, &t, 1.5, 3.0, 5.0);
  EXPECT_NEAR(took2, 2.0 * std::sqrt(0.1 / 3.0), 0.01);
  EXPECT_NEAR(m.setpoint_position_rad(), -0.4, 1e-12);
}

TEST(PowercubeModuleTest, NewTargetMidMoveReplansWithoutBreakingLimits) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  m.MoveRamp(1.8, 0, 0, t);
  for (int i = 0; i < 700; ++i, t += kDt) m.Step(t, kDt, m.setpoint_position_rad());
  ASSERT_GT(m.setpoint_velocity_rad_s(), 1.0);
  m.MoveRamp(0.2, 0, 0, t);  // reverse while moving fast
  EXPECT_GT(RunRamp(&m, &t, 1.5, 3.0, 10.0), 0);
  EXPECT_NEAR(m.setpoint_position_rad(), 0.2, 1e-12);
}

TEST(PowercubeModuleTest, TargetBeyondSoftLimitIsAnErrorUntilReset) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  EXPECT_EQ(m.MoveRamp(2.5, 0, 0, t), ModuleCommandStatus::kEnteredError);
  const int32_t s = m.state();
  EXPECT_TRUE(s & M5State::kError);
  EXPECT_TRUE(s & M5State::kBeyondSoft);
  EXPECT_TRUE(s & M5State::kHalt);
  EXPECT_EQ(m.error(), ModuleError::kPositionLimit);
  // Stays in error: motion commands are ignored, for any length of time.
  for (int i = 0; i < 2000; ++i, t += kDt) {
    if (i % 10 == 0) {
      EXPECT_EQ(m.MoveRamp(1.0, 0, 0, t), ModuleCommandStatus::kIgnoredInError);
      EXPECT_EQ(m.MoveVelocity(0.5, t), ModuleCommandStatus::kIgnoredInError);
    }
    m.Step(t, kDt, m.setpoint_position_rad());
    ASSERT_TRUE(m.state() & M5State::kError);
  }
  EXPECT_NEAR(m.setpoint_position_rad(), 0.0, 1e-12);
  EXPECT_EQ(m.Reset(t), ModuleCommandStatus::kAccepted);
  EXPECT_FALSE(m.state() & (M5State::kError | M5State::kBeyondSoft | M5State::kHalt));
  EXPECT_EQ(m.error(), ModuleError::kNone);
  EXPECT_EQ(m.MoveRamp(1.0, 0, 0, t), ModuleCommandStatus::kAccepted);
  EXPECT_GT(RunRamp(&m, &t, 1.5, 3.0, 5.0), 0);
  EXPECT_NEAR(m.setpoint_position_rad(), 1.0, 1e-12);
}

TEST(PowercubeModuleTest, VelocityBeyondMaximumIsAnError) {
  PowercubeModule m(Limits(), 0.0, true);
  EXPECT_EQ(m.MoveVelocity(1.6, 0), ModuleCommandStatus::kEnteredError);
  EXPECT_EQ(m.error(), ModuleError::kVelocityLimit);
  EXPECT_TRUE(m.state() & M5State::kError);
}

TEST(PowercubeModuleTest, VelocityModeRunsIntoTheSoftLimitAndStopsInError) {
  PowercubeModule m(Limits(), 1.5, true);
  double t = 0;
  for (int i = 0; i < 3000; ++i, t += kDt) {
    if (i % 10 == 0 && !(m.state() & M5State::kError)) m.MoveVelocity(1.0, t);
    m.Step(t, kDt, m.setpoint_position_rad());
    ASSERT_LE(m.setpoint_position_rad(), 2.0);
  }
  EXPECT_TRUE(m.state() & M5State::kBeyondSoft);
  EXPECT_EQ(m.error(), ModuleError::kPositionLimit);
  EXPECT_EQ(m.setpoint_velocity_rad_s(), 0.0);
}

TEST(PowercubeModuleTest, VelocityWatchdogHaltsAfter250ms) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  m.MoveVelocity(0.5, t);
  double halted_at = -1;
  for (int i = 0; i < 1000; ++i, t += kDt) {
    m.Step(t, kDt, m.setpoint_position_rad());
    if (halted_at < 0 && (m.state() & M5State::kError)) halted_at = t;
  }
  EXPECT_NEAR(halted_at, 0.25, 2 * kDt);
  EXPECT_EQ(m.error(), ModuleError::kWatchdog);
  EXPECT_EQ(m.setpoint_velocity_rad_s(), 0.0);
}

TEST(PowercubeModuleTest, HaltStopsAndStaysHaltedUntilReset) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  m.MoveRamp(1.9, 0, 0, t);
  for (int i = 0; i < 500; ++i, t += kDt) m.Step(t, kDt, m.setpoint_position_rad());
  m.Halt(t);
  for (int i = 0; i < 1000; ++i, t += kDt) m.Step(t, kDt, m.setpoint_position_rad());
  EXPECT_EQ(m.setpoint_velocity_rad_s(), 0.0);
  EXPECT_TRUE(m.state() & M5State::kHalt);
  EXPECT_TRUE(m.state() & M5State::kBrakeActive);
  EXPECT_EQ(m.MoveRamp(0.0, 0, 0, t), ModuleCommandStatus::kIgnoredInError);
  m.Reset(t);
  EXPECT_EQ(m.MoveRamp(0.0, 0, 0, t), ModuleCommandStatus::kAccepted);
}

TEST(PowercubeModuleTest, UnhomedModuleRefusesMotionUntilHomed) {
  PowercubeModule m(Limits(), 0.7, false);
  double t = 0;
  EXPECT_FALSE(m.state() & M5State::kHome);
  EXPECT_EQ(m.MoveRamp(0.2, 0, 0, t), ModuleCommandStatus::kEnteredError);
  EXPECT_EQ(m.error(), ModuleError::kNotHomed);
  m.Reset(t);
  ASSERT_EQ(m.Home(t), ModuleCommandStatus::kAccepted);
  EXPECT_GT(RunRamp(&m, &t, 0.75 + 1e-9, 3.0, 5.0), 0);  // homing at half speed
  EXPECT_TRUE(m.state() & M5State::kHome);
  EXPECT_NEAR(m.setpoint_position_rad(), 0.0, 1e-12);
  EXPECT_EQ(m.MoveRamp(0.2, 0, 0, t), ModuleCommandStatus::kAccepted);
}

TEST(PowercubeModuleTest, TrackingErrorWhenTheJointIsBlocked) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  m.MoveRamp(1.0, 0, 0, t);
  for (int i = 0; i < 2000; ++i, t += kDt) m.Step(t, kDt, 0.0);  // joint stuck at 0
  EXPECT_TRUE(m.state() & M5State::kTowError);
  EXPECT_EQ(m.error(), ModuleError::kTracking);
  EXPECT_NEAR(m.setpoint_position_rad(), 0.0, 1e-9);  // holds where the joint is
}

TEST(PowercubeModuleTest, NonFiniteCommandsAreRejected) {
  PowercubeModule m(Limits(), 0.0, true);
  EXPECT_EQ(m.MoveRamp(NAN, 0, 0, 0), ModuleCommandStatus::kRejectedNonFinite);
  EXPECT_EQ(m.MoveVelocity(INFINITY, 0), ModuleCommandStatus::kRejectedNonFinite);
  EXPECT_FALSE(m.state() & M5State::kError);
}

TEST(PowercubeModuleTest, StepMoveRunsAtDistanceOverTimeAndArrivesAboutVOverALater) {
  PowercubeModule m(Limits(), 0.0, true);
  double t = 0;
  // 0.6 rad in 1 s: 0.6 rad/s, reached after 1 s plus the acceleration's 0.6 / 3 = 0.2 s
  // (half of it lost at the start, half at the end of the trapezoid).
  ASSERT_EQ(m.MoveStep(0.6, 1.0, t), ModuleCommandStatus::kAccepted);
  EXPECT_DOUBLE_EQ(m.step_velocity_rad_s(), 0.6);
  EXPECT_FALSE(m.step_velocity_limited());
  const double took = RunRamp(&m, &t, 0.6, 3.0, 5.0);
  EXPECT_NEAR(took, 1.2, 0.02);
  EXPECT_DOUBLE_EQ(m.setpoint_position_rad(), 0.6);
  // Backwards, asking for more than the module's 1.5 rad/s: limited, and said so.
  ASSERT_EQ(m.MoveStep(-1.4, 0.5, t), ModuleCommandStatus::kAccepted);
  EXPECT_DOUBLE_EQ(m.step_velocity_rad_s(), -1.5);
  EXPECT_TRUE(m.step_velocity_limited());
  EXPECT_GT(RunRamp(&m, &t, 1.5, 3.0, 5.0), 0);
  EXPECT_DOUBLE_EQ(m.setpoint_position_rad(), -1.4);
  // No time: as fast as the module can.
  ASSERT_EQ(m.MoveStep(-1.0, 0.0, t), ModuleCommandStatus::kAccepted);
  EXPECT_DOUBLE_EQ(m.step_velocity_rad_s(), 1.5);
}

TEST(PowercubeModuleTest, StepMoveBeyondTheSoftLimitIsAnErrorLikeARamp) {
  PowercubeModule m(Limits(), 0.0, true);
  EXPECT_EQ(m.MoveStep(2.5, 1.0, 0.0), ModuleCommandStatus::kEnteredError);
  EXPECT_EQ(m.error(), ModuleError::kPositionLimit);
  EXPECT_TRUE(m.state() & M5State::kBeyondSoft);
  EXPECT_EQ(m.MoveStep(0.5, 1.0, 0.0), ModuleCommandStatus::kIgnoredInError);
  EXPECT_EQ(m.MoveStep(NAN, 1.0, 0.0), ModuleCommandStatus::kRejectedNonFinite);
  m.Reset(0.0);
  EXPECT_EQ(m.MoveStep(0.5, 1.0, 0.0), ModuleCommandStatus::kAccepted);
  PowercubeModule unhomed(Limits(), 0.0, false);
  EXPECT_EQ(unhomed.MoveStep(0.5, 1.0, 0.0), ModuleCommandStatus::kEnteredError);
  EXPECT_EQ(unhomed.error(), ModuleError::kNotHomed);
}

TEST(PowercubeModuleTest, CommunicationWatchdogExpiryIsAWatchdogErrorUntilReset) {
  PowercubeModule m(Limits(), 0.0, true);
  ASSERT_EQ(m.MoveRamp(1.0, 0, 0, 0.0), ModuleCommandStatus::kAccepted);
  double t = 0;
  for (int i = 0; i < 100; ++i, t += kDt) m.Step(t, kDt, m.setpoint_position_rad());
  ASSERT_GT(m.setpoint_velocity_rad_s(), 0.0);
  m.WatchdogExpired();
  EXPECT_EQ(m.error(), ModuleError::kWatchdog);
  EXPECT_TRUE(m.state() & M5State::kError);
  for (int i = 0; i < 1000; ++i, t += kDt) m.Step(t, kDt, m.setpoint_position_rad());
  EXPECT_EQ(m.setpoint_velocity_rad_s(), 0.0);  // stopped at the maximum deceleration
  EXPECT_TRUE(m.brake_active());
  m.Reset(t);
  EXPECT_EQ(m.error(), ModuleError::kNone);
}

}  // namespace
}  // namespace vsgrasp::sim
