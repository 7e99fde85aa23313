#pragma once

// The ring detector (docs/method.md §1, §5): finds the mark's blue annulus by colour,
// fits its two boundary ellipses, rejects blue things that are not the ring and
// flags rings cut by the image border. Per mark it reports both ellipses, m00
// (the ring region's pixel area, docs/method.md §4.1's feature), the image of the
// ring's true centre (ConcentricCirclesCentre, not the blob centroid) and its
// normalized coordinates through K.
//
// Pipeline:
//  1. colour: a Gaussian model in chromaticity (r, g) = (R, G) / (R + G + B),
//     which a change of light gain leaves unchanged, plus a minimum brightness
//     (the chromaticity of very dark pixels is noise). The Mahalanobis test is
//     precomputed into a 32 KiB look-up table over 5-bit-per-channel colours,
//     behind a vectorised pre-test (a chromaticity box containing every colour
//     the table accepts) that clears 16 pixels at a time, so the table is only
//     consulted near blue things.
//  2. 8-connected components of the mask as runs joined by union-find (work
//     proportional to the runs, not the pixels).
//  3. per large enough component: contours (outer boundary and holes); outer
//     ellipse fitted to the boundary points on the region's convex hull, inner
//     ellipse to the hole / inner-arc points near 0.8 of the outer one; both
//     refined by trimming outliers (occluders, border cuts).
//  4. checks: projective radius ratio near 0.8, concentricity, fill ratio, a
//     bright, non-blue hole, enough angular coverage of both boundaries.
//
// Detect never throws. Its buffers (mask, runs, contour and point lists) are
// kept in the detector and reused, but OpenCV's findContours and small per-frame
// vectors still allocate on the heap each call: it is a per-frame function of a
// perception process, not of the math core's allocation-free loops.

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/core/hal/intrin.hpp>
#include <vector>

#include "perception/ellipse.h"

namespace vsgrasp {

/// Gaussian colour model in chromaticity space (r, g) = (R, G) / (R + G + B).
struct RingColourModel {
  cv::Vec2d mean;
  cv::Matx22d covariance;

  /// The shipped default for the nominal ring blue sRGB (20, 60, 200) under light
  /// gain 0.5..1.5 (gain does not move chromaticity except through clipping,
  /// which moves the mean by ~0.01). The covariance is deliberately wider than
  /// the pure colour's spread: with the default threshold (3) the decision
  /// boundary lies near a 50 % mixture of ring blue and white paper, so the
  /// segmented boundary sits at the true edge rather than inside the ring.
  static RingColourModel Default();

  /// Fits the model to the pixels of `bgr` (CV_8UC3) where `mask` (CV_8U) is
  /// non-zero and R+G+B >= min_sum: sample mean and covariance, plus
  /// `edge_regularization`^2 I so mixed edge pixels still classify as ring (see
  /// Default). Throws std::invalid_argument with fewer than 20 usable pixels.
  static RingColourModel Fit(const cv::Mat& bgr, const cv::Mat& mask, int min_sum = 60,
                             double edge_regularization = 0.06);

  /// Squared Mahalanobis distance of a colour.
  double Mahalanobis2(double b, double g, double r) const;
};

/// Tuning knobs (plain fields, as AprilTag's detector has).
struct RingDetectorConfig {
  RingColourModel colour = RingColourModel::Default();
  double max_mahalanobis = 3.0;  // colour threshold (standard deviations)
  int min_intensity_sum = 60;    // R+G+B below this is never ring
  /// Colour test on a quarter of the pixels first (every other pixel of every
  /// other row), then at full resolution only in boxes around what it found,
  /// grown until every component in them is whole (RingDetector's
  /// SegmentCoarseToFine): the same components, m00 and fits as the full-frame
  /// mask, for about a third of its colour tests. last_mask() is then 0 outside
  /// the boxes. false: every pixel tested.
  bool coarse_to_fine_segmentation = true;

  int min_component_area_px = 40;  // smaller blue blobs are ignored
  double min_outer_semi_minor_px = 6;
  int max_candidates = 64;              // largest components examined per frame
  double min_bounding_box_fill = 0.08;  // component area / its bounding box area
  double max_bounding_box_fill = 0.55;
  int max_marks = 16;

  double expected_radius_ratio = 0.8;  // inner / outer (the mark's geometry)
  double max_radius_ratio_error = 0.06;
  double max_concentricity = 0.2;
  double min_fill_ratio = 0.55;  // m00 / area between the ellipses (occlusion lowers it)
  double max_fill_ratio = 1.25;
  double max_fit_rms_px = 1.5;      // plus 2% of the semi-minor axis
  int min_outer_coverage_bins = 9;  // of 16 angular sectors (occlusion, border)
  int min_inner_coverage_bins = 9;
  double min_hole_brightness_ratio = 1.5;  // bright part of the hole vs the ring
  double max_hole_blue_fraction = 0.25;

  /// Contour points are centres of the outermost (innermost) ring pixels; the
  /// edge is half a pixel beyond. Added to the outer, taken from the inner axes.
  double boundary_offset_px = 0.5;

  /// Intrinsics for the normalized coordinates.
  cv::Matx33d K = cv::Matx33d(816.09924, 0, 391.05409, 0, 800.56461, 221.07601, 0, 0, 1);
};

struct RingDetection {
  Ellipse outer;
  Ellipse inner;
  double m00 = 0;                 // pixel area of the ring region (px^2)
  cv::Point2d center_px;          // image of the ring's centre
  cv::Point2d center_normalized;  // K^-1 [u v 1], (x, y)
  bool border_cut = false;        // the outer ellipse leaves the image
  double radius_ratio = 0;        // measured inner/outer (projective invariant)
  double concentricity = 0;
  double fill_ratio = 0;
};

enum class RingDetectStatus { kOk, kBadImage };

class RingDetector {
 public:
  explicit RingDetector(const RingDetectorConfig& config = RingDetectorConfig());

  const RingDetectorConfig& config() const { return config_; }

  /// Finds rings in a CV_8UC3 BGR image; detections sorted by m00, largest
  /// first. Returns kBadImage (and no detections) for an empty image or another
  /// type. Never throws.
  RingDetectStatus Detect(const cv::Mat& bgr, std::vector<RingDetection>* detections);

  /// The segmentation mask of the last Detect (CV_8U, 255 = ring colour; with
  /// coarse_to_fine_segmentation, 0 outside the boxes it tested).
  const cv::Mat& last_mask() const { return mask_; }

  /// Wall time of the last Detect's stages (ms, steady clock), for profiling
  /// (tests/perception/pipeline_benchmark.cc).
  struct StageMs {
    double segment = 0;     // 1. colour segmentation
    double components = 0;  // 2. connected components
    double candidates = 0;  // 3-4. contours, ellipse fits, checks
  };
  const StageMs& last_stage_ms() const { return stage_ms_; }

 private:
  // A horizontal run of ring pixels [x0, x1] in row y, and its component.
  struct Run {
    int y, x0, x1, label;
  };
  struct Component {
    int area = 0, x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    double sum_x = 0, sum_y = 0;
    int first_run = 0, n_runs = 0;  // into run_order_
  };
  // The colour box that contains every colour the table accepts (1/64 units).
  struct PreTest {
    int s_min = 766, r_lo64 = 0, r_hi64 = 0, g_lo64 = 0, g_hi64 = 0;
  };

  void BuildLut();
#if CV_SIMD128
  void Classify16(const cv::v_uint8x16& b8, const cv::v_uint8x16& g8, const cv::v_uint8x16& r8,
                  std::uint8_t* mask) const;
#endif
  void SegmentRow(const std::uint8_t* bgr_row, int width, std::uint8_t* mask_row) const;
  void SegmentRowHalf(const std::uint8_t* bgr_row, int half_width,
                      std::uint8_t* half_mask_row) const;
  void SegmentCoarseToFine(const cv::Mat& bgr);
  void LabelRuns(const cv::Mat& mask);
  int FindRoot(int i);
  bool ComponentContains(int label, int x, int y) const;
  bool Examine(const cv::Mat& bgr, int label, const cv::Rect& box, int area, RingDetection* out);

  RingDetectorConfig config_;
  StageMs stage_ms_;
  std::vector<std::uint8_t> lut_;  // 32768 entries, index b5 << 10 | g5 << 5 | r5
  PreTest pre_;
  cv::Mat mask_, half_mask_, component_;
  std::vector<cv::Rect> boxes_, done_;  // SegmentCoarseToFine's full-resolution boxes
  std::vector<Run> runs_;
  std::vector<int> parent_, run_order_, count_scratch_, order_;
  std::vector<Component> components_;
  std::vector<std::vector<cv::Point>> contours_;
  std::vector<cv::Vec4i> hierarchy_;
  std::vector<cv::Point2f> outer_pts_, inner_pts_, work_pts_;
  std::vector<int> hull_idx_;
};

}  // namespace vsgrasp
