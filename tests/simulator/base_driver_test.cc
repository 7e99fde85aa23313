// The base driver's behaviour: motors off until ENABLE, limits, the 250 ms watchdog,
// e-stop latch, odometry from the track speeds.

#include "simulator/base_driver.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

namespace vsgrasp::sim {
namespace {

constexpr double kDt = 0.002;

BaseLimits Limits() { return BaseLimits{}; }  // 0.6 m/s, 1.5 rad/s, 0.8 m/s^2, 3 rad/s^2, 250 ms

TEST(BaseDriverTest, MotorsAreOffUntilEnabled) {
  BaseDriver base(Limits());
  EXPECT_EQ(base.CommandVelocity(0.3, 0, 0.0), CommandStatus::kIgnoredInState);
  for (int i = 0; i < 100; ++i) base.Step(i * kDt, kDt);
  EXPECT_EQ(base.track_v_m_s(), 0.0);
  EXPECT_FALSE(base.flags() & BaseFlags::kMotorsEnabled);
  EXPECT_EQ(base.CommandEnable(0.2), CommandStatus::kAccepted);
  EXPECT_TRUE(base.flags() & BaseFlags::kMotorsEnabled);
  EXPECT_EQ(base.CommandVelocity(0.3, 0, 0.2), CommandStatus::kAccepted);
}

TEST(BaseDriverTest, WatchdogStopsTheBase250msAfterTheLastCommand) {
  BaseDriver base(Limits());
  base.CommandEnable(0);
  double t = 0;
  // Command 0.4 m/s every 10 ms for 1 s: the base reaches it.
  for (int i = 0; i < 500; ++i, t += kDt) {
    if (i % 5 == 0) {
      ASSERT_EQ(base.CommandVelocity(0.4, 0.5, t), CommandStatus::kAccepted);
    }
    base.Step(t, kDt);
  }
  EXPECT_NEAR(base.track_v_m_s(), 0.4, 1e-12);
  EXPECT_FALSE(base.flags() & BaseFlags::kWatchdogStopped);
  const double last_command = base.last_command_s();
  // Commands cease: full speed until 250 ms have passed, then a stop at max decel.
  double stopped_at = -1;
  for (int i = 0; i < 1000; ++i, t += kDt) {
    base.Step(t, kDt);
    if (t - last_command < 0.25 - 1e-9) {
      ASSERT_NEAR(base.track_v_m_s(), 0.4, 1e-12) << "stopped too early at " << t - last_command;
      ASSERT_FALSE(base.flags() & BaseFlags::kWatchdogStopped);
    } else {
      ASSERT_TRUE(base.flags() & BaseFlags::kWatchdogStopped);
    }
    if (stopped_at < 0 && base.track_v_m_s() == 0.0 && base.track_w_rad_s() == 0.0) stopped_at = t;
  }
  // Deceleration from 0.4 m/s at 0.8 m/s^2 takes 0.5 s.
  EXPECT_NEAR(stopped_at - last_command, 0.25 + 0.5, 0.01);
  // A new command clears the flag.
  base.CommandVelocity(0.1, 0, t);
  EXPECT_FALSE(base.flags() & BaseFlags::kWatchdogStopped);
}

TEST(BaseDriverTest, SpeedAndAccelerationLimits) {
  BaseDriver base(Limits());
  base.CommandEnable(0);
  double t = 0, v_prev = 0, w_prev = 0;
  for (int i = 0; i < 1500; ++i, t += kDt) {
    if (i % 5 == 0) base.CommandVelocity(5.0, -9.0, t);  // far beyond the limits
    base.Step(t, kDt);
    ASSERT_LE(std::abs(base.track_v_m_s() - v_prev), 0.8 * kDt + 1e-12);
    ASSERT_LE(std::abs(base.track_w_rad_s() - w_prev), 3.0 * kDt + 1e-12);
    v_prev = base.track_v_m_s();
    w_prev = base.track_w_rad_s();
  }
  EXPECT_DOUBLE_EQ(base.track_v_m_s(), 0.6);
  EXPECT_DOUBLE_EQ(base.track_w_rad_s(), -1.5);
}

TEST(BaseDriverTest, NonFiniteCommandIsRejectedAndTheLastSafeStateKept) {
  BaseDriver base(Limits());
  base.CommandEnable(0);
  base.CommandVelocity(0.1, 0.1, 0);
  EXPECT_EQ(base.CommandVelocity(std::nan(""), 0.1, 0.01), CommandStatus::kRejectedNonFinite);
  EXPECT_EQ(base.CommandVelocity(0.2, INFINITY, 0.01), CommandStatus::kRejectedNonFinite);
  // Within the watchdog period the base keeps following the last good command.
  for (int i = 0; i < 100; ++i) base.Step(i * kDt, kDt);
  EXPECT_NEAR(base.track_v_m_s(), 0.1, 1e-12);
  EXPECT_NEAR(base.track_w_rad_s(), 0.1, 1e-12);
  EXPECT_EQ(base.last_command_s(), 0.0);  // the rejected ones did not feed the watchdog
}

TEST(BaseDriverTest, BumpersAreReportedInTheFlags) {
  BaseDriver base(Limits());
  EXPECT_EQ(base.flags() & (BaseFlags::kBumperFront | BaseFlags::kBumperRear), 0);
  base.SetBumpers(true, false);
  EXPECT_EQ(base.flags() & (BaseFlags::kBumperFront | BaseFlags::kBumperRear),
            BaseFlags::kBumperFront);
  base.SetBumpers(false, true);
  EXPECT_EQ(base.flags() & (BaseFlags::kBumperFront | BaseFlags::kBumperRear),
            BaseFlags::kBumperRear);
  base.SetBumpers(false, false);
  EXPECT_EQ(base.flags() & (BaseFlags::kBumperFront | BaseFlags::kBumperRear), 0);
}

TEST(BaseDriverTest, EstopLatchesUntilEnable) {
  BaseDriver base(Limits());
  base.CommandEnable(0);
  double t = 0;
  for (int i = 0; i < 200; ++i, t += kDt) {
    base.CommandVelocity(0.3, 0, t);
    base.Step(t, kDt);
  }
  base.EStop();
  EXPECT_TRUE(base.flags() & BaseFlags::kEstopped);
  for (int i = 0; i < 500; ++i, t += kDt) {
    EXPECT_EQ(base.CommandVelocity(0.3, 0, t), CommandStatus::kIgnoredInState);
    base.Step(t, kDt);
  }
  EXPECT_EQ(base.track_v_m_s(), 0.0);
  base.CommandEnable(t);
  EXPECT_FALSE(base.flags() & BaseFlags::kEstopped);
  EXPECT_EQ(base.CommandVelocity(0.3, 0, t), CommandStatus::kAccepted);
}

TEST(BaseDriverTest, OdometryIntegratesACircle) {
  BaseDriver base(Limits());
  base.CommandEnable(0);
  double t = 0;
  // Constant (v, w) after the ramp: the path is a circle of radius v / w.
  const double v = 0.3, w = 0.6;
  for (int i = 0; i < 20000; ++i, t += kDt) {
    base.CommandVelocity(v, w, t);
    base.Step(t, kDt);
  }
  // Centre of the circle from the current pose: the distance to it is v / w... for
  // every pose on the circle once the ramp is over.
  auto centre = [&] {
    return Eigen::Vector2d(base.odom_x_m() - v / w * std::sin(base.odom_yaw_rad()),
                           base.odom_y_m() + v / w * std::cos(base.odom_yaw_rad()));
  };
  const Eigen::Vector2d c0 = centre();
  for (int i = 0; i < 3000; ++i, t += kDt) {
    base.CommandVelocity(v, w, t);
    base.Step(t, kDt);
    ASSERT_LT((centre() - c0).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace vsgrasp::sim
