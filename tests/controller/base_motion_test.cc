// BaseGoal (controller/base_motion.h): the turn / drive / turn tracker on a
// kinematic unicycle, its legs in order, reversing, coarse waypoints and the
// second leg of a route.

#include "controller/base_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/math/rotation.h"

namespace vsgrasp {
namespace {

constexpr double kDt = 0.01;

// A unicycle that does what it is told; its measured speeds are the last command.
struct Unicycle {
  PlanarPose pose;
  double v_cm_s = 0.0, w_rad_s = 0.0;

  bool AtRest(const BaseMotionConfig& c) const {
    return std::abs(v_cm_s) < c.rest_v_cm_s && std::abs(w_rad_s) < c.rest_w_rad_s;
  }
  void Apply(double v, double w) {
    v_cm_s = v;
    w_rad_s = w;
    pose.x_cm += v * kDt * std::cos(pose.yaw_rad);
    pose.y_cm += v * kDt * std::sin(pose.yaw_rad);
    pose.yaw_rad = WrapAngle(pose.yaw_rad + w * kDt);
  }
};

// Tracks `goal` until reached (at most max_s); records the legs seen in order.
bool Drive(BaseGoal* goal, Unicycle* base, const BaseMotionConfig& c,
           std::vector<BaseGoal::Leg>* legs, double max_s = 120.0) {
  for (int k = 0; k < static_cast<int>(max_s / kDt); ++k) {
    double v = 1e9, w = 1e9;
    const bool reached = goal->Track(base->pose, base->AtRest(c), c, &v, &w);
    if (legs != nullptr && (legs->empty() || legs->back() != goal->leg()))
      legs->push_back(goal->leg());
    if (reached) {
      EXPECT_EQ(v, 0.0);
      EXPECT_EQ(w, 0.0);
      return true;
    }
    if (goal->leg() == BaseGoal::Leg::kTurnToPath || goal->leg() == BaseGoal::Leg::kTurnToFinal) {
      EXPECT_EQ(v, 0.0) << "a turn leg turns in place";
    }
    EXPECT_LE(std::abs(v), c.max_v_cm_s);
    EXPECT_LE(std::abs(w), c.max_w_rad_s);
    base->Apply(v, w);
  }
  return false;
}

TEST(BaseMotionTest, TurnsDrivesAndTurnsIntoTheGoalPose) {
  const BaseMotionConfig c;
  Unicycle base;
  base.pose = {10.0, -5.0, 0.3};
  BaseGoal goal;
  goal.Set(base.pose, M_PI / 2, 50.0, -M_PI / 2);
  EXPECT_NEAR(goal.path_heading_rad(), 0.3 + M_PI / 2, 1e-12);
  EXPECT_NEAR(goal.final_heading_rad(), 0.3, 1e-12);
  const Eigen::Vector2d expected(10.0 - 50.0 * std::sin(0.3), -5.0 + 50.0 * std::cos(0.3));
  EXPECT_NEAR((goal.goal_xy_cm() - expected).norm(), 0.0, 1e-9);

  std::vector<BaseGoal::Leg> legs;
  ASSERT_TRUE(Drive(&goal, &base, c, &legs));
  const std::vector<BaseGoal::Leg> order = {BaseGoal::Leg::kTurnToPath, BaseGoal::Leg::kDrive,
                                            BaseGoal::Leg::kTurnToFinal, BaseGoal::Leg::kReached};
  EXPECT_EQ(legs, order);
  EXPECT_NEAR(base.pose.x_cm, expected.x(), 0.5);
  EXPECT_NEAR(base.pose.y_cm, expected.y(), 0.5);
  EXPECT_NEAR(WrapAngle(base.pose.yaw_rad - 0.3), 0.0, 2.0 * c.yaw_tolerance_rad);
}

TEST(BaseMotionTest, AGoalBehindIsReachedInReverseWithoutTurning) {
  const BaseMotionConfig c;
  Unicycle base;
  BaseGoal goal;
  goal.SetTo(base.pose, Eigen::Vector2d(-40.0, 0.0), std::nan(""), false);
  EXPECT_NEAR(goal.path_heading_rad(), 0.0, 1e-12);  // not pi: it backs up
  double v = 0.0, w = 0.0;
  EXPECT_FALSE(goal.Track(base.pose, true, c, &v, &w));
  EXPECT_EQ(goal.leg(), BaseGoal::Leg::kDrive);
  EXPECT_LT(v, 0.0);
  double max_abs_yaw = 0.0;
  for (int k = 0; k < 20000; ++k) {
    if (goal.Track(base.pose, base.AtRest(c), c, &v, &w)) break;
    base.Apply(v, w);
    max_abs_yaw = std::max(max_abs_yaw, std::abs(base.pose.yaw_rad));
  }
  EXPECT_EQ(goal.leg(), BaseGoal::Leg::kReached);
  EXPECT_NEAR(base.pose.x_cm, -40.0, 0.5);
  EXPECT_LT(max_abs_yaw, 0.01);

  // A goal ahead and to the side is turned toward and driven forward.
  BaseGoal ahead;
  ahead.SetTo(PlanarPose{}, Eigen::Vector2d(30.0, 30.0), 1.0, false);
  EXPECT_NEAR(ahead.path_heading_rad(), M_PI / 4, 1e-12);
  EXPECT_NEAR(ahead.final_heading_rad(), 1.0, 1e-12);
}

TEST(BaseMotionTest, ACoarseWaypointEndsWithinThreeCentimetresWithoutStopping) {
  const BaseMotionConfig c;
  BaseGoal goal;
  goal.SetTo(PlanarPose{}, Eigen::Vector2d(100.0, 0.0), std::nan(""), true);
  EXPECT_TRUE(goal.coarse());
  double v = 0.0, w = 0.0;
  // 2.5 cm short, moving: reached all the same (never at rest).
  EXPECT_TRUE(goal.Track(PlanarPose{97.5, 0.0, 0.0}, false, c, &v, &w));

  BaseGoal fine;
  fine.SetTo(PlanarPose{}, Eigen::Vector2d(100.0, 0.0), std::nan(""), false);
  // A fine goal's turn leg waits for rest, even when already on heading.
  EXPECT_FALSE(fine.Track(PlanarPose{97.5, 0.0, 0.0}, false, c, &v, &w));
  EXPECT_EQ(fine.leg(), BaseGoal::Leg::kTurnToPath);
  EXPECT_EQ(v, 0.0);
  EXPECT_FALSE(fine.Track(PlanarPose{97.5, 0.0, 0.0}, true, c, &v, &w));
  EXPECT_EQ(fine.leg(), BaseGoal::Leg::kDrive);
  EXPECT_GT(v, 0.0);
  // Within tolerance but still moving: not reached until at rest.
  EXPECT_FALSE(fine.Track(PlanarPose{99.9, 0.0, 0.0}, false, c, &v, &w));
  EXPECT_TRUE(fine.Track(PlanarPose{99.9, 0.0, 0.0}, true, c, &v, &w));
}

TEST(BaseMotionTest, ARouteViaThePointBehindDrivesItsSecondLegIntoTheIkEndPose) {
  const BaseMotionConfig c;
  // 5 cm to the left, same heading: the direct way turns a quarter there and back.
  const BaseMove lateral{M_PI / 2, 5.0, -M_PI / 2};
  BaseGoal direct;
  direct.SetFromIk(PlanarPose{}, lateral, true, 0.0, 0.2);
  EXPECT_FALSE(direct.has_second_leg());

  BaseGoal via;
  via.SetFromIk(PlanarPose{}, lateral, true, 20.0, 0.2);
  ASSERT_TRUE(via.has_second_leg());
  // The first leg ends 20 cm behind the end pose, on its heading.
  EXPECT_NEAR(via.goal_xy_cm().x(), -20.0, 1e-9);
  EXPECT_NEAR(via.goal_xy_cm().y(), 5.0, 1e-9);
  Unicycle base;
  std::vector<BaseGoal::Leg> legs;
  ASSERT_TRUE(Drive(&via, &base, c, &legs));
  EXPECT_FALSE(via.has_second_leg());  // the second leg is the goal now
  EXPECT_NEAR(base.pose.x_cm, 0.0, 0.5);
  EXPECT_NEAR(base.pose.y_cm, 5.0, 0.5);
  EXPECT_NEAR(base.pose.yaw_rad, 0.0, 2.0 * c.yaw_tolerance_rad);

  // Not allowed to reverse: the IK's move as it is.
  BaseGoal as_is;
  as_is.SetFromIk(PlanarPose{}, BaseMove{M_PI, 30.0, 0.0}, false, 20.0, 0.2);
  EXPECT_FALSE(as_is.has_second_leg());
  EXPECT_NEAR(std::abs(as_is.path_heading_rad()), M_PI, 1e-9);
}

}  // namespace
}  // namespace vsgrasp
