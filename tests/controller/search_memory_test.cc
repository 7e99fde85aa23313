// SearchMemory: the rings SEARCH remembers, and the survey turn's sightings
// placed with the yaw scale the survey measured.

#include "controller/search_memory.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vsgrasp {
namespace {

Eigen::Vector2d Rot(double yaw, const Eigen::Vector2d& v) {
  return {std::cos(yaw) * v.x() - std::sin(yaw) * v.y(),
          std::sin(yaw) * v.x() + std::cos(yaw) * v.y()};
}

TEST(RayMissTest, PerpendicularDistanceAheadAndHugeBehind) {
  const Eigen::Vector3d o(0, 0, 0), dir(1, 0, 0);
  EXPECT_NEAR(RayMissCm(o, dir, {100, 7, 0}), 7.0, 1e-12);
  EXPECT_GT(RayMissCm(o, dir, {-100, 0, 0}), 1e299);
}

TEST(RaySegmentMissTest, ClosestApproachAndWhereOnTheSegment) {
  const Eigen::Vector3d o(0, 0, 0), dir(1, 0, 0);
  double s = -1.0;
  // Crossing it: 0, at the crossing's parameter.
  EXPECT_NEAR(RaySegmentMissCm(o, dir, {50, -10, 0}, {50, 30, 0}, &s), 0.0, 1e-12);
  EXPECT_NEAR(s, 0.25, 1e-12);
  // Skew: the vertical offset.
  EXPECT_NEAR(RaySegmentMissCm(o, dir, {50, -10, 4}, {50, 30, 4}, &s), 4.0, 1e-12);
  // Parallel: the offset; beyond the segment's end: to the end point.
  EXPECT_NEAR(RaySegmentMissCm(o, dir, {10, 3, 0}, {90, 3, 0}), 3.0, 1e-12);
  EXPECT_NEAR(RaySegmentMissCm(o, dir, {50, 10, 0}, {50, 20, 0}, &s), 10.0, 1e-12);
  EXPECT_NEAR(s, 0.0, 1e-12);
  // Behind the origin: to the origin.
  EXPECT_NEAR(RaySegmentMissCm(o, dir, {-50, -3, 4}, {-50, 3, 4}), std::hypot(50.0, 4.0), 1e-9);
  // A degenerate segment is the point.
  EXPECT_NEAR(RaySegmentMissCm(o, dir, {70, 5, 0}, {70, 5, 0}), 5.0, 1e-12);
}

// The ring of a book on a shelf (60 cm high), approached until blocked 35 cm
// short of it, where the camera (44 cm high) looked up at it; its depth, from an assumed diameter
// (80 mm, the book's is smaller) and an oblique view, came out about twice the true one. From the
// vantage point 1.45 m back the ring's ray rises less: it passes 13 cm below the point estimate, so
// the point test took the ring for a new one. The segment of the first view's ray (depth +-50 %:
// its near end at the ring) is met.
TEST(SearchMemoryTest, ARejectedRingIsRecognisedFromAfarDespiteItsDepthError) {
  const Eigen::Vector3d ring(240, 0, 60);
  const Eigen::Vector3d close_cam(205, 0, 44), vantage(60, 0, 44);
  const Eigen::Vector3d estimate = close_cam + 2.0 * (ring - close_cam);
  const Eigen::Vector3d from_vantage = (ring - vantage).normalized();
  SearchMemory point, segment;
  point.Reject(estimate, 10.0);
  segment.Reject(estimate, 10.0, close_cam, kUndecodedDepthTolerance);
  EXPECT_GT(RayMissCm(vantage, from_vantage, estimate), 12.0);
  EXPECT_FALSE(point.IsRejected(vantage, from_vantage, 10.0));
  EXPECT_TRUE(segment.IsRejected(vantage, from_vantage, 10.0));
  // A ring 8 cm beside it, seen from where the first was: its ray passes the
  // segment's near end ~7 cm off, inside a fixed 10 cm but not inside the
  // cone about the first view (5 cm there, half the range).
  const Eigen::Vector3d beside(240, 8, 60);
  EXPECT_FALSE(segment.IsRejected(close_cam, (beside - close_cam).normalized(), 10.0));
  EXPECT_TRUE(segment.IsRejected(close_cam, (ring - close_cam).normalized(), 10.0));
}

TEST(SearchMemoryTest, TheSameRingSeenAgainIsOneCandidateWithItsLargestArea) {
  SearchMemory m;
  m.Remember({150, 0, 40}, {0, 0}, 300, false);
  // From 30 cm closer, its assumed-diameter depth off by 20 cm: the same ring.
  m.Remember({170, 5, 40}, {30, 0}, 500, false);
  ASSERT_EQ(m.num_candidates(), 1);
  EXPECT_EQ(m.candidate(0).m00_px, 500);
  EXPECT_NEAR(m.candidate(0).odom_p_cm.x(), 170, 1e-12);  // the newest sighting
  // 60 cm to the side is another ring.
  m.Remember({150, 60, 40}, {0, 0}, 200, false);
  EXPECT_EQ(m.num_candidates(), 2);
}

TEST(SearchMemoryTest, BestIsFaceOnBeforeObliqueThenLargestAndSkipsTried) {
  SearchMemory m;
  m.Remember({150, 0, 40}, {0, 0}, 900, true);  // largest, but oblique
  m.Remember({150, 100, 40}, {0, 0}, 300, false);
  m.Remember({150, -100, 40}, {0, 0}, 500, false);
  EXPECT_EQ(m.Best(), 2);
  m.MarkTried(2);
  EXPECT_EQ(m.Best(), 1);
  m.MarkTried(1);
  EXPECT_EQ(m.Best(), 0);
  m.MarkTried(0);
  EXPECT_EQ(m.Best(), -1);
}

TEST(SearchMemoryTest, ARejectedMarkDropsTheCandidatesOnItsRay) {
  SearchMemory m;
  m.Remember({150, 0, 40}, {0, 0}, 300, false);
  m.Remember({150, 80, 40}, {0, 0}, 300, false);
  // Decoded from closer by: 20 cm nearer than the candidate's guess, on its ray.
  m.Reject({130, 3, 45}, 10.0);
  ASSERT_EQ(m.num_candidates(), 1);
  EXPECT_NEAR(m.candidate(0).odom_p_cm.y(), 80, 1e-12);
  EXPECT_TRUE(m.IsRejected({0, 0, 40}, Eigen::Vector3d(1, 0, 0), 10.0));
  EXPECT_FALSE(m.IsRejected({0, 0, 40}, Eigen::Vector3d(0, 1, 0), 10.0));
}

TEST(SearchMemoryTest, TheRejectedListKeepsTheNewestWhenFull) {
  SearchMemory m;
  for (int i = 0; i < SearchMemory::kMaxRejected + 1; ++i) m.Reject({100, 100.0 * i, 0}, 10.0);
  EXPECT_EQ(m.num_rejected(), SearchMemory::kMaxRejected);
  // The first one (100, 0) was overwritten; the last (100, 800) is there.
  EXPECT_FALSE(m.IsRejected({0, 0, 0}, Eigen::Vector3d(1, 0, 0), 10.0));
  EXPECT_TRUE(m.IsRejected({0, 800, 0}, Eigen::Vector3d(1, 0, 0), 10.0));
}

// A turn in place with tracks that lose 8 % of the turn: the odometry says
// 2 pi / 0.92 for a true revolution. Sightings stored at the raw yaw land in
// the right place once FinishSurvey applies k_yaw = 0.92, and the two passes
// over one ring become one candidate.
TEST(SearchMemoryTest, SurveySightingsArePlacedWithTheMeasuredYawScale) {
  const double k = 0.92, start_raw = 0.3, anchor = -0.2;
  const Eigen::Vector2d base(50, -20);
  const Eigen::Vector2d base_p_cam(30, 0);
  // A ring truly at odometry (250, 80), i.e. at true bearing b from the base.
  const Eigen::Vector2d ring(250, 80);
  const double true_bearing = std::atan2(ring.y() - base.y(), ring.x() - base.x());
  const double range = (ring - base).norm();
  SearchMemory m;
  m.StartSurvey();
  for (int pass = 0; pass < 2; ++pass) {
    for (double off : {-0.2, 0.0, 0.2}) {  // the ring left, centred, right in view
      const double true_yaw = true_bearing + off + 2.0 * M_PI * pass;
      const double raw = start_raw + (true_yaw - anchor) / k;
      const Eigen::Vector2d in_base =
          Rot(-(true_yaw),
              Eigen::Vector2d(range * std::cos(true_bearing), range * std::sin(true_bearing)));
      m.AddSurveySighting(SurveySightingKind::kUndecoded, raw,
                          Eigen::Vector3d(in_base.x(), in_base.y(), 40.0), base_p_cam,
                          400 + 10 * pass, false, off);
    }
  }
  // One per pass: the passes land (1 - k) 2 pi apart in the raw frame.
  EXPECT_EQ(m.num_survey_sightings(), 2);
  Eigen::Vector3d target;
  EXPECT_FALSE(m.FinishSurvey(k, start_raw, anchor, base, 10.0, &target));
  ASSERT_EQ(m.num_candidates(), 1);
  EXPECT_LT((m.candidate(0).odom_p_cm.head<2>() - ring).norm(), 1e-9);
  EXPECT_EQ(m.candidate(0).m00_px, 410);
  EXPECT_EQ(m.num_survey_sightings(), 0);

  // With the yaw scale left at 1 the ring would be placed (1 - k) x its raw
  // turn off: tens of cm at 2 m.
  SearchMemory wrong;
  wrong.StartSurvey();
  const double true_yaw = true_bearing + 2.0 * M_PI;
  const double raw = start_raw + (true_yaw - anchor) / k;
  const Eigen::Vector2d in_base = Rot(
      -true_yaw, Eigen::Vector2d(range * std::cos(true_bearing), range * std::sin(true_bearing)));
  wrong.AddSurveySighting(SurveySightingKind::kUndecoded, raw,
                          Eigen::Vector3d(in_base.x(), in_base.y(), 40.0), base_p_cam, 400, false,
                          0);
  wrong.FinishSurvey(1.0, start_raw, anchor, base, 10.0, &target);
  ASSERT_EQ(wrong.num_candidates(), 1);
  EXPECT_GT((wrong.candidate(0).odom_p_cm.head<2>() - ring).norm(), 30.0);
}

TEST(SearchMemoryTest, SurveyFilesOtherMarksAsRejectedAndTheTargetAsItsPosition) {
  SearchMemory m;
  m.StartSurvey();
  // Yaw 0 throughout (k irrelevant): base frame = odometry frame shifted by base.
  m.AddSurveySighting(SurveySightingKind::kUndecoded, 0.0, {200, 0, 40}, {30, 0}, 300, false, 0.1);
  m.AddSurveySighting(SurveySightingKind::kOther, 0.0, {170, 2, 40}, {30, 0}, 900, false, 0.0);
  m.AddSurveySighting(SurveySightingKind::kTarget, 0.0, {100, 90, 20}, {30, 0}, 700, false, 0.3);
  m.AddSurveySighting(SurveySightingKind::kTarget, 0.0, {101, 89, 20}, {30, 0}, 710, false, 0.05);
  m.AddSurveySighting(SurveySightingKind::kUndecoded, 0.0, {150, -120, 40}, {30, 0}, 200, true,
                      0.0);
  Eigen::Vector3d target;
  ASSERT_TRUE(m.FinishSurvey(1.0, 0.0, 0.0, {10, 0}, 10.0, &target));
  EXPECT_NEAR(target.x(), 111, 1e-9);  // the more central of the two sightings
  EXPECT_NEAR(target.y(), 89, 1e-9);
  EXPECT_EQ(m.num_rejected(), 1);
  // The undecoded ring on the other mark's ray is that mark: only the
  // oblique one is left.
  ASSERT_EQ(m.num_candidates(), 1);
  EXPECT_TRUE(m.candidate(0).oblique);
}

TEST(SearchMemoryTest, StartSurveyForgetsAnInterruptedSurvey) {
  SearchMemory m;
  m.StartSurvey();
  m.AddSurveySighting(SurveySightingKind::kUndecoded, 0.0, {200, 0, 40}, {30, 0}, 300, false, 0);
  EXPECT_EQ(m.num_survey_sightings(), 1);
  m.StartSurvey();
  EXPECT_EQ(m.num_survey_sightings(), 0);
  m.Reset();
  EXPECT_EQ(m.num_candidates(), 0);
  EXPECT_EQ(m.num_rejected(), 0);
}

}  // namespace
}  // namespace vsgrasp
