#include "perception/mark_detector.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/mark/mark.h"
#include "common/math/rotation.h"
#include "tests/perception/scene_generator.h"

namespace vsgrasp {
namespace {

int Match(const test::SceneMark& m, const std::vector<MarkDetection>& found) {
  int best = -1;
  double best_d = std::max(3.0, 0.15 * m.apparent_diameter_px);
  for (size_t i = 0; i < found.size(); ++i) {
    const double d = std::hypot(found[i].ring.center_px.x - m.center_px.x,
                                found[i].ring.center_px.y - m.center_px.y);
    if (d < best_d) {
      best_d = d;
      best = int(i);
    }
  }
  return best;
}

TEST(MarkDetector, FullOutputOnGeneratedScenes) {
  MarkDetectorConfig config;
  config.cache_codes = false;
  MarkDetector detector(config);
  std::vector<MarkDetection> found;
  int decoded = 0, large = 0, occluded = 0, occluded_flagged = 0, clear = 0, clear_flagged = 0;
  int cut = 0, cut_flagged = 0;
  for (int seed = 0; seed < 80; ++seed) {
    const test::Scene s = test::GenerateScene(test::SceneOptions(), 11000 + seed);
    ASSERT_EQ(detector.Detect(s.image, &found), MarkDetectStatus::kOk);
    for (size_t i = 1; i < found.size(); ++i) EXPECT_GE(found[i - 1].ring.m00, found[i].ring.m00);
    for (const MarkDetection& d : found) {
      // Normalized centre through K.
      const cv::Matx33d& K = config.ring.K;
      EXPECT_NEAR(d.ring.center_normalized.x, (d.ring.center_px.x - K(0, 2)) / K(0, 0), 1e-9);
      EXPECT_NEAR(d.ring.center_normalized.y, (d.ring.center_px.y - K(1, 2)) / K(1, 1), 1e-9);
      if (d.payload_raw) {
        EXPECT_TRUE(d.payload.ok) << *d.payload_raw << ": " << d.payload.error;
        EXPECT_EQ(d.flags & kMarkFlagCodeFailed, 0);
      } else {
        EXPECT_FALSE(d.payload.ok);
        EXPECT_TRUE(d.points.empty());
      }
      EXPECT_FALSE(d.code_from_cache);
    }
    for (const test::SceneMark& m : s.marks) {
      const int k = Match(m, found);
      if (k < 0) continue;
      const MarkDetection& d = found[k];
      if (m.border_cut) {
        ++cut;
        cut_flagged += (d.flags & kMarkFlagBorderCut) != 0;
        continue;
      }
      if (m.occluded_fraction > 0.1) {
        ++occluded;
        occluded_flagged += (d.flags & kMarkFlagOccluded) != 0;
      } else if (m.occluded_fraction == 0) {
        ++clear;
        clear_flagged += (d.flags & kMarkFlagOccluded) != 0;
      }
      if (m.apparent_diameter_px >= 125 && m.occluded_fraction == 0) {
        ++large;
        if (d.payload_raw && *d.payload_raw == m.payload_text) {
          ++decoded;
          EXPECT_EQ(d.code_type, CodeType::kQr);
          EXPECT_TRUE(d.located);
          EXPECT_GE(d.points.size(), 7u);
        }
      }
    }
  }
  ASSERT_GT(large, 30);
  EXPECT_GE(decoded, large * 95 / 100) << decoded << "/" << large;
  ASSERT_GT(occluded, 5);
  EXPECT_GE(occluded_flagged, occluded * 7 / 10) << occluded_flagged << "/" << occluded;
  EXPECT_LE(clear_flagged, clear / 20 + 1) << clear_flagged << "/" << clear;
  if (cut > 0) {
    EXPECT_EQ(cut_flagged, cut);
  }
}

// A mark whose payload carries D: the points get millimetres.
TEST(MarkDetector, LongFormPayloadGivesMillimetres) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf;v1;D080";
  const double ppm = 4;
  const cv::Mat texture = RenderMark(spec, ppm, 2);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(60, 140, 90));
  texture.copyTo(image(cv::Rect(100, 80, texture.cols, texture.rows)));
  MarkDetector detector;
  std::vector<MarkDetection> found;
  ASSERT_EQ(detector.Detect(image, &found), MarkDetectStatus::kOk);
  ASSERT_EQ(found.size(), 1u);
  ASSERT_TRUE(found[0].payload.ok);
  ASSERT_EQ(found[0].payload.payload.diameter_mm, 80);
  ASSERT_FALSE(found[0].points.empty());
  const cv::Matx33d H = MarkPlaneToRenderPixels(spec, ppm);
  for (const MarkPoint& p : found[0].points) {
    EXPECT_NEAR(p.mark_mm.x, 80 * p.mark_d.x, 1e-12);
    EXPECT_NEAR(p.mark_mm.y, 80 * p.mark_d.y, 1e-12);
    // Fronto-parallel render: pixel = H * mm, offset by the paste position.
    const cv::Vec3d t = H * cv::Vec3d(p.mark_mm.x, p.mark_mm.y, 1);
    EXPECT_NEAR(p.px.x, t[0] / t[2] + 100, 0.1) << p.id;
    EXPECT_NEAR(p.px.y, t[1] / t[2] + 80, 0.1) << p.id;
  }
}

TEST(MarkDetector, CacheSkipsDecodingOfATrackedMark) {
  const test::Scene s = test::GenerateScene(test::SceneOptions(), 11003);
  MarkDetector detector;
  std::vector<MarkDetection> first, second;
  ASSERT_EQ(detector.Detect(s.image, &first), MarkDetectStatus::kOk);
  ASSERT_EQ(detector.Detect(s.image, &second), MarkDetectStatus::kOk);
  ASSERT_EQ(first.size(), second.size());
  int cached = 0;
  for (size_t i = 0; i < first.size(); ++i) {
    EXPECT_FALSE(first[i].code_from_cache);
    EXPECT_EQ(first[i].payload_raw, second[i].payload_raw);
    if (first[i].located) {
      EXPECT_TRUE(second[i].code_from_cache);
      cached += second[i].code_from_cache;
      ASSERT_EQ(first[i].points.size(), second[i].points.size());
    }
  }
  EXPECT_GT(cached, 0);
  // After a reset, the next frame decodes again.
  detector.ResetCache();
  ASSERT_EQ(detector.Detect(s.image, &second), MarkDetectStatus::kOk);
  for (const MarkDetection& d : second) EXPECT_FALSE(d.code_from_cache);
}

TEST(MarkDetector, BadImagesGiveAStatus) {
  MarkDetector detector;
  std::vector<MarkDetection> found(3);
  EXPECT_EQ(detector.Detect(cv::Mat(), &found), MarkDetectStatus::kBadImage);
  EXPECT_TRUE(found.empty());
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), &found),
            MarkDetectStatus::kBadImage);
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_16UC3, cv::Scalar(0)), &found),
            MarkDetectStatus::kBadImage);
  EXPECT_EQ(detector.Detect(cv::Mat(1, 1, CV_8UC3, cv::Scalar(200, 60, 20)), &found),
            MarkDetectStatus::kOk);
  EXPECT_TRUE(found.empty());
  cv::Mat noise(480, 640, CV_8UC3);
  cv::randu(noise, 0, 255);
  EXPECT_EQ(detector.Detect(noise, &found), MarkDetectStatus::kOk);
}

}  // namespace
}  // namespace vsgrasp
