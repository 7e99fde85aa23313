#include "perception/ring_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/mark/mark.h"
#include "tests/perception/detector_evaluation.h"
#include "tests/perception/scene_generator.h"

namespace vsgrasp {
namespace {

using test::GenerateScene;
using test::Scene;
using test::SceneOptions;

TEST(RingColourModelTest, DefaultIsGainInvariantAndRejectsGrey) {
  const RingColourModel m = RingColourModel::Default();
  const double t2 = 3.0 * 3.0;
  for (double gain : {0.5, 0.75, 1.0, 1.25, 1.5}) {
    const double b = std::min(255.0, 200 * gain), g = std::min(255.0, 60 * gain),
                 r = std::min(255.0, 20 * gain);
    EXPECT_LT(m.Mahalanobis2(b, g, r), 0.5 * t2) << gain;
  }
  EXPECT_GT(m.Mahalanobis2(128, 128, 128), t2);  // grey
  EXPECT_GT(m.Mahalanobis2(60, 160, 40), t2);    // green
  EXPECT_GT(m.Mahalanobis2(40, 60, 200), t2);    // red
  EXPECT_GT(m.Mahalanobis2(230, 230, 230), t2);  // white paper
}

TEST(RingColourModelTest, FitsALabelledRegion) {
  cv::Mat image(40, 40, CV_8UC3, cv::Scalar(200, 60, 20));
  cv::Mat mask(40, 40, CV_8U, cv::Scalar(0));
  mask(cv::Rect(0, 0, 20, 40)).setTo(255);
  image(cv::Rect(20, 0, 20, 40)).setTo(cv::Scalar(0, 255, 0));  // outside the label
  cv::Mat noise(image.size(), CV_8UC3);
  cv::randu(noise, 0, 6);
  image += noise;
  const RingColourModel fit = RingColourModel::Fit(image, mask, 60, 0.0);
  EXPECT_NEAR(fit.mean[0], 22.5 / 287.5, 0.01);
  EXPECT_NEAR(fit.mean[1], 62.5 / 287.5, 0.01);
  EXPECT_LT(fit.covariance(0, 0), 1e-3);
  EXPECT_THROW(RingColourModel::Fit(image, cv::Mat(40, 40, CV_8U, cv::Scalar(0))),
               std::invalid_argument);
}

// The vectorised pre-test must never change the mask: every one of the 2^24
// colours (a 4096 x 4096 image) is classified exactly as the table's bin centre
// says, for the default model and for a fitted, differently coloured one.
TEST(RingDetectorTest, MaskIsExactlyTheColourTableForEveryColour) {
  cv::Mat all(4096, 4096, CV_8UC3);
  for (int y = 0; y < all.rows; ++y) {
    cv::Vec3b* row = all.ptr<cv::Vec3b>(y);
    for (int x = 0; x < all.cols; ++x) {
      const int c = y * all.cols + x;
      row[x] = cv::Vec3b(uchar(c & 255), uchar((c >> 8) & 255), uchar(c >> 16));
    }
  }
  RingDetectorConfig green;
  green.colour.mean = cv::Vec2d(0.2, 0.6);
  green.colour.covariance = cv::Matx22d(0.004, 0.001, 0.001, 0.002);
  green.max_mahalanobis = 2.5;
  for (RingDetectorConfig config : {RingDetectorConfig(), green}) {
    config.coarse_to_fine_segmentation = false;  // every pixel in the mask
    RingDetector detector(config);
    std::vector<RingDetection> found;
    ASSERT_EQ(detector.Detect(all, &found), RingDetectStatus::kOk);
    const cv::Mat& mask = detector.last_mask();
    const double t2 = config.max_mahalanobis * config.max_mahalanobis;
    std::vector<uchar> bin(1 << 15);
    for (int i = 0; i < (1 << 15); ++i) {
      const double B = (i >> 10) * 8 + 4, G = ((i >> 5) & 31) * 8 + 4, R = (i & 31) * 8 + 4;
      bin[i] = B + G + R >= config.min_intensity_sum && config.colour.Mahalanobis2(B, G, R) <= t2
                   ? 255
                   : 0;
    }
    int mismatches = 0, accepted = 0;
    for (int y = 0; y < all.rows; ++y) {
      const cv::Vec3b* row = all.ptr<cv::Vec3b>(y);
      const uchar* m = mask.ptr<uchar>(y);
      for (int x = 0; x < all.cols; ++x) {
        const cv::Vec3b p = row[x];
        mismatches += m[x] != bin[((p[0] >> 3) << 10) | ((p[1] >> 3) << 5) | (p[2] >> 3)];
        accepted += m[x] != 0;
      }
    }
    EXPECT_EQ(mismatches, 0);
    EXPECT_GT(accepted, 10000);
  }
}

// The run-length components: a blue line whose pixels touch only at corners is
// one 8-connected component (not a ring), two rings of very different sizes are
// both found, and m00 is the ring's pixel count in the mask.
TEST(RingDetectorTest, DiagonallyTouchingBlobsAndTwoRings) {
  MarkSpec spec;
  spec.diameter_mm = 80;
  spec.margin_mm = 2;
  spec.payload_text = "Cu108*08*12gMmf";
  const cv::Mat big = RenderMark(spec, 2.0, 4);    // D = 160 px
  const cv::Mat small = RenderMark(spec, 0.5, 4);  // D = 40 px
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(90, 110, 120));
  big.copyTo(image(cv::Rect(100, 100, big.cols, big.rows)));
  // Blue pixels touching only at corners: one component, a diagonal line.
  for (int k = 0; k < 60; ++k) image.at<cv::Vec3b>(20 + k, 400 + k) = cv::Vec3b(200, 60, 20);
  small.copyTo(image(cv::Rect(400, 300, small.cols, small.rows)));
  RingDetector detector;
  std::vector<RingDetection> found;
  ASSERT_EQ(detector.Detect(image, &found), RingDetectStatus::kOk);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_NEAR(found[0].center_px.x, 100 + (big.cols - 1) / 2.0, 0.3);
  EXPECT_NEAR(found[1].center_px.x, 400 + (small.cols - 1) / 2.0, 0.3);
  // m00 is the component's pixel count: equal to the mask's ring pixels.
  const cv::Mat& mask = detector.last_mask();
  EXPECT_EQ(found[0].m00, cv::countNonZero(mask(cv::Rect(100, 100, big.cols, big.rows))));
}

TEST(RingDetectorTest, BadImagesReturnAStatus) {
  RingDetector detector;
  std::vector<RingDetection> found(3);
  EXPECT_EQ(detector.Detect(cv::Mat(), &found), RingDetectStatus::kBadImage);
  EXPECT_TRUE(found.empty());
  EXPECT_EQ(detector.Detect(cv::Mat(10, 10, CV_8UC1), &found), RingDetectStatus::kBadImage);
  EXPECT_EQ(detector.Detect(cv::Mat(480, 640, CV_8UC3, cv::Scalar(255, 255, 255)), &found),
            RingDetectStatus::kOk);
  EXPECT_TRUE(found.empty());
}

// A fronto-parallel mark pasted on grey: centre, ellipses and m00 against the
// exact geometry.
TEST(RingDetectorTest, FrontoParallelMarkGeometry) {
  MarkSpec spec;
  spec.diameter_mm = 80;
  spec.margin_mm = 5;
  spec.payload_text = "Cu108*08*12gMmf";
  const double ppm = 2.5;  // D = 200 px
  const cv::Mat label = RenderMark(spec, ppm, 4);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(90, 110, 120));
  const cv::Point at(150, 100);
  label.copyTo(image(cv::Rect(at, label.size())));
  RingDetector detector;
  std::vector<RingDetection> found;
  ASSERT_EQ(detector.Detect(image, &found), RingDetectStatus::kOk);
  ASSERT_EQ(found.size(), 1u);
  const RingDetection& d = found[0];
  const double cx = at.x + (label.cols - 1) / 2.0, cy = at.y + (label.rows - 1) / 2.0;
  EXPECT_NEAR(d.center_px.x, cx, 0.2);
  EXPECT_NEAR(d.center_px.y, cy, 0.2);
  EXPECT_NEAR(d.outer.semi_major, 100, 0.5);
  EXPECT_NEAR(d.outer.semi_minor, 100, 0.5);
  EXPECT_NEAR(d.inner.semi_major, 80, 0.5);
  EXPECT_NEAR(d.radius_ratio, 0.8, 0.01);
  EXPECT_NEAR(d.m00, M_PI * (100.0 * 100 - 80.0 * 80), 0.01 * M_PI * 3600);
  EXPECT_FALSE(d.border_cut);
  const cv::Matx33d& K = detector.config().K;
  EXPECT_NEAR(d.center_normalized.x, (cx - K(0, 2)) / K(0, 0), 1e-9 + 0.2 / K(0, 0));
  EXPECT_NEAR(d.center_normalized.y, (cy - K(1, 2)) / K(1, 1), 1e-9 + 0.2 / K(1, 1));
}

// Blue things that are not the mark: a filled disk, a box, a hoop of the wrong
// ratio (0.6 and 0.93), with white inside. None is reported.
TEST(RingDetectorTest, RejectsBlueNonRings) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(230, 230, 230));
  const cv::Scalar blue(200, 60, 20);
  cv::circle(image, {100, 100}, 60, blue, -1, cv::LINE_AA);
  cv::rectangle(image, cv::Rect(250, 40, 150, 110), blue, -1);
  cv::circle(image, {120, 330}, 90, blue, -1, cv::LINE_AA);
  cv::circle(image, {120, 330}, 54, cv::Scalar(250, 250, 250), -1, cv::LINE_AA);
  cv::circle(image, {420, 330}, 100, blue, -1, cv::LINE_AA);
  cv::circle(image, {420, 330}, 93, cv::Scalar(250, 250, 250), -1, cv::LINE_AA);
  // A genuine mark's ring (0.8) as a positive control in the same image.
  cv::circle(image, {560, 100}, 60, blue, -1, cv::LINE_AA);
  cv::circle(image, {560, 100}, 48, cv::Scalar(250, 250, 250), -1, cv::LINE_AA);
  RingDetector detector;
  std::vector<RingDetection> found;
  detector.Detect(image, &found);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].center_px.x, 560, 0.3);
  EXPECT_NEAR(found[0].center_px.y, 100, 0.3);
}

TEST(RingDetectorTest, FlagsARingCutByTheBorder) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(230, 230, 230));
  cv::circle(image, {30, 240}, 80, cv::Scalar(200, 60, 20), -1, cv::LINE_AA);
  cv::circle(image, {30, 240}, 64, cv::Scalar(250, 250, 250), -1, cv::LINE_AA);
  RingDetector detector;
  std::vector<RingDetection> found;
  detector.Detect(image, &found);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_TRUE(found[0].border_cut);
  EXPECT_NEAR(found[0].center_px.x, 30, 1.0);
  EXPECT_NEAR(found[0].center_px.y, 240, 1.0);
}

// The coarse-to-fine segmentation finds the same rings as the full-frame
// mask, bit for bit (the components in its boxes are whole), on generated
// scenes with blue distractors, occluders and marks cut by the border.
TEST(RingDetectorTest, CoarseToFineGivesTheFullResolutionDetections) {
  RingDetectorConfig full_config;
  full_config.coarse_to_fine_segmentation = false;
  RingDetector coarse, full(full_config);
  std::vector<RingDetection> a, b;
  int rings = 0;
  for (int seed = 0; seed < 30; ++seed) {
    const Scene scene = GenerateScene(SceneOptions(), 61000 + seed);
    ASSERT_EQ(coarse.Detect(scene.image, &a), RingDetectStatus::kOk);
    ASSERT_EQ(full.Detect(scene.image, &b), RingDetectStatus::kOk);
    ASSERT_EQ(a.size(), b.size()) << "seed " << seed;
    for (size_t i = 0; i < a.size(); ++i) {
      ++rings;
      EXPECT_EQ(a[i].m00, b[i].m00) << "seed " << seed;
      EXPECT_EQ(a[i].center_px, b[i].center_px) << "seed " << seed;
      EXPECT_EQ(a[i].outer.semi_major, b[i].outer.semi_major) << "seed " << seed;
      EXPECT_EQ(a[i].inner.semi_minor, b[i].inner.semi_minor) << "seed " << seed;
      EXPECT_EQ(a[i].border_cut, b[i].border_cut) << "seed " << seed;
    }
    // Where the coarse pass looked, its mask is the full one.
    const cv::Mat& mask = coarse.last_mask();
    cv::Mat full_mask = full.last_mask().clone();
    full_mask.setTo(0, mask == 0);
    EXPECT_EQ(cv::countNonZero(full_mask != mask), 0) << "seed " << seed;
  }
  EXPECT_GT(rings, 30);
}

// The detector's targets on generated scenes (tilt up to 60 degrees, D 40-400 px,
// blur, noise, gain 0.5-1.5, JPEG, blue distractors, occlusion up to a quarter,
// several marks), with fixed seeds and fixed thresholds.
TEST(RingDetectorTest, MeetsTheTargetsOnGeneratedScenes) {
  RingDetector detector;
  test::DetectionTally tally;
  std::vector<RingDetection> found;
  const int kScenes = 120;
  for (int seed = 0; seed < kScenes; ++seed) {
    const Scene scene = GenerateScene(SceneOptions(), 50000 + seed);
    ASSERT_EQ(detector.Detect(scene.image, &found), RingDetectStatus::kOk);
    test::Score(scene, found, &tally);
  }
  ASSERT_GT(tally.large, 150);
  EXPECT_GE(double(tally.found_large) / tally.large, 0.98)
      << tally.found_large << "/" << tally.large;
  EXPECT_LE(tally.MedianCentreError(), 1.0);
  EXPECT_LE(tally.CentreErrorQuantile(0.9), 1.5);
  EXPECT_LE(tally.scenes_with_false, kScenes / 100 + 1) << "scenes with a false mark";
  // Whole marks are not flagged as cut; found cut marks are flagged.
  EXPECT_EQ(tally.wrongly_flagged_whole, 0);
  EXPECT_EQ(tally.flagged_cut, tally.found_cut);
}

}  // namespace
}  // namespace vsgrasp
