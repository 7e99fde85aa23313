// Tests of checkerboard and AprilTag grid calibration on synthesized images: a
// board on a sheet of paper, seen by a camera with a known K (docs/method.md §5's) and, in some
// tests, a known lens distortion, from 10-15 varied poses with tilts up to 40
// degrees. Each pixel is the mean of 4 x 4 samples, each sample's ray traced
// exactly to the board plane (through the inverse of the distortion model),
// plus Gaussian noise of fixed seed: so the edges are anti-aliased like a real
// camera's, and the recovered K can be checked against the truth.

#include "tools/calibrate_camera/calibrate_camera.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <vector>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "common/io/camera_file.h"
#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Renders the board for one camera. The undistorted normalized ray of every
// sample is computed once per camera, since it does not depend on the pose.
class BoardRenderer {
 public:
  static constexpr int kSamples = 4;  // per pixel and axis

  explicit BoardRenderer(const CameraModel& camera) : camera_(camera) {
    std::vector<cv::Point2d> px;
    px.reserve(static_cast<size_t>(camera.width) * camera.height * kSamples * kSamples);
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        for (int j = 0; j < kSamples; ++j) {
          for (int i = 0; i < kSamples; ++i) {
            // Pixel (u, v) covers [u - 0.5, u + 0.5]: OpenCV's pixel-centre convention.
            px.emplace_back(u - 0.5 + (i + 0.5) / kSamples, v - 0.5 + (j + 0.5) / kSamples);
          }
        }
      }
    }
    // The default 5 iterations of undistortPoints are not enough to invert a
    // real lens model to well below a pixel; iterate to convergence.
    cv::undistortPoints(
        px, rays_, cv::Mat(camera.K), camera.distortion, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  }

  // cam_R_board, cam_p_board_mm: the board frame (origin at the first inner
  // corner, x along a row of corners, z = 0 on the paper) in the camera frame.
  cv::Mat Render(const CheckerboardSpec& board, const cv::Matx33d& cam_R_board,
                 const cv::Vec3d& cam_p_board_mm, uint32_t noise_seed) const {
    return RenderShaded([&](const cv::Vec3d& b) { return Shade(board, board.square_mm, b); },
                        cam_R_board, cam_p_board_mm, noise_seed);
  }

  // Any planar target: `shade` gives the grey level at homogeneous board
  // coordinates (mm).
  template <typename ShadeFn>
  cv::Mat RenderShaded(const ShadeFn& shade, const cv::Matx33d& cam_R_board,
                       const cv::Vec3d& cam_p_board_mm, uint32_t noise_seed) const {
    // Points of the plane z = 0 map to rays by H = [r1 r2 t]; invert it to
    // map each ray back to board coordinates.
    const cv::Matx33d H(cam_R_board(0, 0), cam_R_board(0, 1), cam_p_board_mm[0], cam_R_board(1, 0),
                        cam_R_board(1, 1), cam_p_board_mm[1], cam_R_board(2, 0), cam_R_board(2, 1),
                        cam_p_board_mm[2]);
    const cv::Matx33d board_H_ray = H.inv();
    cv::Mat image(camera_.height, camera_.width, CV_8UC1);
    std::mt19937 rng(noise_seed);
    std::normal_distribution<double> noise(0.0, 1.5);
    size_t k = 0;
    for (int v = 0; v < camera_.height; ++v) {
      for (int u = 0; u < camera_.width; ++u) {
        double sum = 0;
        for (int n = 0; n < kSamples * kSamples; ++n, ++k) {
          const cv::Vec3d b = board_H_ray * cv::Vec3d(rays_[k].x, rays_[k].y, 1.0);
          sum += shade(b);
        }
        const double value = sum / (kSamples * kSamples) + noise(rng);
        image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(value);
      }
    }
    return image;
  }

 private:
  // Grey level of the board at homogeneous board coordinates b.
  static double Shade(const CheckerboardSpec& board, double s, const cv::Vec3d& b) {
    constexpr double kBackground = 70, kWhite = 215, kBlack = 25;
    if (b[2] == 0) return kBackground;
    const double x = b[0] / b[2], y = b[1] / b[2];
    // The squares span one square beyond the outer corners; a white margin
    // of one more square surrounds them, as findChessboardCorners needs.
    if (x < -2 * s || y < -2 * s || x > (board.cols + 1) * s || y > (board.rows + 1) * s) {
      return kBackground;
    }
    if (x < -s || y < -s || x > board.cols * s || y > board.rows * s) return kWhite;
    const int ix = static_cast<int>(std::floor(x / s)) + 1;
    const int iy = static_cast<int>(std::floor(y / s)) + 1;
    return (ix + iy) % 2 == 0 ? kBlack : kWhite;
  }

  CameraModel camera_;
  std::vector<cv::Point2d> rays_;
};

struct Pose {
  cv::Matx33d cam_R_board;
  cv::Vec3d cam_p_board_mm;
};

// Varied poses whose whole sheet (board and margin) is in the image with 8 px
// to spare: tilt 15-40 degrees about a random axis in the board plane, a
// random turn about the normal, distance such that the sheet spans 45-80% of
// the image width, centre anywhere it fits, so that the views reach into the
// image corners where distortion is largest (as a careful user moves a board).
// Every other view is pushed towards a random image corner.
std::vector<Pose> RandomPoses(const CameraModel& camera, const CheckerboardSpec& board, int count,
                              uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double s = board.square_mm;
  const double sheet_w = (board.cols + 3) * s;
  const std::vector<cv::Point3d> sheet = {{-2 * s, -2 * s, 0},
                                          {(board.cols + 1) * s, -2 * s, 0},
                                          {(board.cols + 1) * s, (board.rows + 1) * s, 0},
                                          {-2 * s, (board.rows + 1) * s, 0}};
  const cv::Vec3d centre((board.cols - 1) * s / 2, (board.rows - 1) * s / 2, 0);
  std::vector<Pose> poses;
  while (static_cast<int>(poses.size()) < count) {
    const double tilt = (15 + 25 * unit(rng)) * kPi / 180;
    const double axis_angle = 2 * kPi * unit(rng);
    const double turn = (unit(rng) - 0.5) * 2 * kPi / 3;  // +-60 degrees
    cv::Matx33d R_tilt, R_turn;
    cv::Rodrigues(cv::Vec3d(std::cos(axis_angle), std::sin(axis_angle), 0) * tilt, R_tilt);
    cv::Rodrigues(cv::Vec3d(0, 0, turn), R_turn);
    const cv::Matx33d R = R_tilt * R_turn;
    const double fraction = 0.45 + 0.35 * unit(rng);
    const double z = camera.K(0, 0) * sheet_w / (fraction * camera.width);
    double fu = 0.1 + 0.8 * unit(rng), fv = 0.1 + 0.8 * unit(rng);
    if (poses.size() % 2 == 1) {
      fu = fu < 0.5 ? 0.1 + 0.2 * unit(rng) : 0.7 + 0.2 * unit(rng);
      fv = fv < 0.5 ? 0.1 + 0.2 * unit(rng) : 0.7 + 0.2 * unit(rng);
    }
    const double u = camera.width * fu;
    const double v = camera.height * fv;
    const cv::Vec3d ray((u - camera.K(0, 2)) / camera.K(0, 0),
                        (v - camera.K(1, 2)) / camera.K(1, 1), 1);
    const cv::Vec3d p = ray * z - R * centre;
    std::vector<cv::Point2d> projected;
    cv::Vec3d rvec;
    cv::Rodrigues(R, rvec);
    cv::projectPoints(sheet, rvec, p, cv::Mat(camera.K), camera.distortion, projected);
    bool inside = true;
    for (const cv::Point2d& q : projected) {
      inside = inside && q.x > 8 && q.y > 8 && q.x < camera.width - 9 && q.y < camera.height - 9;
    }
    if (inside) poses.push_back({R, p});
  }
  return poses;
}

std::vector<CalibrationImage> RenderViews(const CameraModel& camera, const CheckerboardSpec& board,
                                          int count, uint32_t seed) {
  const BoardRenderer renderer(camera);
  std::vector<CalibrationImage> images;
  uint32_t n = 0;
  for (const Pose& pose : RandomPoses(camera, board, count, seed)) {
    images.push_back(
        {"view" + std::to_string(n),
         renderer.Render(board, pose.cam_R_board, pose.cam_p_board_mm, seed + 1000 + n)});
    ++n;
  }
  return images;
}

CameraModel DistortedCamera() {
  CameraModel camera = ReferenceCamera();
  // A typical small webcam lens: barrel distortion of a few pixels at the
  // corners, slight decentring.
  camera.distortion = (cv::Mat_<double>(1, 5) << -0.12, 0.09, 0.0008, -0.0006, 0.0);
  return camera;
}

// Largest distance over a 9 x 7 grid of image points between where the true
// and the estimated models put the same ray: the error that matters to a user.
double MaxProjectionDifferencePx(const CameraModel& truth, const CameraModel& estimate) {
  std::vector<cv::Point2d> px;
  for (int j = 0; j <= 6; ++j) {
    for (int i = 0; i <= 8; ++i) px.emplace_back(truth.width * i / 8.0, truth.height * j / 6.0);
  }
  std::vector<cv::Point2d> rays;
  cv::undistortPoints(
      px, rays, cv::Mat(truth.K), truth.distortion, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  std::vector<cv::Point3d> points;
  for (const cv::Point2d& r : rays) points.emplace_back(r.x, r.y, 1.0);
  std::vector<cv::Point2d> again;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(estimate.K),
                    estimate.distortion, again);
  double worst = 0;
  for (size_t k = 0; k < px.size(); ++k) worst = std::max(worst, cv::norm(px[k] - again[k]));
  return worst;
}

void PrintErrors(const char* what, const CameraModel& truth, const CalibrationResult& r) {
  std::printf(
      "[ measured ] %s: rms %.4f px, fx %+.4f%%, fy %+.4f%%, cx %+.3f px, cy %+.3f px, "
      "max projection difference %.3f px, k1 %.4f (true %.4f), k2 %.4f (true %.4f); "
      "1-sigma fx %.3f fy %.3f cx %.3f cy %.3f px\n",
      what, r.rms_px, 100 * (r.camera.K(0, 0) / truth.K(0, 0) - 1),
      100 * (r.camera.K(1, 1) / truth.K(1, 1) - 1), r.camera.K(0, 2) - truth.K(0, 2),
      r.camera.K(1, 2) - truth.K(1, 2), MaxProjectionDifferencePx(truth, r.camera),
      r.camera.distortion.at<double>(0), truth.distortion.at<double>(0),
      r.camera.distortion.at<double>(1), truth.distortion.at<double>(1), r.intrinsics_std_px[0],
      r.intrinsics_std_px[1], r.intrinsics_std_px[2], r.intrinsics_std_px[3]);
}

void ExpectIntrinsicsNear(const CameraModel& truth, const CameraModel& estimate,
                          double focal_fraction, double centre_px) {
  EXPECT_EQ(estimate.width, truth.width);
  EXPECT_EQ(estimate.height, truth.height);
  EXPECT_NEAR(estimate.K(0, 0), truth.K(0, 0), focal_fraction * truth.K(0, 0));
  EXPECT_NEAR(estimate.K(1, 1), truth.K(1, 1), focal_fraction * truth.K(1, 1));
  EXPECT_NEAR(estimate.K(0, 2), truth.K(0, 2), centre_px);
  EXPECT_NEAR(estimate.K(1, 2), truth.K(1, 2), centre_px);
  EXPECT_EQ(estimate.K(0, 1), 0.0);  // no skew is fitted
}

const CheckerboardSpec kBoard9x6{9, 6, 25.0};
const CheckerboardSpec kReferenceBoard{3, 3, 22.0};  // docs/method.md §5: 4 x 4 squares of 22 mm

TEST(CalibrateCameraTest, RecoversReferenceIntrinsicsWithoutDistortion) {
  const CameraModel truth = ReferenceCamera();
  const auto images = RenderViews(truth, kBoard9x6, 12, 1);
  CalibrationOptions options;
  options.distortion = DistortionModel::kNone;
  const CalibrationResult r = CalibrateFromCheckerboard(images, kBoard9x6, options);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  PrintErrors("9x6, no distortion, pinhole fit", truth, r);
  EXPECT_EQ(r.images_used, 12);
  EXPECT_LT(r.rms_px, 0.5);
  ExpectIntrinsicsNear(truth, r.camera, 0.005, 2.0);
  EXPECT_LT(MaxProjectionDifferencePx(truth, r.camera), 1.0);
  for (const ImageReport& image : r.images) {
    EXPECT_TRUE(image.used) << image.name << ": " << image.reject_reason;
    EXPECT_LT(image.rms_px, 0.5) << image.name;
    EXPECT_EQ(image.corners_px.size(), 54u);
  }
}

TEST(CalibrateCameraTest, RecoversIntrinsicsAndDistortion) {
  const CameraModel truth = DistortedCamera();
  const auto images = RenderViews(truth, kBoard9x6, 14, 2);
  const CalibrationResult r = CalibrateFromCheckerboard(images, kBoard9x6);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  PrintErrors("9x6, distorted, k1k2p1p2 fit", truth, r);
  EXPECT_EQ(r.images_used, 14);
  EXPECT_LT(r.rms_px, 0.5);
  ExpectIntrinsicsNear(truth, r.camera, 0.01, 2.0);
  EXPECT_NEAR(r.camera.distortion.at<double>(0), -0.12, 0.02);
  EXPECT_NEAR(r.camera.distortion.at<double>(1), 0.09, 0.06);
  EXPECT_EQ(r.camera.distortion.at<double>(4), 0.0);  // k3 held at 0 by default
  // Over the whole image, including its corners beyond the boards' reach,
  // where the fitted polynomial extrapolates (measured 1.9 px).
  EXPECT_LT(MaxProjectionDifferencePx(truth, r.camera), 2.5);

  // The pinhole model cannot explain these images: a clearly larger RMS.
  CalibrationOptions pinhole;
  pinhole.distortion = DistortionModel::kNone;
  pinhole.max_rms_px = 100;
  const CalibrationResult p = CalibrateFromCheckerboard(images, kBoard9x6, pinhole);
  ASSERT_EQ(p.status, CalibrationStatus::kOk) << p.message;
  std::printf("[ measured ] 9x6, distorted, pinhole fit: rms %.4f px\n", p.rms_px);
  EXPECT_GT(p.rms_px, 2 * r.rms_px);
}

TEST(CalibrateCameraTest, ReferenceBoardOfFourByFourSquares) {
  // The reference's small target: 9 corners per view, so each view constrains
  // the intrinsics much less than a 9x6 board does; 15 views.
  const CameraModel truth = ReferenceCamera();
  const auto images = RenderViews(truth, kReferenceBoard, 15, 3);
  CalibrationOptions options;
  options.distortion = DistortionModel::kNone;
  const CalibrationResult r = CalibrateFromCheckerboard(images, kReferenceBoard, options);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  PrintErrors("3x3 (reference board), no distortion, pinhole fit", truth, r);
  EXPECT_EQ(r.images_used, 15);
  EXPECT_LT(r.rms_px, 0.5);
  // The fit's own 1-sigma is about 6.5 px in f and 3.4 px in cx, cy here
  // (against 1 px and 0.5 px for the 9x6 board): allow 2 sigma.
  ExpectIntrinsicsNear(truth, r.camera, 0.015, 7.0);
  EXPECT_GT(r.intrinsics_std_px[2], 1.0);  // and the tool says it is weak
}

// An AprilTag grid (tag36h11) of 5 x 4 tags of 30 mm, 7.5 mm apart, on a white
// sheet, rendered with the same ray tracer. The poses come from RandomPoses for
// a stand-in checkerboard whose sheet the grid fills (pitch 37.5 mm, 3 x 2
// inner corners: sheet 225 x 187.5 mm); the grid's first corner then sits at
// (-1.5, -1.5) pitches of that board frame, a translation the fit absorbs.
const AprilGridSpec kGrid{5, 4, 30.0, 7.5, 0, 4};

// The 8 x 8 modules of a tag36h11 tag inside its white border (1 = dark), as
// libapriltag draws it.
cv::Mat TagModules(int id) {
  apriltag_family_t* family = tag36h11_create();
  image_u8_t* im = apriltag_to_image(family, uint32_t(id));
  const int start = (family->total_width - family->width_at_border) / 2,
            n = family->width_at_border;
  cv::Mat dark(n, n, CV_8UC1);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      dark.at<uchar>(r, c) = im->buf[(r + start) * im->stride + c + start] < 128;
  image_u8_destroy(im);
  tag36h11_destroy(family);
  return dark;
}

std::vector<CalibrationImage> RenderGridViews(const CameraModel& camera, const AprilGridSpec& grid,
                                              int count, uint32_t seed) {
  const double pitch = grid.tag_size_mm + grid.spacing_mm;
  const CheckerboardSpec sheet{grid.cols - 2, grid.rows - 2, pitch};
  std::vector<cv::Mat> bits;
  for (int i = 0; i < grid.cols * grid.rows; ++i) bits.push_back(TagModules(grid.first_id + i));
  auto shade = [&](const cv::Vec3d& b) {
    constexpr double kBackground = 70, kWhite = 215, kBlack = 25;
    if (b[2] == 0) return kBackground;
    const double x = b[0] / b[2], y = b[1] / b[2];
    if (x < -2 * pitch || y < -2 * pitch || x > (sheet.cols + 1) * pitch ||
        y > (sheet.rows + 1) * pitch) {
      return kBackground;
    }
    const double u = x + 1.5 * pitch, v = y + 1.5 * pitch;  // grid frame
    const int c = int(std::floor(u / pitch)), r = int(std::floor(v / pitch));
    if (c < 0 || r < 0 || c >= grid.cols || r >= grid.rows) return kWhite;
    const double du = u - c * pitch, dv = v - r * pitch;
    if (du >= grid.tag_size_mm || dv >= grid.tag_size_mm) return kWhite;
    const cv::Mat& m = bits[size_t(r * grid.cols + c)];
    const int bc = std::min(7, int(du / grid.tag_size_mm * 8)),
              br = std::min(7, int(dv / grid.tag_size_mm * 8));
    return m.at<uchar>(br, bc) ? kBlack : kWhite;
  };
  const BoardRenderer renderer(camera);
  std::vector<CalibrationImage> images;
  uint32_t n = 0;
  for (const Pose& pose : RandomPoses(camera, sheet, count, seed)) {
    images.push_back(
        {"grid" + std::to_string(n),
         renderer.RenderShaded(shade, pose.cam_R_board, pose.cam_p_board_mm, seed + 1000 + n)});
    ++n;
  }
  return images;
}

TEST(CalibrateCameraTest, AprilGridTagCornersAreThePrintedLayout) {
  const std::vector<cv::Point3f> first = AprilGridTagCorners(kGrid, 0);
  ASSERT_EQ(first.size(), 4u);
  EXPECT_EQ(first[0], cv::Point3f(0, 0, 0));
  EXPECT_EQ(first[2], cv::Point3f(30, 30, 0));
  const std::vector<cv::Point3f> seventh = AprilGridTagCorners(kGrid, 6);  // row 1, column 1
  EXPECT_EQ(seventh[0], cv::Point3f(37.5f, 37.5f, 0));
  EXPECT_EQ(seventh[1], cv::Point3f(67.5f, 37.5f, 0));
  EXPECT_EQ(seventh[3], cv::Point3f(37.5f, 67.5f, 0));
}

TEST(CalibrateCameraTest, RecoversIntrinsicsAndDistortionFromAnAprilGrid) {
  const CameraModel truth = DistortedCamera();
  const auto images = RenderGridViews(truth, kGrid, 12, 21);
  const CalibrationResult r = CalibrateFromAprilGrid(images, kGrid);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  PrintErrors("AprilTag grid 5x4, distorted, k1k2p1p2 fit", truth, r);
  EXPECT_GE(r.images_used, 11);
  EXPECT_LT(r.rms_px, 0.5);
  ExpectIntrinsicsNear(truth, r.camera, 0.01, 3.0);
  EXPECT_NEAR(r.camera.distortion.at<double>(0), -0.12, 0.03);
  EXPECT_LT(MaxProjectionDifferencePx(truth, r.camera), 3.0);
  for (const ImageReport& image : r.images) {
    if (!image.used) continue;
    EXPECT_EQ(image.corners_px.size() % 4, 0u);
    EXPECT_GE(image.corners_px.size(), 4u * 16) << image.name;  // most of the 20 tags
  }
}

TEST(CalibrateCameraTest, AprilGridRejectsImagesWithoutTagsAndBadSpecs) {
  auto images = RenderGridViews(ReferenceCamera(), kGrid, 3, 22);
  images.push_back({"blank", cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))});
  images.push_back({"unreadable", cv::Mat()});
  CalibrationOptions options;
  options.distortion = DistortionModel::kNone;
  const CalibrationResult r = CalibrateFromAprilGrid(images, kGrid, options);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  EXPECT_EQ(r.images_used, 3);
  EXPECT_FALSE(r.images[3].used);
  EXPECT_NE(r.images[3].reject_reason.find("0 grid tag(s) decoded"), std::string::npos)
      << r.images[3].reject_reason;
  EXPECT_EQ(r.images[4].reject_reason, "unreadable");
  // Tags of another id range are not this grid: nothing decodes.
  AprilGridSpec other = kGrid;
  other.first_id = 100;
  EXPECT_EQ(CalibrateFromAprilGrid(images, other, options).status,
            CalibrationStatus::kTooFewImages);
  AprilGridSpec bad = kGrid;
  bad.tag_size_mm = 0;
  EXPECT_THROW(CalibrateFromAprilGrid(images, bad), std::invalid_argument);
  bad = kGrid;
  bad.first_id = 580;  // beyond tag36h11's 587 ids
  EXPECT_THROW(CalibrateFromAprilGrid(images, bad), std::invalid_argument);
}

TEST(CalibrateCameraTest, ResultRoundTripsThroughTheCameraFile) {
  const CameraModel truth = DistortedCamera();
  const auto images = RenderViews(truth, kBoard9x6, 10, 4);
  const CalibrationResult r = CalibrateFromCheckerboard(images, kBoard9x6);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  char path[] = "/tmp/vsgrasp_calib_test_XXXXXX.yaml";
  const int fd = mkstemps(path, 5);
  ASSERT_GE(fd, 0);
  close(fd);
  SaveCameraFile(path, r.camera);
  const CameraModel loaded = LoadCameraFile(path);
  unlink(path);
  EXPECT_EQ(loaded.width, 640);
  EXPECT_EQ(loaded.height, 480);
  for (int i = 0; i < 9; ++i) EXPECT_DOUBLE_EQ(loaded.K(i / 3, i % 3), r.camera.K(i / 3, i % 3));
  ASSERT_EQ(loaded.distortion.total(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(loaded.distortion.at<double>(i), r.camera.distortion.at<double>(i));
  }
}

TEST(CalibrateCameraTest, RejectsBadImagesAndGoesOn) {
  const CameraModel truth = ReferenceCamera();
  auto images = RenderViews(truth, kBoard9x6, 5, 5);
  images.insert(images.begin() + 1, CalibrationImage{"missing", cv::Mat()});
  images.push_back({"blank", cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))});
  images.push_back({"small", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128))});
  images.push_back({"float", cv::Mat(480, 640, CV_32FC1, cv::Scalar(0.5))});
  const CalibrationResult r = CalibrateFromCheckerboard(images, kBoard9x6);
  ASSERT_EQ(r.status, CalibrationStatus::kOk) << r.message;
  EXPECT_EQ(r.images_used, 5);
  ASSERT_EQ(r.images.size(), 9u);
  EXPECT_EQ(r.images[1].name, "missing");
  EXPECT_FALSE(r.images[1].used);
  EXPECT_EQ(r.images[1].reject_reason, "unreadable");
  EXPECT_TRUE(r.images[2].used);
  EXPECT_EQ(r.images[6].reject_reason, "board of 9x6 inner corners not found");
  EXPECT_NE(r.images[7].reject_reason.find("differs from the first image's 640x480"),
            std::string::npos);
  EXPECT_FALSE(r.images[8].reject_reason.empty());
  EXPECT_FALSE(r.images[8].used);
}

TEST(CalibrateCameraTest, WrongBoardSizeIsNotFound) {
  const auto images = RenderViews(ReferenceCamera(), kBoard9x6, 3, 6);
  const CalibrationResult r = CalibrateFromCheckerboard(images, CheckerboardSpec{8, 6, 25.0});
  EXPECT_EQ(r.status, CalibrationStatus::kTooFewImages);
  EXPECT_EQ(r.images_used, 0);
}

TEST(CalibrateCameraTest, RefusesWithTooFewImages) {
  auto images = RenderViews(ReferenceCamera(), kBoard9x6, 2, 7);
  images.push_back({"blank", cv::Mat(480, 640, CV_8UC1, cv::Scalar(200))});
  const CalibrationResult r = CalibrateFromCheckerboard(images, kBoard9x6);
  EXPECT_EQ(r.status, CalibrationStatus::kTooFewImages);
  EXPECT_EQ(r.images_used, 2);
  EXPECT_NE(r.message.find("found in 2 image(s); at least 3"), std::string::npos) << r.message;
  EXPECT_FALSE(r.images[0].used);  // found, but nothing was fitted
  EXPECT_EQ(r.images[0].corners_px.size(), 54u);
  EXPECT_EQ(r.images[2].reject_reason, "board of 9x6 inner corners not found");
}

// A wide-angle lens whose barrel distortion no pinhole model explains.
CameraModel StronglyDistortedCamera() {
  CameraModel camera = ReferenceCamera();
  camera.distortion = (cv::Mat_<double>(1, 5) << -0.4, 0.2, 0.0, 0.0, 0.0);
  return camera;
}

TEST(CalibrateCameraTest, RefusesAboveTheRmsLimit) {
  const auto images = RenderViews(StronglyDistortedCamera(), kBoard9x6, 6, 8);
  CalibrationOptions options;
  options.distortion = DistortionModel::kNone;  // cannot explain the distortion
  options.max_rms_px = 0.5;  // 10 times what a fitting model leaves on these images
  const CalibrationResult r = CalibrateFromCheckerboard(images, kBoard9x6, options);
  EXPECT_EQ(r.status, CalibrationStatus::kRmsTooHigh);
  EXPECT_GT(r.rms_px, 0.5);
  EXPECT_NE(r.message.find("exceeds the limit of 0.5"), std::string::npos) << r.message;
  options.distortion = DistortionModel::kRadial2Tangential;
  const CalibrationResult fitted = CalibrateFromCheckerboard(images, kBoard9x6, options);
  EXPECT_EQ(fitted.status, CalibrationStatus::kOk) << fitted.message;
  EXPECT_LT(fitted.rms_px, 0.1);
}

TEST(CalibrateCameraTest, BadSpecThrows) {
  const std::vector<CalibrationImage> none;
  EXPECT_THROW(CalibrateFromCheckerboard(none, CheckerboardSpec{1, 6, 25}), std::invalid_argument);
  EXPECT_THROW(CalibrateFromCheckerboard(none, CheckerboardSpec{2, 2, 25}), std::invalid_argument);
  EXPECT_THROW(CalibrateFromCheckerboard(none, CheckerboardSpec{9, 6, 0}), std::invalid_argument);
  EXPECT_THROW(CalibrateFromCheckerboard(none, CheckerboardSpec{9, 6, NAN}), std::invalid_argument);
  CalibrationOptions options;
  options.min_images = 2;
  EXPECT_THROW(CalibrateFromCheckerboard(none, kBoard9x6, options), std::invalid_argument);
  options = {};
  options.max_rms_px = -1;
  EXPECT_THROW(CalibrateFromCheckerboard(none, kBoard9x6, options), std::invalid_argument);
}

// --- the command-line tool -------------------------------------------------

class CalibrateCameraCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char dir[] = "/tmp/vsgrasp_calib_cli_XXXXXX";
    ASSERT_NE(mkdtemp(dir), nullptr);
    dir_ = dir;
    const auto images = RenderViews(DistortedCamera(), kBoard9x6, 10, 9);
    for (size_t i = 0; i < images.size(); ++i) {
      const std::string path = dir_ + "/view" + std::to_string(i) + ".png";
      ASSERT_TRUE(cv::imwrite(path, images[i].image));
      paths_ += " " + path;
      if (i < 2) two_paths_ += " " + path;
    }
    std::ofstream(dir_ + "/not_an_image.png") << "hello";
  }
  static void TearDownTestSuite() {
    const std::string command = "rm -rf '" + dir_ + "'";
    ASSERT_EQ(std::system(command.c_str()), 0);
  }
  static bool Exists(const std::string& path) {
    struct stat st;
    return stat(path.c_str(), &st) == 0;
  }
  static int Lines(const std::string& text) {
    return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  }

  static std::string dir_, paths_, two_paths_;
};
std::string CalibrateCameraCliTest::dir_, CalibrateCameraCliTest::paths_,
    CalibrateCameraCliTest::two_paths_;

const char kTool[] = "vsgrasp-calibrate-camera";
const char kBoardArgs[] = "--board checkerboard --cols 9 --rows 6 --square-mm 25";

TEST_F(CalibrateCameraCliTest, CalibratesAndWritesTheCameraFile) {
  const std::string out = dir_ + "/camera.yaml";
  const auto r = test::RunTool(kTool, std::string(kBoardArgs) + " --out " + out + paths_ + " " +
                                          dir_ + "/missing.png " + dir_ + "/not_an_image.png");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["images_used"], 10);
  EXPECT_LT(summary["rms_px"].get<double>(), 0.5);
  EXPECT_EQ(summary["out"], out);
  ASSERT_EQ(summary["images_rejected"].size(), 2u);
  EXPECT_EQ(summary["images_rejected"][0]["image"], dir_ + "/missing.png");
  EXPECT_EQ(summary["images_rejected"][0]["reason"], "unreadable");
  EXPECT_EQ(summary["images_rejected"][1]["image"], dir_ + "/not_an_image.png");
  ASSERT_EQ(summary["K"].size(), 3u);
  ASSERT_EQ(summary["distortion"].size(), 5u);
  const CameraModel loaded = LoadCameraFile(out);
  const CameraModel truth = DistortedCamera();
  ExpectIntrinsicsNear(truth, loaded, 0.01, 2.0);
  EXPECT_DOUBLE_EQ(loaded.K(0, 0), summary["K"][0][0].get<double>());
  EXPECT_DOUBLE_EQ(loaded.distortion.at<double>(0), summary["distortion"][0].get<double>());
  EXPECT_LT(MaxProjectionDifferencePx(truth, loaded),
            3.0);  // 10 views: measured 2.3 px at the corners
}

TEST_F(CalibrateCameraCliTest, CalibratesFromAnAprilGrid) {
  const auto views = RenderGridViews(ReferenceCamera(), kGrid, 6, 31);
  std::string paths;
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string path = dir_ + "/grid" + std::to_string(i) + ".png";
    ASSERT_TRUE(cv::imwrite(path, views[i].image));
    paths += " " + path;
  }
  const std::string out = dir_ + "/grid_camera.yaml";
  const auto r = test::RunTool(
      kTool,
      "--board apriltag --cols 5 --rows 4 --tag-mm 30 --spacing-mm 7.5 --distortion none --out " +
          out + paths);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["images_used"], 6);
  EXPECT_LT(summary["rms_px"].get<double>(), 0.5);
  ExpectIntrinsicsNear(ReferenceCamera(), LoadCameraFile(out), 0.01, 3.0);
  // The wrong id range decodes no grid tag: refused.
  const auto wrong = test::RunTool(
      kTool,
      "--board apriltag --cols 5 --rows 4 --tag-mm 30 --spacing-mm 7.5 --first-id 200" + paths);
  EXPECT_EQ(wrong.exit_code, 1);
  const auto bad =
      test::RunTool(kTool, "--board apriltag --cols 30 --rows 20 --tag-mm 30 --spacing-mm 7.5" +
                               paths);  // 600 ids
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
}

TEST_F(CalibrateCameraCliTest, RefusesWithTooFewImagesAndWritesNothing) {
  const std::string out = dir_ + "/refused.yaml";
  const auto r = test::RunTool(kTool, std::string(kBoardArgs) + " --out " + out + two_paths_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(Exists(out));
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("at least 3"), std::string::npos) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["images_used"], 2);
  EXPECT_TRUE(summary["out"].is_null());
}

TEST_F(CalibrateCameraCliTest, RefusesAboveTheRmsLimit) {
  const std::string out = dir_ + "/rms.yaml";
  const auto r =
      test::RunTool(kTool, std::string(kBoardArgs) + " --max-rms-px 0.01 --out " + out + paths_);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_FALSE(Exists(out));
  EXPECT_NE(r.err.find("exceeds the limit"), std::string::npos) << r.err;
}

TEST_F(CalibrateCameraCliTest, BadArgumentsExit2WithOneLine) {
  const std::vector<std::string> bad = {
      "",                                           // nothing
      "--cols 9 --rows 6 --square-mm 25" + paths_,  // no --board
      "--board apriltag --cols 9 --rows 6 --square-mm 25" + paths_,
      "--board checkerboard --cols 9 --rows 6" + paths_,  // no square size
      "--board checkerboard --cols 9.5 --rows 6 --square-mm 25" + paths_,
      "--board checkerboard --cols 1 --rows 6 --square-mm 25" + paths_,
      "--board checkerboard --cols 9 --rows 6 --square-mm -3" + paths_,
      "--board checkerboard --cols 9 --rows 6 --square-mm 25x" + paths_,
      "--board checkerboard --cols 9 --rows 6 --square-mm 25 --max-rms-px 0" + paths_,
      "--board checkerboard --cols 9 --rows 6 --square-mm 25 --distortion fisheye" + paths_,
      "--board checkerboard --cols 9 --rows 6 --square-mm 25 --min-images 2" + paths_,
      std::string(kBoardArgs) + " --frobnicate" + paths_,
      std::string(kBoardArgs),             // no images
      std::string(kBoardArgs) + " --out",  // missing value
  };
  for (const std::string& args : bad) {
    const auto r = test::RunTool(kTool, args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(Lines(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find("vsgrasp-calibrate-camera: error:"), std::string::npos) << r.err;
  }
}

TEST_F(CalibrateCameraCliTest, UnwritableOutputExits2) {
  const auto r = test::RunTool(
      kTool, std::string(kBoardArgs) + " --out " + dir_ + "/no/such/dir/camera.yaml" + paths_);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
}

TEST_F(CalibrateCameraCliTest, HelpExits0) {
  const auto r = test::RunTool(kTool, "--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("usage: vsgrasp-calibrate-camera"), std::string::npos);
}

}  // namespace
}  // namespace vsgrasp
