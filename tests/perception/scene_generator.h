#pragma once

// Synthetic test scenes for the perception tests and benchmarks:
// marks rendered by common/mark/mark.h, warped into cluttered 640x480 images
// through the homography of a camera pose, with ground truth. Seeded and
// deterministic: the same options and seed give the same image, bit for bit.
//
// Imaging model: the scene is drawn at 2x resolution and area-averaged down
// (a camera integrates over its pixel), then light gain, Gaussian blur,
// Gaussian noise and JPEG compression are applied in that order.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "perception/ellipse.h"

namespace vsgrasp::test {

/// docs/method.md §5 intrinsics.
cv::Matx33d ReferenceCameraK();

struct SceneOptions {
  int width = 640;
  int height = 480;
  cv::Matx33d K = ReferenceCameraK();
  int min_marks = 1;
  int max_marks = 3;
  double min_diameter_px = 40;  // apparent outer diameter (major axis), sampled log-uniformly
  double max_diameter_px = 400;
  double max_tilt_rad = 60.0 * M_PI / 180.0;  // angle between mark normal and line of sight
  double border_cut_probability = 0.1;        // a mark placed across the image border
  double occlusion_probability = 0.3;         // an occluder over part of a mark's ring
  double max_occluded_fraction = 0.25;        // of the ring's area
  double distractor_probability = 0.8;        // per kind: blue box, towel, disk, wrong hoop
  double min_gain = 0.5, max_gain = 1.5;
  double max_blur_sigma_px = 1.2;
  double max_noise_sigma = 4.0;  // grey levels
  double jpeg_probability = 0.7;
  int min_jpeg_quality = 50, max_jpeg_quality = 95;
};

struct SceneMark {
  std::string payload_text;
  double diameter_mm = 0;
  Eigen::Matrix3d image_H_plane;    // mark-plane mm -> image pixels
  cv::Point2d center_px;            // projection of the ring centre
  Ellipse outer, inner;             // images of the ring's two circles
  double apparent_diameter_px = 0;  // 2 * outer major semi-axis
  double tilt_rad = 0;
  bool border_cut = false;       // the outer ellipse is not wholly inside the image
  double occluded_fraction = 0;  // of the ring's pixels
  /// Of the QR symbol's square (0.5 D side): the occluder is placed and sized by
  /// the ring it covers, but a bar across the ring often reaches the code too.
  double code_occluded_fraction = 0;
  double visible_fraction = 1;  // ring pixels inside the image and not occluded
};

struct Scene {
  cv::Mat image;  // CV_8UC3, BGR
  std::vector<SceneMark> marks;
  double gain = 1, blur_sigma = 0, noise_sigma = 0;
  int jpeg_quality = 0;  // 0 = no JPEG
  int distractors = 0;   // number of blue non-mark objects drawn
};

/// Draws one scene. Deterministic in (options, seed).
Scene GenerateScene(const SceneOptions& options, std::uint64_t seed);

/// A random valid canonical payload (for the marks' QR codes).
std::string RandomPayload(std::uint64_t seed);

}  // namespace vsgrasp::test
