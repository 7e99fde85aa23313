// Breadcrumbs: the base's path, and the way back along it.

#include "controller/breadcrumbs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace vsgrasp {
namespace {

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// Distance from p to the polyline from, route[0], ..., route[n-1].
double PolylineDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& from,
                        const std::vector<Eigen::Vector2d>& route) {
  double d = 1e300;
  Eigen::Vector2d a = from;
  for (const Eigen::Vector2d& b : route) {
    d = std::min(d, SegmentDistance(p, a, b));
    a = b;
  }
  return d;
}

std::vector<Eigen::Vector2d> Retrace(const Breadcrumbs& b, const Eigen::Vector2d& from,
                                     double tol = 8.0, int max_points = 16) {
  std::vector<Eigen::Vector2d> out(max_points);
  out.resize(b.PlanRetrace(from, tol, out.data(), max_points));
  return out;
}

TEST(BreadcrumbsTest, ACrumbEverySpacing) {
  Breadcrumbs b;
  b.Reset({0, 0});
  for (int i = 1; i <= 100; ++i) b.Add({i * 1.0, 0});  // 1 m in 1 cm steps
  EXPECT_EQ(b.size(), 11);
  EXPECT_NEAR(b.crumb(10).x(), 100.0, 1e-12);
}

TEST(BreadcrumbsTest, AStraightDriveIsOneLegBack) {
  Breadcrumbs b;
  b.Reset({0, 0});
  for (int i = 1; i <= 150; ++i) b.Add({i * 1.0, 0.02 * i});
  const auto route = Retrace(b, {150, 3});
  ASSERT_EQ(route.size(), 1u);
  EXPECT_NEAR(route[0].norm(), 0.0, 1e-12);  // the start
}

TEST(BreadcrumbsTest, AnLShapedDriveComesBackRoundTheCornerWithinTolerance) {
  Breadcrumbs b;
  b.Reset({0, 0});
  std::vector<Eigen::Vector2d> driven;
  for (int i = 1; i <= 100; ++i) driven.push_back({i * 1.0, 0});
  for (int i = 1; i <= 100; ++i) driven.push_back({100, i * 1.0});
  for (const auto& p : driven) b.Add(p);
  const Eigen::Vector2d from(100, 100);
  const auto route = Retrace(b, from);
  ASSERT_EQ(route.size(), 2u);
  EXPECT_LT((route[0] - Eigen::Vector2d(100, 0)).norm(), 10.0);  // the corner
  EXPECT_NEAR(route[1].norm(), 0.0, 1e-12);
  // Every point driven is within the tolerance of the way back (the cut
  // corner included), so the way back only crosses floor already crossed.
  for (const auto& p : driven)
    EXPECT_LE(PolylineDistance(p, from, route), 8.0 + 1e-9) << p.transpose();
}

TEST(BreadcrumbsTest, ALoopIsCutSoTheWayBackDoesNotGoRoundIt) {
  Breadcrumbs b;
  b.Reset({0, 0});
  for (int i = 1; i <= 100; ++i) b.Add({i * 1.0, 0});
  // A 60 cm square loop, back through (100, 0), then on.
  for (int i = 1; i <= 60; ++i) b.Add({100, i * 1.0});
  for (int i = 1; i <= 60; ++i) b.Add({100 + i * 1.0, 60});
  for (int i = 1; i <= 60; ++i) b.Add({160, 60 - i * 1.0});
  for (int i = 1; i <= 60; ++i) b.Add({160 - i * 1.0, 0});
  for (int i = 1; i <= 50; ++i) b.Add({100, -i * 1.0});
  const auto route = Retrace(b, {100, -50});
  // Back up to (100, 0) and on to the start: nothing at y > 10.
  ASSERT_FALSE(route.empty());
  for (const auto& p : route) EXPECT_LT(p.y(), 10.0) << p.transpose();
  EXPECT_NEAR(route.back().norm(), 0.0, 1e-12);
}

TEST(BreadcrumbsTest, AFullPathKeepsItsStartAndNewestCrumbs) {
  Breadcrumbs b;
  b.Reset({0, 0});
  // A spiral far longer than kMaxCrumbs crumbs, never coming back near itself.
  Eigen::Vector2d last;
  for (int i = 1; i <= 2000; ++i) {
    const double a = 0.01 * i, r = 20.0 + 2.0 * i * 0.1;
    last = Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
    b.Add(last);
  }
  EXPECT_LE(b.size(), Breadcrumbs::kMaxCrumbs);
  EXPECT_NEAR(b.crumb(0).norm(), 0.0, 1e-12);
  EXPECT_LT((b.crumb(b.size() - 1) - last).norm(), 10.0);
}

TEST(BreadcrumbsTest, NothingToRetraceAtTheStartOrWithoutAPath) {
  Breadcrumbs empty;
  EXPECT_TRUE(Retrace(empty, {10, 10}).empty());
  Breadcrumbs b;
  b.Reset({0, 0});
  b.Add({3, 0});
  EXPECT_TRUE(Retrace(b, {3, 0}).empty());
}

TEST(BreadcrumbsTest, OutOfRoomTheLastWaypointIsStillTheStart) {
  Breadcrumbs b;
  b.Reset({0, 0});
  // A zigzag: every crumb a corner.
  for (int i = 1; i <= 20; ++i) b.Add({i * 20.0, (i % 2) * 30.0});
  const auto route = Retrace(b, {400, 0}, 1.0, 4);
  ASSERT_EQ(route.size(), 4u);
  EXPECT_NEAR(route.back().norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace vsgrasp
