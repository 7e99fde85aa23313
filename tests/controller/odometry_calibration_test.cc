#include "controller/odometry_calibration.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "common/math/rotation.h"

namespace vsgrasp {
namespace {

// A base whose tracks slip: it truly moves (1 - long_slip) v and turns
// (1 - yaw_slip) w; its driver integrates v and w.
struct SlippingBase {
  double long_slip = 0.0, yaw_slip = 0.0;
  PlanarPose truth, odom;
  std::int64_t utime = 0;
  void Step(double v_cm_s, double w_rad_s, double dt) {
    const double vt = (1 - long_slip) * v_cm_s, wt = (1 - yaw_slip) * w_rad_s;
    truth.x_cm += vt * dt * std::cos(truth.yaw_rad + 0.5 * wt * dt);
    truth.y_cm += vt * dt * std::sin(truth.yaw_rad + 0.5 * wt * dt);
    truth.yaw_rad = WrapAngle(truth.yaw_rad + wt * dt);
    odom.x_cm += v_cm_s * dt * std::cos(odom.yaw_rad + 0.5 * w_rad_s * dt);
    odom.y_cm += v_cm_s * dt * std::sin(odom.yaw_rad + 0.5 * w_rad_s * dt);
    odom.yaw_rad = WrapAngle(odom.yaw_rad + w_rad_s * dt);
    utime += static_cast<std::int64_t>(std::llround(dt * 1e6));
  }
};

TEST(OdometryCorrectorTest, UncalibratedItIsTheDriversPoseExactly) {
  SlippingBase base;
  base.yaw_slip = 0.05;
  OdometryCorrector c;
  c.Update(base.odom, base.utime);
  for (int i = 0; i < 500; ++i) {
    base.Step(10.0, 0.3, 0.02);
    c.Update(base.odom, base.utime);
    ASSERT_EQ(c.corrected().x_cm, base.odom.x_cm);
    ASSERT_EQ(c.corrected().y_cm, base.odom.y_cm);
    ASSERT_EQ(c.corrected().yaw_rad, base.odom.yaw_rad);
  }
  // Ten seconds at 0.3 rad/s: the raw yaw, unwrapped, went past pi.
  EXPECT_NEAR(c.raw_unwrapped_yaw(), 3.0, 1e-9);
  EXPECT_EQ(c.yaw_scale(), 1.0);
}

TEST(OdometryCorrectorTest, WithTheTrueScalesItFollowsTheTruePose) {
  SlippingBase base;
  base.yaw_slip = 0.08;
  base.long_slip = 0.03;
  OdometryCorrector c;
  c.Reset(base.odom, base.utime);
  // An in-place turn of ~1.2 rad, then the scales are set on it (as the
  // survey does), then a drive with turns: 2.5 m and 300 degrees in all.
  for (int i = 0; i < 60; ++i) {
    base.Step(0.0, 1.0, 0.02);
    c.Update(base.odom, base.utime);
  }
  c.SetYawScale(1.0 - base.yaw_slip, 0.0, 0.0);
  c.set_longitudinal_scale(1.0 - base.long_slip);
  EXPECT_NEAR(c.corrected().yaw_rad, base.truth.yaw_rad, 1e-9);
  for (int i = 0; i < 1000; ++i) {
    const double w = i < 300 ? 0.6 : (i < 600 ? -0.4 : 0.9);
    base.Step(12.5, w, 0.02);
    c.Update(base.odom, base.utime);
  }
  EXPECT_NEAR(c.corrected().x_cm, base.truth.x_cm, 0.05);
  EXPECT_NEAR(c.corrected().y_cm, base.truth.y_cm, 0.05);
  EXPECT_NEAR(WrapAngle(c.corrected().yaw_rad - base.truth.yaw_rad), 0.0, 1e-6);
  // The driver's own pose is far off by then: what the correction is for.
  EXPECT_GT(std::hypot(base.odom.x_cm - base.truth.x_cm, base.odom.y_cm - base.truth.y_cm), 20.0);
}

TEST(OdometryCorrectorTest, RawYawAtAnInstantInterpolatesAndUnwraps) {
  OdometryCorrector c;
  c.Reset({0, 0, 3.0}, 1000);
  c.Update({0, 0, -3.0}, 2000);  // +0.283 rad across the wrap
  const double step = 2 * M_PI - 6.0;
  EXPECT_NEAR(c.raw_unwrapped_yaw(), 3.0 + step, 1e-12);
  EXPECT_NEAR(c.RawUnwrappedYawAt(1500), 3.0 + 0.5 * step, 1e-12);
  EXPECT_NEAR(c.RawUnwrappedYawAt(500), 3.0, 1e-12);          // before: the oldest
  EXPECT_NEAR(c.RawUnwrappedYawAt(9000), 3.0 + step, 1e-12);  // after: the newest
  // With an extrapolation horizon the yaw goes on at the last rate, as far as it.
  c.set_max_extrapolation_s(0.003);
  EXPECT_NEAR(c.RawUnwrappedYawAt(2500), 3.0 + 1.5 * step, 1e-12);
  EXPECT_NEAR(c.RawUnwrappedYawAt(9000), 3.0 + 4.0 * step, 1e-12);  // 3 ms ahead at most
  EXPECT_NEAR(c.RawUnwrappedYawAt(1500), 3.0 + 0.5 * step, 1e-12);  // inside: as before
  c.set_max_extrapolation_s(std::nan(""));                          // refused: held
  EXPECT_NEAR(c.RawUnwrappedYawAt(9000), 3.0 + step, 1e-12);
  // Stale or non-finite statuses are ignored.
  c.Update({0, 0, 1.0}, 2000);
  c.Update({0, 0, std::nan("")}, 3000);
  EXPECT_NEAR(c.raw_unwrapped_yaw(), 3.0 + step, 1e-12);
  // A bad scale is refused.
  c.SetYawScale(std::nan(""), 0, 0);
  c.SetYawScale(-1.0, 0, 0);
  EXPECT_EQ(c.yaw_scale(), 1.0);
}

// A camera turning in place among rings at fixed world bearings: a ring at
// bearing b (and row y) is seen at column cx + fx tan(true_yaw - b)... with
// image x to the base's right, i.e. x = cx - fx tan(b - true_yaw).
struct RingWorld {
  struct Ring {
    double bearing, y_px, m00;
  };
  std::vector<Ring> rings;
  double cx = 320, fx = 600;
  // The rings in view; returns their number.
  int Frame(double true_yaw, std::array<SurveyRing, TurnSurvey::kMaxRings>* out) const {
    int n = 0;
    for (const Ring& r : rings) {
      const double rel = WrapAngle(r.bearing - true_yaw);
      if (std::abs(rel) > 0.45 || n == TurnSurvey::kMaxRings) continue;  // out of view
      (*out)[n++] = SurveyRing{cx - fx * std::tan(rel), r.y_px, r.m00};
    }
    return n;
  }
};

double Survey(const RingWorld& world, double k_true, double w_odom, int* frames_used,
              TurnSurvey* survey) {
  survey->Start(0.0);
  double raw = 0.0;
  for (int f = 0; f < 2000; ++f) {
    raw += w_odom / 30.0;
    std::array<SurveyRing, TurnSurvey::kMaxRings> rings{};
    const int n = world.Frame(k_true * raw, &rings);
    if (survey->AddFrame(raw, rings.data(), n)) {
      *frames_used = f;
      return survey->k_yaw();
    }
  }
  *frames_used = -1;
  return survey->k_yaw();
}

TEST(TurnSurveyTest, MeasuresTheYawScaleFromARingComingRound) {
  const RingWorld world{{{0.3, 200, 400}, {2.0, 240, 900}, {-2.5, 260, 300}}};
  for (double k : {1.0, 0.95, 0.9, 0.78}) {
    for (double w : {0.5, -0.5}) {
      TurnSurvey survey(TurnSurveyOptions{}, world.cx, world.fx);
      int frames = 0;
      const double k_hat = Survey(world, k, w, &frames, &survey);
      ASSERT_TRUE(survey.done()) << k << " " << w;
      EXPECT_NEAR(k_hat, k, 2e-4) << w;
      // Done about one revolution after the first crossing.
      EXPECT_LT(frames * std::abs(w) / 30.0, 2 * M_PI / k + 2 * M_PI);
    }
  }
}

// The detector misses the only ring in the frame where it crosses the centre
// column, both times round (a small, far ring, 14 px at 1.9 m, can drop out
// for a frame): the ring is tracked across the gap.
TEST(TurnSurveyTest, ARingMissedInTheFrameOfItsCrossingStillCounts) {
  const RingWorld world{{{0.3, 200, 70}}};
  const double k = 0.938, w = 0.5;
  for (const bool drop : {false, true}) {
    TurnSurvey survey(TurnSurveyOptions{}, world.cx, world.fx);
    survey.Start(0.0);
    double raw = 0.0, prev_x = 1e9;
    bool done = false;
    int dropped = 0;
    for (int f = 0; f < 2000 && !done; ++f) {
      raw += w / 30.0;
      std::array<SurveyRing, TurnSurvey::kMaxRings> rings{};
      int n = world.Frame(k * raw, &rings);
      // Drop the first frame past the column (the crossing's).
      const double x = n > 0 ? rings[0].x_px : 1e9;
      if (drop && n > 0 && prev_x < world.cx && x >= world.cx) {
        n = 0;
        ++dropped;
      }
      prev_x = x;
      done = survey.AddFrame(raw, rings.data(), n);
    }
    SCOPED_TRACE(drop ? "dropped at the column" : "every frame");
    ASSERT_TRUE(done);
    EXPECT_NEAR(survey.k_yaw(), k, 2e-3);
    if (drop) {
      EXPECT_EQ(dropped, 2);
    }
  }
}

TEST(TurnSurveyTest, TwoLookAlikeRingsSideBySideAreResolvedByTheCommonPeriod) {
  // Two 36 mm marks side by side: same row, same size, 8 degrees apart. Each
  // second crossing alone matches both first ones; the period both agree on
  // is the true one.
  const RingWorld world{{{0.20, 230, 500}, {0.34, 231, 510}}};
  TurnSurvey survey(TurnSurveyOptions{}, world.cx, world.fx);
  int frames = 0;
  const double k_hat = Survey(world, 0.93, 0.5, &frames, &survey);
  ASSERT_TRUE(survey.done());
  EXPECT_NEAR(k_hat, 0.93, 2e-4);
}

TEST(TurnSurveyTest, NoRingMeansNoMeasurementAndTheSurveySaysSo) {
  const RingWorld world{};  // nothing to see
  TurnSurvey survey(TurnSurveyOptions{}, world.cx, world.fx);
  int frames = 0;
  Survey(world, 0.9, 0.5, &frames, &survey);
  EXPECT_FALSE(survey.done());
  EXPECT_EQ(survey.k_yaw(), 1.0);
  EXPECT_TRUE(survey.exhausted(2 * M_PI / TurnSurveyOptions{}.min_k + 0.01));
  EXPECT_FALSE(survey.exhausted(6.0));
}

TEST(TurnSurveyTest, ARingSeenOnlyOnceOrANonFiniteYawMeasuresNothing) {
  TurnSurvey survey(TurnSurveyOptions{}, 320, 600);
  survey.Start(0.0);
  const SurveyRing a{300, 200, 400}, b{310, 200, 400}, c{321, 200, 400};
  EXPECT_FALSE(survey.AddFrame(0.0, &a, 1));
  EXPECT_FALSE(survey.AddFrame(std::nan(""), &b, 1));
  EXPECT_FALSE(survey.AddFrame(1.0 / 60.0, &b, 1));
  EXPECT_FALSE(survey.AddFrame(2.0 / 60.0, &c, 1));  // crosses cx once
  EXPECT_EQ(survey.num_crossings(), 1);
  EXPECT_FALSE(survey.done());
  // A ring moving against the turn (another object carried past) is no crossing.
  const SurveyRing d{330, 300, 400}, e{310, 300, 400};
  EXPECT_FALSE(survey.AddFrame(3.0 / 60.0, &d, 1));
  EXPECT_FALSE(survey.AddFrame(4.0 / 60.0, &e, 1));
  EXPECT_EQ(survey.num_crossings(), 1);
}

}  // namespace
}  // namespace vsgrasp
