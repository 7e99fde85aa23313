#pragma once

// The hand-eye methods OpenCV implements (cv::calibrateHandEye: Tsai, Park,
// Horaud, Andreff, Daniilidis), and the side-by-side comparison of every method
// that picks the project's answer. Kept apart from common/math so that the math
// core links Eigen only; the tools that compare methods link this target.
// Not a per-cycle function: allocates and throws as common/math/handeye.h says.

#include <array>
#include <string>
#include <vector>

#include "common/math/handeye.h"

namespace vsgrasp {

/// Every method, in the order CalibrateHandEye reports them.
inline constexpr std::array<HandEyeMethod, 7> kAllHandEyeMethods = {
    HandEyeMethod::kKronecker, HandEyeMethod::kTsai,    HandEyeMethod::kPark,
    HandEyeMethod::kHoraud,    HandEyeMethod::kAndreff, HandEyeMethod::kDaniilidis,
    HandEyeMethod::kRefined};

/// One method's answer. A method that failed (OpenCV threw, or a non-finite
/// result) has ok = false and says why in `error`.
struct HandEyeSolution {
  HandEyeMethod method = HandEyeMethod::kKronecker;
  bool ok = false;
  std::string error;
  Transform ee_T_cam = Transform::Identity();
  HandEyeResidual residual;
};

struct HandEyeResult {
  /// The project's answer, chosen by this rule: the refined solution, which is the
  /// maximum-likelihood estimate under the camera-noise model and, started from
  /// the best linear answer, fits the data at least as well as it. If the
  /// refinement failed, the linear method whose answer fits best (lowest
  /// refinement cost) instead.
  Transform ee_T_cam = Transform::Identity();
  HandEyeMethod method = HandEyeMethod::kRefined;
  HandEyeResidual residual;
  /// The fixed target's pose in the base frame, estimated with the answer.
  Transform base_T_target = Transform::Identity();
  /// Every method in kAllHandEyeMethods order.
  std::vector<HandEyeSolution> solutions;
};

/// cv::calibrateHandEye with `method` (kTsai .. kDaniilidis) on the same poses.
/// Validates the poses; throws std::runtime_error if OpenCV fails or returns a
/// non-finite answer, std::invalid_argument for kKronecker/kRefined.
Transform SolveHandEyeOpenCv(const std::vector<HandEyePose>& poses, HandEyeMethod method);

/// Runs every method and picks the answer (see HandEyeResult::ee_T_cam).
/// Throws std::invalid_argument for bad poses or options.
HandEyeResult CalibrateHandEye(const std::vector<HandEyePose>& poses,
                               const HandEyeOptions& options = {});

}  // namespace vsgrasp
