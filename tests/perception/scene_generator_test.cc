#include "tests/perception/scene_generator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/mark/payload.h"

namespace vsgrasp::test {
namespace {

TEST(SceneGeneratorTest, IsDeterministic) {
  const SceneOptions options;
  const Scene a = GenerateScene(options, 42), b = GenerateScene(options, 42);
  ASSERT_EQ(a.image.size(), cv::Size(640, 480));
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  ASSERT_EQ(a.marks.size(), b.marks.size());
  const Scene c = GenerateScene(options, 43);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0.0);
}

// The ground truth agrees with the picture: with all camera effects off, the
// pixel at the projected centre of each fully visible mark is inside the code's
// white/black area (not blue), pixels on the ring's mid-line are blue, and the
// centre is the projection of the plane origin.
TEST(SceneGeneratorTest, GroundTruthMatchesThePixels) {
  SceneOptions o;
  o.min_gain = o.max_gain = 1.0;
  o.max_blur_sigma_px = 0;
  o.max_noise_sigma = 0;
  o.jpeg_probability = 0;
  o.occlusion_probability = 0;
  o.border_cut_probability = 0;
  o.min_diameter_px = 80;
  int checked = 0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Scene s = GenerateScene(o, seed);
    for (const SceneMark& m : s.marks) {
      EXPECT_TRUE(DecodePayload(m.payload_text).ok);
      EXPECT_FALSE(m.border_cut);
      EXPECT_GE(m.apparent_diameter_px, 0.8 * o.min_diameter_px);
      EXPECT_LE(m.apparent_diameter_px, 1.25 * o.max_diameter_px);
      EXPECT_NEAR(m.visible_fraction, 1.0, 0.03);
      const Eigen::Vector3d c = m.image_H_plane * Eigen::Vector3d(0, 0, 1);
      EXPECT_NEAR(m.center_px.x, c.x() / c.z(), 1e-9);
      // Points on the ring's mid circle (radius 0.45 D) are the ring's blue.
      int blue = 0;
      for (int i = 0; i < 36; ++i) {
        const double a = i * M_PI / 18;
        const Eigen::Vector3d p =
            m.image_H_plane * Eigen::Vector3d(0.45 * m.diameter_mm * std::cos(a),
                                              0.45 * m.diameter_mm * std::sin(a), 1);
        const cv::Vec3b px =
            s.image.at<cv::Vec3b>(int(std::lround(p.y() / p.z())), int(std::lround(p.x() / p.z())));
        if (px[0] > 150 && px[1] < 100 && px[2] < 60) ++blue;
      }
      EXPECT_GE(blue, 34);
      // Radius 0.38 D lies between the code's corners (0.354 D) and the ring: white.
      int white = 0;
      for (int i = 0; i < 36; ++i) {
        const double a = i * M_PI / 18;
        const Eigen::Vector3d p =
            m.image_H_plane * Eigen::Vector3d(0.38 * m.diameter_mm * std::cos(a),
                                              0.38 * m.diameter_mm * std::sin(a), 1);
        const cv::Vec3b px =
            s.image.at<cv::Vec3b>(int(std::lround(p.y() / p.z())), int(std::lround(p.x() / p.z())));
        if (px[0] > 200 && px[1] > 200 && px[2] > 200) ++white;
      }
      EXPECT_GE(white, 32);
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

TEST(SceneGeneratorTest, CoversTheRequestedRanges) {
  SceneOptions o;
  o.border_cut_probability = 0.2;
  double min_d = 1e9, max_d = 0, max_tilt = 0, max_occ = 0;
  int cut = 0, occluded = 0, marks = 0, distractors = 0, jpeg = 0;
  for (std::uint64_t seed = 0; seed < 100; ++seed) {
    const Scene s = GenerateScene(o, seed);
    distractors += s.distractors;
    jpeg += s.jpeg_quality > 0;
    EXPECT_GE(s.gain, 0.5);
    EXPECT_LE(s.gain, 1.5);
    for (const SceneMark& m : s.marks) {
      ++marks;
      min_d = std::min(min_d, m.apparent_diameter_px);
      max_d = std::max(max_d, m.apparent_diameter_px);
      max_tilt = std::max(max_tilt, m.tilt_rad);
      max_occ = std::max(max_occ, m.occluded_fraction);
      cut += m.border_cut;
      occluded += m.occluded_fraction > 0.01;
      EXPECT_LE(m.occluded_fraction, 0.25 + 1e-9);
    }
  }
  EXPECT_GE(marks, 150);
  EXPECT_LT(min_d, 50);
  EXPECT_GT(max_d, 300);
  EXPECT_GT(max_tilt, 55 * M_PI / 180);
  EXPECT_GT(max_occ, 0.15);
  EXPECT_GT(cut, 10);
  EXPECT_GT(occluded, 20);
  EXPECT_GT(distractors, 150);
  EXPECT_GT(jpeg, 50);
}

}  // namespace
}  // namespace vsgrasp::test
