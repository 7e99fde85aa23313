#pragma once

// Camera intrinsics and lens distortion from images of a planar checkerboard
// (or of an AprilTag grid, CalibrateFromAprilGrid below, same fit):
// Zhang's method as OpenCV implements it (docs/method.md §5: "Intrinsics from Zhang's
// calibration"; the reference's target is 4 x 4 squares of 22 mm, i.e. 3 x 3
// inner corners). Corners come from cv::findChessboardCorners refined with
// cv::cornerSubPix; cv::calibrateCamera fits K and the distortion
// coefficients. The result is a CameraModel for SaveCameraFile, the file every
// tool reads with --camera.
//
// A library function with no file I/O, so it is tested on synthesized images;
// vsgrasp-calibrate-camera is a thin shell over it.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/io/camera_file.h"

namespace vsgrasp {

/// The calibration target. cols x rows counts INNER corners (where four
/// squares meet), as OpenCV does: a board of 4 x 4 squares has 3 x 3.
struct CheckerboardSpec {
  int cols = 0;            // inner corners along a board row (the board's x)
  int rows = 0;            // inner corners along a board column (the board's y)
  double square_mm = 0.0;  // side of one square
};

/// Which distortion coefficients are fitted (the others are held at 0).
/// k3 is off by default: with few, small boards it is poorly conditioned and
/// trades off against k1/k2 (OpenCV's own documentation advises fixing it
/// unless the lens is very wide).
enum class DistortionModel {
  kNone,               // pinhole only
  kRadial2,            // k1, k2
  kRadial2Tangential,  // k1, k2, p1, p2 (default)
  kRadial3Tangential,  // k1, k2, p1, p2, k3
};

struct CalibrationOptions {
  DistortionModel distortion = DistortionModel::kRadial2Tangential;
  int min_images = 3;       // Zhang: 3 views of a plane fix 5 intrinsics (skew is not fitted)
  double max_rms_px = 1.0;  // above this the calibration is refused
};

/// One input image. An empty `image` means it could not be read; it is
/// reported as rejected, not fatal. Colour or grey, 8-bit.
struct CalibrationImage {
  std::string name;  // used in the report only
  cv::Mat image;
};

struct ImageReport {
  std::string name;
  bool used = false;
  std::string reject_reason;            // empty when used
  std::vector<cv::Point2f> corners_px;  // refined corners, board order (when found)
  double rms_px = 0.0;                  // reprojection RMS of this image (when used)
};

enum class CalibrationStatus {
  kOk,
  kTooFewImages,  // fewer than min_images showed the board: nothing fitted
  kRmsTooHigh,    // fitted, but the RMS exceeds max_rms_px: do not use `camera`
};

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::kTooFewImages;
  std::string message;  // why, when status != kOk
  CameraModel camera;   // valid when a fit was made (kOk or kRmsTooHigh)
  double rms_px = 0.0;  // over all corners of all used images
  // One standard deviation of fx, fy, cx, cy (px) from the fit's covariance
  // (calibrateCamera's stdDeviationsIntrinsics, with the residual as noise):
  // how well these views determine the intrinsics.
  cv::Vec4d intrinsics_std_px;
  int images_used = 0;
  std::vector<ImageReport> images;  // one per input, in input order
};

/// Finds the board in every image, calibrates from those where it was found
/// and reports per-image and overall reprojection errors. All usable images
/// must have the size of the first readable one; others are rejected.
/// Throws std::invalid_argument (via VSGRASP_THROW_UNLESS) for a bad board
/// spec or options; never for a bad image.
CalibrationResult CalibrateFromCheckerboard(const std::vector<CalibrationImage>& images,
                                            const CheckerboardSpec& board,
                                            const CalibrationOptions& options = {});

/// An AprilTag grid board (tag36h11, as the perception's AprilTag variant
/// uses): cols x rows tags, row by row from the top left as printed, ids
/// first_id, first_id + 1, ...; tag_size_mm is the side of a tag's black
/// border square (AprilTag's "tag size"), spacing_mm the white gap between
/// neighbouring tags. Every tag gives its four outer corners, so a view that
/// shows only part of the board (or has some tags occluded) still counts.
struct AprilGridSpec {
  int cols = 0;
  int rows = 0;
  double tag_size_mm = 0.0;
  double spacing_mm = 0.0;
  int first_id = 0;
  int min_tags_per_image = 4;  // fewer decoded tags: the image is rejected
};

/// As CalibrateFromCheckerboard, with corners from libapriltag (tag36h11, no
/// bit errors accepted, edge refinement on, full resolution) and their
/// board-frame positions from the tag ids. ImageReport::corners_px holds the
/// corners of the decoded tags in order of id, four per tag (TL, TR, BR, BL
/// as printed). Throws std::invalid_argument for a bad grid spec.
CalibrationResult CalibrateFromAprilGrid(const std::vector<CalibrationImage>& images,
                                         const AprilGridSpec& grid,
                                         const CalibrationOptions& options = {});

/// Board-frame corners (mm, z = 0; x right, y down as printed, origin at the
/// first tag's top-left corner) of the grid's tag `index` (0 = first_id):
/// TL, TR, BR, BL.
std::vector<cv::Point3f> AprilGridTagCorners(const AprilGridSpec& grid, int index);

/// Board-frame coordinates (mm, z = 0) of the inner corners in the order
/// findChessboardCorners reports them: row by row, x fastest.
std::vector<cv::Point3f> CheckerboardObjectPoints(const CheckerboardSpec& board);

}  // namespace vsgrasp
