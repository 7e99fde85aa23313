#include "tools/calibrate_camera/calibrate_camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "controller/math/assert.h"

namespace vsgrasp {

std::vector<cv::Point3f> CheckerboardObjectPoints(const CheckerboardSpec& board) {
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<size_t>(board.cols) * board.rows);
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      points.emplace_back(static_cast<float>(c * board.square_mm),
                          static_cast<float>(r * board.square_mm), 0.0f);
    }
  }
  return points;
}

namespace {

int CalibrateFlags(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 |
             cv::CALIB_FIX_K3;
    case DistortionModel::kRadial2:
      return cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3;
    case DistortionModel::kRadial2Tangential:
      return cv::CALIB_FIX_K3;
    case DistortionModel::kRadial3Tangential:
      return 0;
  }
  VSGRASP_DEMAND(false);
  return 0;
}

// Half-size of the cornerSubPix search window. OpenCV's samples use a fixed
// 11 x 11 half-window, which spans neighbouring corners (and biases the
// result) once squares are smaller than about 22 px, and the reference's board
// is seen small; so the window follows the smallest spacing of the coarse
// corners: less than half of it, between 2 and 11 px.
int SubPixHalfWindow(const std::vector<cv::Point2f>& corners, const CheckerboardSpec& board) {
  double min_spacing = std::numeric_limits<double>::infinity();
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      const cv::Point2f& p = corners[r * board.cols + c];
      if (c + 1 < board.cols) min_spacing = std::min(min_spacing, cv::norm(corners[r * board.cols + c + 1] - p));
      if (r + 1 < board.rows) min_spacing = std::min(min_spacing, cv::norm(corners[(r + 1) * board.cols + c] - p));
    }
  }
  const int half = static_cast<int>(std::floor(0.4 * min_spacing));
  return std::clamp(half, 2, 11);
}

}  // namespace

CalibrationResult CalibrateFromCheckerboard(const std::vector<CalibrationImage>& images,
                                            const CheckerboardSpec& board,
                                            const CalibrationOptions& options) {
  // findChessboardCorners needs at least 2 inner corners each way; a board of
  // 3 x 3 inner corners (the reference's) is the smallest that gives a
  // homography with redundancy (9 points for 8 unknowns).
  VSGRASP_THROW_UNLESS(board.cols >= 2 && board.rows >= 2 && board.cols * board.rows >= 5);
  VSGRASP_THROW_UNLESS(std::isfinite(board.square_mm) && board.square_mm > 0);
  VSGRASP_THROW_UNLESS(options.min_images >= 3);
  VSGRASP_THROW_UNLESS(std::isfinite(options.max_rms_px) && options.max_rms_px > 0);

  CalibrationResult result;
  result.images.resize(images.size());
  const cv::Size pattern(board.cols, board.rows);
  cv::Size image_size;  // from the first readable image
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<size_t> used_index;

  for (size_t i = 0; i < images.size(); ++i) {
    ImageReport& report = result.images[i];
    report.name = images[i].name;
    const cv::Mat& image = images[i].image;
    if (image.empty()) {
      report.reject_reason = "unreadable";
      continue;
    }
    if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 &&
                                   image.channels() != 4)) {
      report.reject_reason = "not an 8-bit grey or colour image";
      continue;
    }
    if (image_size.empty()) image_size = image.size();
    if (image.size() != image_size) {
      report.reject_reason = "size " + std::to_string(image.cols) + "x" +
                             std::to_string(image.rows) + " differs from the first image's " +
                             std::to_string(image_size.width) + "x" +
                             std::to_string(image_size.height);
      continue;
    }
    cv::Mat grey;
    if (image.channels() == 1) {
      grey = image;
    } else {
      cv::cvtColor(image, grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    }
    std::vector<cv::Point2f> corners;
    const bool found = cv::findChessboardCorners(
        grey, pattern, corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (!found || corners.size() != static_cast<size_t>(board.cols * board.rows)) {
      report.reject_reason = "board of " + std::to_string(board.cols) + "x" +
                             std::to_string(board.rows) + " inner corners not found";
      continue;
    }
    const int half = SubPixHalfWindow(corners, board);
    cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    report.corners_px = corners;
    image_points.push_back(std::move(corners));
    used_index.push_back(i);
  }

  result.images_used = static_cast<int>(used_index.size());
  if (result.images_used < options.min_images) {
    result.status = CalibrationStatus::kTooFewImages;
    result.message = "the board was found in " + std::to_string(result.images_used) +
                     " image(s); at least " + std::to_string(options.min_images) +
                     " are needed";
    return result;
  }

  const std::vector<cv::Point3f> board_points = CheckerboardObjectPoints(board);
  const std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), board_points);
  cv::Mat K, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view_errors;
  const double rms = cv::calibrateCamera(
      object_points, image_points, image_size, K, distortion, rvecs, tvecs, std_intrinsics,
      std_extrinsics, per_view_errors,
      CalibrateFlags(options.distortion),
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));

  result.rms_px = rms;
  for (int i = 0; i < 4; ++i) result.intrinsics_std_px[i] = std_intrinsics.at<double>(i);
  result.camera.width = image_size.width;
  result.camera.height = image_size.height;
  result.camera.K = cv::Matx33d(K);
  distortion.reshape(1, 1).convertTo(result.camera.distortion, CV_64F);
  // calibrateCamera returns 5 coefficients for these flags; keep exactly the
  // five of the camera file's OpenCV order.
  VSGRASP_DEMAND(result.camera.distortion.cols >= 5);
  result.camera.distortion = result.camera.distortion.colRange(0, 5).clone();

  for (size_t k = 0; k < used_index.size(); ++k) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(board_points, rvecs[k], tvecs[k], K, distortion, projected);
    double sum_sq = 0;
    for (size_t j = 0; j < projected.size(); ++j) {
      const cv::Point2f d = projected[j] - image_points[k][j];
      sum_sq += d.x * d.x + d.y * d.y;
    }
    ImageReport& report = result.images[used_index[k]];
    report.used = true;
    report.rms_px = std::sqrt(sum_sq / static_cast<double>(projected.size()));
  }

  if (!std::isfinite(rms) || rms > options.max_rms_px) {
    result.status = CalibrationStatus::kRmsTooHigh;
    result.message = "reprojection RMS " + std::to_string(rms) + " px exceeds the limit of " +
                     std::to_string(options.max_rms_px) + " px";
    return result;
  }
  result.status = CalibrationStatus::kOk;
  return result;
}

}  // namespace vsgrasp
