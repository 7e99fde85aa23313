#include "perception/code_reader.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/mark/mark.h"
#include "common/mark/registry.h"
#include "common/math/rotation.h"
#include "perception/ring_detector.h"
#include "tests/perception/detector_evaluation.h"
#include "tests/perception/scene_generator.h"

namespace vsgrasp {
namespace {

// Ground-truth image of a mark point given in units of D.
cv::Point2d TruthPx(const test::SceneMark& m, const cv::Point2d& d) {
  const Eigen::Vector3d p =
      m.image_H_plane * Eigen::Vector3d(d.x * m.diameter_mm, d.y * m.diameter_mm, 1);
  return {p.x() / p.z(), p.y() / p.z()};
}

double Quantile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, size_t(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// `texture` (a rendered mark, tex_H_plane its mark-mm -> texture px) seen by the
// reference camera at `distance_mm`, tilted by `tilt` about the image x axis and
// spun by `spin` about its normal, pasted on a mid-grey background. Returns the
// image and mark-mm -> image H.
cv::Mat RenderTextureSingle(const cv::Mat& texture, const cv::Matx33d& tex_H_plane,
                            double distance_mm, double tilt, double spin,
                            Eigen::Matrix3d* image_H_plane) {
  const cv::Matx33d Kc = test::ReferenceCameraK();
  Eigen::Matrix3d K;
  K << Kc(0, 0), 0, Kc(0, 2), 0, Kc(1, 1), Kc(1, 2), 0, 0, 1;
  const Eigen::Matrix3d R = RotX(tilt) * RotZ(spin);
  const Eigen::Vector3d ray = (K.inverse() * Eigen::Vector3d(320, 240, 1)).normalized();
  Eigen::Matrix3d P;
  P << R.col(0), R.col(1), distance_mm * ray;
  *image_H_plane = K * P;
  Eigen::Matrix3d T;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T(r, c) = tex_H_plane(r, c);
  const Eigen::Matrix3d W = *image_H_plane * T.inverse();
  cv::Matx33d warp;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) warp(r, c) = W(r, c);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(110, 120, 130));
  cv::warpPerspective(texture, image, warp, image.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  return image;
}

// A single mark of `spec`, rendered at 8 px/mm, as RenderTextureSingle sees it.
cv::Mat RenderSingle(const MarkSpec& spec, double distance_mm, double tilt, double spin,
                     Eigen::Matrix3d* image_H_plane) {
  const double ppm = 8;
  return RenderTextureSingle(RenderMark(spec, ppm, 2), MarkPlaneToRenderPixels(spec, ppm),
                             distance_mm, tilt, spin, image_H_plane);
}

// The image pixel of a point of an 80 mm mark given in mark diameters (mark mm
// / 80) from its centre, through the mark-plane homography RenderSingle returns.
cv::Point MarkPx(const Eigen::Matrix3d& H, double x_d, double y_d) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(x_d * 80, y_d * 80, 1);
  return cv::Point(int(std::lround(p.x() / p.z())), int(std::lround(p.y() / p.z())));
}

TEST(RingRectification, MapsTheMarkPlaneUpToARotation) {
  // With the exact images of the circles and of the centre, image_H_disc^-1
  // image_H_plane diag(D, D, 1) must be a rotation about the centre.
  int checked = 0;
  for (int seed = 0; seed < 40; ++seed) {
    const test::Scene s = test::GenerateScene(test::SceneOptions(), 3000 + seed);
    for (const test::SceneMark& m : s.marks) {
      RingDetection ring;
      ring.outer = m.outer;
      ring.inner = m.inner;
      ring.center_px = m.center_px;
      cv::Matx33d H;
      ASSERT_TRUE(RingRectification(ring, &H));
      Eigen::Matrix3d He;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) He(r, c) = H(r, c);
      Eigen::Matrix3d M = He.inverse() * m.image_H_plane *
                          Eigen::Vector3d(m.diameter_mm, m.diameter_mm, 1).asDiagonal();
      M /= M(2, 2);
      EXPECT_NEAR(M(0, 0), M(1, 1), 1e-6);
      EXPECT_NEAR(M(0, 1), -M(1, 0), 1e-6);
      const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
      EXPECT_NEAR(det, 1.0, 1e-6);  // orientation kept, scale D
      EXPECT_NEAR(M(2, 0), 0, 1e-6);
      EXPECT_NEAR(M(2, 1), 0, 1e-6);
      EXPECT_NEAR(M(0, 2), 0, 1e-6);
      EXPECT_NEAR(M(1, 2), 0, 1e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 60);
}

TEST(RingRectification, RejectsDegenerateGeometry) {
  RingDetection ring;
  ring.outer.center = {100, 100};
  ring.outer.semi_major = 50;
  ring.outer.semi_minor = 30;
  ring.center_px = {100, 100};
  cv::Matx33d H;
  EXPECT_TRUE(RingRectification(ring, &H));
  RingDetection bad = ring;
  bad.center_px = {400, 100};  // centre outside the ellipse
  EXPECT_FALSE(RingRectification(bad, &H));
  bad = ring;
  bad.outer.semi_minor = 0;
  EXPECT_FALSE(RingRectification(bad, &H));
  bad = ring;
  bad.outer.angle_rad = NAN;
  EXPECT_FALSE(RingRectification(bad, &H));
  bad = ring;
  bad.center_px.x = INFINITY;
  EXPECT_FALSE(RingRectification(bad, &H));
}

// Decode rates and point accuracy on generated scenes (fixed seeds; the
// benchmark tests/perception/decoder_benchmark.cc prints the full table).
TEST(CodeReader, DecodesAndLocatesGeneratedMarks) {
  RingDetector rings_detector;
  CodeReader reader;
  std::vector<RingDetection> rings;
  CodeReading reading;
  int n[3] = {0, 0, 0}, decoded[3] = {0, 0, 0};
  int wrong = 0, located = 0;
  std::vector<double> errors;
  double worst = 0;
  for (int seed = 0; seed < 120; ++seed) {
    const test::Scene s = test::GenerateScene(test::SceneOptions(), 9000 + seed);
    rings_detector.Detect(s.image, &rings);
    for (const test::SceneMark& m : s.marks) {
      if (m.border_cut || m.occluded_fraction > 0) continue;
      const int b = m.apparent_diameter_px < 60 ? 0 : (m.apparent_diameter_px < 125 ? 1 : 2);
      ++n[b];
      const int ri = test::MatchRing(m, rings);
      if (ri < 0) continue;
      if (reader.Read(s.image, rings[ri], &reading) != CodeReadStatus::kDecoded) continue;
      if (reading.text != m.payload_text) {
        ++wrong;
        continue;
      }
      ++decoded[b];
      EXPECT_EQ(reading.type, CodeType::kQr);
      if (!reading.located) continue;
      ++located;
      EXPECT_EQ(reading.modules, 21);
      for (const MarkPoint& p : reading.points) {
        const cv::Point2d t = TruthPx(m, p.mark_d);
        const double e = std::hypot(p.px.x - t.x, p.px.y - t.y);
        errors.push_back(e);
        worst = std::max(worst, e);
      }
    }
  }
  EXPECT_EQ(wrong, 0);
  ASSERT_GT(n[1], 20);
  ASSERT_GT(n[2], 20);
  const double rate_mid = double(decoded[1]) / n[1], rate_large = double(decoded[2]) / n[2];
  RecordProperty("rate_60_125", std::to_string(rate_mid));
  RecordProperty("rate_125_400", std::to_string(rate_large));
  EXPECT_GE(rate_large, 0.98) << decoded[2] << "/" << n[2];
  EXPECT_GE(rate_mid, 0.50) << decoded[1] << "/" << n[1];
  ASSERT_GT(errors.size(), 500u);
  EXPECT_LT(Quantile(errors, 0.5), 0.1);
  EXPECT_LT(Quantile(errors, 0.9), 0.3);
  EXPECT_LT(worst, 2.0);  // no point with a wrong identity
  EXPECT_GT(located, (decoded[1] + decoded[2]) * 9 / 10);
}

// A coloured bar (a finger) from the ring across a corner of the code, covering
// more codewords than a version 1-L symbol corrects as errors: the grid
// decoder reads it by erasing the covered (coloured) modules; zbar on the patch
// cannot.
TEST(CodeReader, GridDecodingErasesModulesUnderAColouredOccluder) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  Eigen::Matrix3d H;
  cv::Mat image = RenderSingle(spec, 450, 0.3, 0.2, &H);
  // From outside the ring at the lower right into the code's data corner
  // (modules 17..20 of 21 across, 15..20 down: clear of the finder patterns).
  const std::vector<cv::Point> bar = {MarkPx(H, 0.155, 0.45), MarkPx(H, 0.23, 0.45),
                                      MarkPx(H, 0.23, 0.11), MarkPx(H, 0.155, 0.11)};
  cv::fillConvexPoly(image, bar, cv::Scalar(40, 160, 210));  // skin-like, not blue
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  CodeReaderConfig grid_only;
  grid_only.qr_decoders = {QrDecoder::kGrid};
  CodeReader reader(grid_only);
  CodeReading reading;
  ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_EQ(reading.text, spec.payload_text);
  EXPECT_TRUE(reading.located);
  CodeReaderConfig zbar_only;
  zbar_only.qr_decoders = {QrDecoder::kZbar};
  zbar_only.read_apriltag = false;
  CodeReader zbar_reader(zbar_only);
  EXPECT_NE(zbar_reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded)
      << "the bar was meant to be more than errors-only decoding corrects";
}

// A code whose module grid is a module off on one side of where the homography
// puts it (what the refinement does when it settles in a local minimum, as on
// the decoder benchmark's seed 7186): printed sheared, so the top-right finder
// sits one module lower than the ring's geometry says, and read without the
// refinement. The grid sampled through the ring's homography does not decode;
// the finder-pattern hypothesis finds the top-right finder a module down,
// corrects the homography and reads it.
TEST(CodeReader, AGridAModuleOffOnOneSideDecodesOnTheFinderHypothesis) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  const double ppm = 8;
  cv::Mat texture = RenderMark(spec, ppm, 2);
  const cv::Matx33d tex_H_plane = MarkPlaneToRenderPixels(spec, ppm);
  const double code_px = 0.5 * spec.diameter_mm * ppm, module_px = code_px / 21;
  const cv::Point2d centre(tex_H_plane(0, 2), tex_H_plane(1, 2));
  // The code and two modules of its quiet zone, sheared: y += (x - x_TL) / 14,
  // x_TL the top-left finder's centre column, so the top-right finder's centre
  // (14 modules right of it) is one module lower.
  const int margin = int(2 * module_px);
  const cv::Rect box(int(centre.x - code_px / 2) - margin, int(centre.y - code_px / 2) - margin,
                     int(code_px) + 2 * margin, int(code_px) + 2 * margin);
  const cv::Mat code = texture(box).clone();
  const double shear = 1.0 / 14, x_tl = margin + 3.5 * module_px;
  const cv::Matx23d M(1, 0, 0, shear, 1, -shear * x_tl);
  cv::warpAffine(code, texture(box), M, box.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar(255, 255, 255));
  // Seen by the reference camera as RenderSingle sees a mark.
  Eigen::Matrix3d image_H_plane;
  const cv::Mat image = RenderTextureSingle(texture, tex_H_plane, 450, 0.3, 0.2, &image_H_plane);

  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  CodeReaderConfig config;
  config.qr_decoders = {QrDecoder::kGrid};
  config.read_apriltag = false;
  config.refine = false;
  CodeReaderConfig without = config;
  without.finder_shift_hypothesis = false;
  CodeReading reading;
  EXPECT_NE(CodeReader(without).Read(image, rings[0], &reading), CodeReadStatus::kDecoded)
      << "the shear was meant to be more than the grid decoding repairs as read";
  CodeReader reader(config);
  ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_EQ(reading.text, spec.payload_text);
  EXPECT_TRUE(reading.located);
  // The corrected homography puts the top-right finder's centre (id 11) where
  // it is printed: one module below its unsheared place.
  const cv::Point2d tr_sheared(0.25 - 3.5 / 42.0, -0.25 + 3.5 / 42.0 + 1.0 / 42.0);  // units of D
  const Eigen::Vector3d t =
      image_H_plane * Eigen::Vector3d(tr_sheared.x * 80, tr_sheared.y * 80, 1);
  bool found = false;
  for (const MarkPoint& p : reading.points)
    if (p.id == kPointIdFinderCenter + 1) {
      found = true;
      EXPECT_LT(std::hypot(p.px.x - t.x() / t.z(), p.px.y - t.y() / t.z()), 1.0);
    }
  EXPECT_TRUE(found);
}

// Blur at a steep tilt (46-57 degrees, Gaussian sigma 0.9-1.3 px, D 120 px,
// the decoder benchmark's hardest misses): each module is smeared into its
// neighbours along the foreshortened axis, so thresholding the module centres
// gets more codewords wrong than Reed-Solomon repairs. The grid equalised for
// the blur (its spread measured on the code's own fixed patterns) reads them.
TEST(CodeReader, BlurredTiltedCodesDecodeOnTheEqualisedGrid) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  CodeReaderConfig config;
  config.read_apriltag = false;
  CodeReaderConfig without = config;
  without.equalise_blur = false;
  CodeReader reader(config), plain_reader(without);
  CodeReading reading;
  int cases = 0, read = 0, read_plain = 0;
  for (double tilt : {0.8, 0.9, 1.0})
    for (double blur : {0.9, 1.1, 1.3}) {
      Eigen::Matrix3d H;
      cv::Mat image = RenderSingle(spec, 550, tilt, 0.3, &H);
      cv::GaussianBlur(image, image, cv::Size(0, 0), blur);
      rings_detector.Detect(image, &rings);
      ASSERT_EQ(rings.size(), 1u) << tilt << " " << blur;
      ++cases;
      if (reader.Read(image, rings[0], &reading) == CodeReadStatus::kDecoded) {
        EXPECT_EQ(reading.text, spec.payload_text);  // never a wrong text
        read += reading.text == spec.payload_text;
        EXPECT_TRUE(reading.located);
      }
      if (plain_reader.Read(image, rings[0], &reading) == CodeReadStatus::kDecoded) {
        EXPECT_EQ(reading.text, spec.payload_text);
        read_plain += reading.text == spec.payload_text;
      }
    }
  EXPECT_LE(read_plain, 2) << "the blur was meant to beat the plain grid";
  EXPECT_GE(read, 7) << read << " of " << cases;
}

TEST(CodeReader, AnOccluderOverAFinderPatternIsLeftOutOfTheOrientation) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  Eigen::Matrix3d H;
  cv::Mat image = RenderSingle(spec, 450, 0.3, 0.2, &H);
  // Two light yellow bars over the top-right finder pattern (from outside the
  // ring) and the bottom-left one (inside the disc: two bars across the ring
  // would cut it in two); function modules only, no data, so
  // the symbol is decodable but a third of its fixed patterns is hidden, and
  // their dark modules read as paper.
  const std::vector<cv::Point> bar1 = {MarkPx(H, 0.06, -0.47), MarkPx(H, 0.26, -0.47),
                                       MarkPx(H, 0.26, -0.11), MarkPx(H, 0.06, -0.11)};
  const std::vector<cv::Point> bar2 = {MarkPx(H, -0.30, 0.06), MarkPx(H, -0.11, 0.06),
                                       MarkPx(H, -0.11, 0.26), MarkPx(H, -0.30, 0.26)};
  cv::fillConvexPoly(image, bar1, cv::Scalar(120, 230, 240));
  cv::fillConvexPoly(image, bar2, cv::Scalar(120, 230, 240));
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  CodeReaderConfig config;
  config.qr_decoders = {QrDecoder::kGrid};
  config.read_apriltag = false;
  CodeReader reader(config);
  CodeReading reading;
  ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_EQ(reading.text, spec.payload_text);
  EXPECT_TRUE(reading.located);
  EXPECT_TRUE(reader.last_had_occluder());
  // Without the mask the hidden finder drags the fixed-pattern agreement under
  // the orientation threshold.
  config.mask_occluders = false;
  CodeReader unmasked(config);
  EXPECT_NE(unmasked.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_LT(reading.orientation_agreement, config.min_orientation_agreement);
  // A clear mark shows no occluder.
  const cv::Mat clear = RenderSingle(spec, 450, 0.3, 0.2, &H);
  rings_detector.Detect(clear, &rings);
  ASSERT_EQ(rings.size(), 1u);
  ASSERT_EQ(reader.Read(clear, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_FALSE(reader.last_had_occluder());
}

TEST(CodeReader, PointIdsFollowThePrintedOrientation) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  for (int k = 0; k < 8; ++k) {
    Eigen::Matrix3d H;
    const cv::Mat image = RenderSingle(spec, 450, 0.5, -M_PI + k * M_PI / 4 + 0.1, &H);
    RingDetector rings_detector;
    std::vector<RingDetection> rings;
    rings_detector.Detect(image, &rings);
    ASSERT_EQ(rings.size(), 1u) << "spin " << k;
    CodeReader reader;
    CodeReading reading;
    ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
    EXPECT_EQ(reading.text, spec.payload_text);
    ASSERT_TRUE(reading.located);
    EXPECT_TRUE(reading.refined);
    // Corner 0 is the printed top-left corner of the code, whatever the spin.
    bool has[4] = {false, false, false, false};
    for (const MarkPoint& p : reading.points) {
      const Eigen::Vector3d t = H * Eigen::Vector3d(p.mark_d.x * 80, p.mark_d.y * 80, 1);
      EXPECT_NEAR(p.px.x, t.x() / t.z(), 0.2) << "id " << p.id;
      EXPECT_NEAR(p.px.y, t.y() / t.z(), 0.2) << "id " << p.id;
      if (p.id >= 0 && p.id < 4) has[p.id] = true;
      if (p.id == 0) {
        EXPECT_EQ(p.mark_d, cv::Point2d(-0.25, -0.25));
      }
      if (p.id == 12) {  // bottom-left finder centre: module (17, 3) of 21 (centres at +0.5)
        EXPECT_NEAR(p.mark_d.x, -0.25 + 3.5 * 0.5 / 21, 1e-12);
        EXPECT_NEAR(p.mark_d.y, -0.25 + 17.5 * 0.5 / 21, 1e-12);
      }
      EXPECT_EQ(p.mark_mm, cv::Point2d(0, 0));  // D is not known to the reader
    }
    for (bool h : has) EXPECT_TRUE(h);
  }
}

TEST(CodeReader, ModuleGridStrideControlsThePoints) {
  MarkSpec spec;
  spec.payload_text = "Bo201*07*25pLua";
  Eigen::Matrix3d H;
  const cv::Mat image = RenderSingle(spec, 400, 0.3, 0.7, &H);
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  for (int stride : {0, 1, 4, 7}) {
    CodeReaderConfig config;
    config.module_grid_stride = stride;
    CodeReader reader(config);
    CodeReading reading;
    ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
    ASSERT_TRUE(reading.located);
    const int per_axis = stride == 0 ? 0 : (20 + stride - 1) / stride + 1;  // 0, s, 2s, ..., and 20
    EXPECT_EQ(int(reading.points.size()), 4 + 3 + per_axis * per_axis) << "stride " << stride;
    std::vector<int> ids;
    for (const MarkPoint& p : reading.points) ids.push_back(p.id);
    std::sort(ids.begin(), ids.end());
    EXPECT_TRUE(std::adjacent_find(ids.begin(), ids.end()) == ids.end());  // unique
    if (stride > 0) {
      EXPECT_TRUE(std::binary_search(ids.begin(), ids.end(), 100));
      EXPECT_TRUE(std::binary_search(ids.begin(), ids.end(), 100 + 20 * 21 + 20));
    }
  }
}

TEST(CodeReader, AprilTagVariantMapsThroughTheRegistry) {
  TagRegistry registry;
  registry.Set(7, "Bo201*07*25pLua;v1;D060");
  MarkSpec spec;
  spec.code = MarkCode::kAprilTag36h11;
  spec.apriltag_id = 7;
  spec.diameter_mm = 60;
  Eigen::Matrix3d H;
  const cv::Mat image = RenderSingle(spec, 300, 0.6, 0.4, &H);
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  CodeReaderConfig config;
  config.registry = &registry;
  CodeReader reader(config);
  CodeReading reading;
  ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_EQ(reading.type, CodeType::kAprilTag);
  EXPECT_EQ(reading.apriltag_id, 7);
  EXPECT_TRUE(reading.has_text);
  EXPECT_EQ(reading.text, "Bo201*07*25pLua;v1;D060");
  ASSERT_TRUE(reading.located);
  EXPECT_EQ(reading.modules, 8);
  for (const MarkPoint& p : reading.points) {
    EXPECT_LT(p.id < 10 ? p.id : p.id - 100, 64);
    EXPECT_FALSE(p.id >= 10 && p.id < 100);  // no finder patterns on a tag
    const Eigen::Vector3d t = H * Eigen::Vector3d(p.mark_d.x * 60, p.mark_d.y * 60, 1);
    EXPECT_NEAR(p.px.x, t.x() / t.z(), 0.25) << "id " << p.id;
    EXPECT_NEAR(p.px.y, t.y() / t.z(), 0.25) << "id " << p.id;
  }

  // An unregistered tag decodes to its id with no text.
  CodeReaderConfig no_registry;
  CodeReader bare(no_registry);
  ASSERT_EQ(bare.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  EXPECT_EQ(reading.apriltag_id, 7);
  EXPECT_FALSE(reading.has_text);
}

TEST(CodeReader, KnownCodeSkipsDecodingOnlyWhenTheGridMatches) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  Eigen::Matrix3d H;
  const cv::Mat image = RenderSingle(spec, 420, 0.4, 1.0, &H);
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  CodeReader reader;
  CodeReading first, again;
  ASSERT_EQ(reader.Read(image, rings[0], &first), CodeReadStatus::kDecoded);
  ASSERT_TRUE(first.located);
  KnownCode known;
  known.type = CodeType::kQr;
  known.text = "stale text, must be kept";
  known.has_text = true;
  known.modules = reader.last_modules().clone();
  ASSERT_EQ(reader.Read(image, rings[0], &again, &known), CodeReadStatus::kDecoded);
  EXPECT_EQ(again.text, known.text);  // proves decoding was skipped
  ASSERT_EQ(again.points.size(), first.points.size());
  for (size_t i = 0; i < first.points.size(); ++i) {
    EXPECT_NEAR(again.points[i].px.x, first.points[i].px.x, 1e-6);
    EXPECT_NEAR(again.points[i].px.y, first.points[i].px.y, 1e-6);
  }
  // A different code in the same place: the grid does not match, so it decodes.
  known.modules = QrModules("Zz999*99*99tTbr");
  ASSERT_EQ(reader.Read(image, rings[0], &again, &known), CodeReadStatus::kDecoded);
  EXPECT_EQ(again.text, spec.payload_text);
}

TEST(CodeReader, UnorderedCornersOption) {
  MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf";
  Eigen::Matrix3d H;
  const cv::Mat image = RenderSingle(spec, 400, 0.3, 0.2, &H);
  RingDetector rings_detector;
  std::vector<RingDetection> rings;
  rings_detector.Detect(image, &rings);
  ASSERT_EQ(rings.size(), 1u);
  CodeReaderConfig config;
  config.unordered_corners = true;
  config.max_unordered_corners = 30;
  CodeReader reader(config);
  CodeReading reading;
  ASSERT_EQ(reader.Read(image, rings[0], &reading), CodeReadStatus::kDecoded);
  int unordered = 0;
  const Eigen::Matrix3d C = ConicFromEllipse(rings[0].inner);
  for (const MarkPoint& p : reading.points) {
    if (p.id != kPointIdUnordered) continue;
    ++unordered;
    const Eigen::Vector3d x(p.px.x, p.px.y, 1);
    EXPECT_LT(x.dot(C * x), 0) << "corner outside the inner ellipse";
  }
  EXPECT_GE(unordered, 10);
  EXPECT_LE(unordered, 30);
}

TEST(CodeReader, MalformedInputNeverThrows) {
  CodeReader reader;
  CodeReading reading;
  RingDetection ring;
  ring.outer.center = {320, 240};
  ring.outer.semi_major = 60;
  ring.outer.semi_minor = 50;
  ring.inner = ring.outer;
  ring.inner.semi_major *= 0.8;
  ring.inner.semi_minor *= 0.8;
  ring.center_px = {320, 240};
  EXPECT_EQ(reader.Read(cv::Mat(), ring, &reading), CodeReadStatus::kBadInput);
  EXPECT_EQ(reader.Read(cv::Mat(480, 640, CV_8UC1, cv::Scalar(9)), ring, &reading),
            CodeReadStatus::kBadInput);
  EXPECT_EQ(reader.Read(cv::Mat(480, 640, CV_32FC3, cv::Scalar(0.5)), ring, &reading),
            CodeReadStatus::kBadInput);
  const cv::Mat white(480, 640, CV_8UC3, cv::Scalar(250, 250, 250));
  EXPECT_EQ(reader.Read(white, ring, &reading), CodeReadStatus::kNoCode);
  EXPECT_TRUE(reading.points.empty());
  cv::Mat noise(480, 640, CV_8UC3);
  cv::randu(noise, 0, 255);
  const CodeReadStatus st = reader.Read(noise, ring, &reading);
  EXPECT_TRUE(st == CodeReadStatus::kFailed || st == CodeReadStatus::kNoCode)
      << CodeReadStatusName(st);
  EXPECT_TRUE(reading.points.empty());
  RingDetection off = ring;  // wholly outside the image
  off.outer.center = {5000, 5000};
  off.center_px = {5000, 5000};
  EXPECT_EQ(reader.Read(white, off, &reading), CodeReadStatus::kBadInput);
  RingDetection nan = ring;
  nan.center_px.y = NAN;
  EXPECT_EQ(reader.Read(white, nan, &reading), CodeReadStatus::kBadInput);
  const cv::Mat tiny(3, 2, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_EQ(reader.Read(tiny, ring, &reading), CodeReadStatus::kBadInput);
}

}  // namespace
}  // namespace vsgrasp
