#include "tools/calibrate_camera/calibrate_camera.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/base/assert.h"

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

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

void Fit(const std::vector<std::vector<cv::Point3f>>& object_points,
         const std::vector<std::vector<cv::Point2f>>& image_points,
         const std::vector<size_t>& used_index, const cv::Size& image_size,
         const CalibrationOptions& options, CalibrationResult* out);

// An input image as 8-bit grey, or false with the reason it is rejected.
// `image_size` is set by the first readable image; later ones must match it.
bool PrepareGrey(const cv::Mat& image, cv::Size* image_size, cv::Mat* grey,
                 std::string* reject_reason) {
  if (image.empty()) {
    *reject_reason = "unreadable";
    return false;
  }
  if (image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    *reject_reason = "not an 8-bit grey or colour image";
    return false;
  }
  if (image_size->empty()) *image_size = image.size();
  if (image.size() != *image_size) {
    *reject_reason = "size " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " differs from the first image's " + std::to_string(image_size->width) + "x" +
                     std::to_string(image_size->height);
    return false;
  }
  if (image.channels() == 1) {
    *grey = image.isContinuous() ? image : image.clone();
  } else {
    cv::cvtColor(image, *grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  }
  return true;
}

int CalibrateFlags(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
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
      if (c + 1 < board.cols)
        min_spacing = std::min(min_spacing, cv::norm(corners[r * board.cols + c + 1] - p));
      if (r + 1 < board.rows)
        min_spacing = std::min(min_spacing, cv::norm(corners[(r + 1) * board.cols + c] - p));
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
    cv::Mat grey;
    if (!PrepareGrey(images[i].image, &image_size, &grey, &report.reject_reason)) continue;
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
                     " image(s); at least " + std::to_string(options.min_images) + " are needed";
    return result;
  }

  const std::vector<cv::Point3f> board_points = CheckerboardObjectPoints(board);
  const std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), board_points);
  Fit(object_points, image_points, used_index, image_size, options, &result);
  return result;
}

namespace {

// Zhang's fit on the views' correspondences, per-image RMS, status.
void Fit(const std::vector<std::vector<cv::Point3f>>& object_points,
         const std::vector<std::vector<cv::Point2f>>& image_points,
         const std::vector<size_t>& used_index, const cv::Size& image_size,
         const CalibrationOptions& options, CalibrationResult* out) {
  CalibrationResult& result = *out;
  cv::Mat K, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view_errors;
  const double rms = cv::calibrateCamera(
      object_points, image_points, image_size, K, distortion, rvecs, tvecs, std_intrinsics,
      std_extrinsics, per_view_errors, CalibrateFlags(options.distortion),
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
    cv::projectPoints(object_points[k], rvecs[k], tvecs[k], K, distortion, projected);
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
    return;
  }
  result.status = CalibrationStatus::kOk;
}

}  // namespace

std::vector<cv::Point3f> AprilGridTagCorners(const AprilGridSpec& grid, int index) {
  const int r = index / grid.cols, c = index % grid.cols;
  const double pitch = grid.tag_size_mm + grid.spacing_mm;
  const float x = float(c * pitch), y = float(r * pitch), s = float(grid.tag_size_mm);
  return {{x, y, 0}, {x + s, y, 0}, {x + s, y + s, 0}, {x, y + s, 0}};
}

CalibrationResult CalibrateFromAprilGrid(const std::vector<CalibrationImage>& images,
                                         const AprilGridSpec& grid,
                                         const CalibrationOptions& options) {
  VSGRASP_THROW_UNLESS(grid.cols >= 1 && grid.rows >= 1 && grid.cols * grid.rows >= 2);
  VSGRASP_THROW_UNLESS(std::isfinite(grid.tag_size_mm) && grid.tag_size_mm > 0);
  VSGRASP_THROW_UNLESS(std::isfinite(grid.spacing_mm) && grid.spacing_mm >= 0);
  VSGRASP_THROW_UNLESS(grid.first_id >= 0 &&
                       grid.first_id + grid.cols * grid.rows <= 587);  // tag36h11 ids
  VSGRASP_THROW_UNLESS(grid.min_tags_per_image >= 2);
  VSGRASP_THROW_UNLESS(options.min_images >= 3);
  VSGRASP_THROW_UNLESS(std::isfinite(options.max_rms_px) && options.max_rms_px > 0);

  CalibrationResult result;
  result.images.resize(images.size());
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  // No bit errors: a wrong id would put four wrong correspondences into the fit.
  apriltag_detector_add_family_bits(detector, family, 0);
  detector->nthreads = 1;
  detector->quad_decimate = 1.0f;  // full resolution: corner accuracy matters here
  detector->quad_sigma = 0.0f;
  detector->refine_edges = true;
  const int n_tags = grid.cols * grid.rows;
  cv::Size image_size;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<size_t> used_index;
  for (size_t i = 0; i < images.size(); ++i) {
    ImageReport& report = result.images[i];
    report.name = images[i].name;
    cv::Mat grey;
    if (!PrepareGrey(images[i].image, &image_size, &grey, &report.reject_reason)) continue;
    image_u8_t im{grey.cols, grey.rows, int(grey.step[0]), grey.data};
    zarray_t* detections = apriltag_detector_detect(detector, &im);
    // Per tag index, its corners (a tag seen twice is ambiguous: dropped).
    std::vector<int> seen(size_t(n_tags), 0);
    std::vector<std::array<cv::Point2f, 4>> corners(static_cast<size_t>(n_tags));
    for (int k = 0; k < zarray_size(detections); ++k) {
      apriltag_detection_t* det;
      zarray_get(detections, k, &det);
      const int index = det->id - grid.first_id;
      if (det->hamming != 0 || index < 0 || index >= n_tags) continue;
      ++seen[size_t(index)];
      // libapriltag's p[] run BL, BR, TR, TL of the printed tag, in pixel
      // coordinates whose pixel centres are at +0.5; ours (OpenCV's) are at
      // integers.
      for (int j = 0; j < 4; ++j) {
        const double* q = det->p[3 - j];
        corners[size_t(index)][size_t(j)] = cv::Point2f(float(q[0] - 0.5), float(q[1] - 0.5));
      }
    }
    apriltag_detections_destroy(detections);
    std::vector<cv::Point2f> img;
    std::vector<cv::Point3f> obj;
    for (int t = 0; t < n_tags; ++t) {
      if (seen[size_t(t)] != 1) continue;
      const std::vector<cv::Point3f> board = AprilGridTagCorners(grid, t);
      for (int j = 0; j < 4; ++j) {
        img.push_back(corners[size_t(t)][size_t(j)]);
        obj.push_back(board[size_t(j)]);
      }
    }
    const int found = int(img.size() / 4);
    if (found < grid.min_tags_per_image) {
      report.reject_reason = std::to_string(found) + " grid tag(s) decoded, at least " +
                             std::to_string(grid.min_tags_per_image) + " needed";
      continue;
    }
    report.corners_px = img;
    image_points.push_back(std::move(img));
    object_points.push_back(std::move(obj));
    used_index.push_back(i);
  }
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);

  result.images_used = static_cast<int>(used_index.size());
  if (result.images_used < options.min_images) {
    result.status = CalibrationStatus::kTooFewImages;
    result.message = "the grid was found in " + std::to_string(result.images_used) +
                     " image(s); at least " + std::to_string(options.min_images) + " are needed";
    return result;
  }
  Fit(object_points, image_points, used_index, image_size, options, &result);
  return result;
}

}  // namespace vsgrasp
