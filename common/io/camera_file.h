#pragma once

// The camera file every vsgrasp tool reads with --camera: OpenCV FileStorage
// YAML (or JSON) as OpenCV's own calibration tools write it:
//
//   %YAML:1.0
//   image_width: 640
//   image_height: 480
//   camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
//   distortion_coefficients: !!opencv-matrix {rows: 1, cols: 5, dt: d, data: [k1, k2, p1, p2, k3]}
//
// The reference camera of docs/method.md §5 is ReferenceCamera(); the simulator's
// camera matches it exactly.

#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace vsgrasp {

struct CameraModel {
  int width = 0;  // pixels
  int height = 0;
  cv::Matx33d K;                                      // pixels
  cv::Mat distortion = cv::Mat::zeros(1, 5, CV_64F);  // OpenCV order; 1xN, N in {0,4,5,8,12,14}
};

/// docs/method.md §5: 640x480, K = [816.09924 0 391.05409; 0 800.56461 221.07601; 0 0 1],
/// no distortion.
CameraModel ReferenceCamera();

/// Reads a camera file. Throws std::runtime_error naming the file and the
/// problem (unreadable, missing key, K not a 3x3 upper-triangular pinhole matrix
/// with positive focal lengths, sizes not positive, non-finite values).
CameraModel LoadCameraFile(const std::string& path);

/// Writes a camera file in the format above. Throws std::runtime_error.
void SaveCameraFile(const std::string& path, const CameraModel& camera);

}  // namespace vsgrasp
