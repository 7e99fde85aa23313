#pragma once

// Hand-eye calibration of the eye-in-hand camera (docs/method.md §3): finds X = ee_T_cam
// (docs/method.md's ET_c) from known arm poses base_T_ee_i (0T_Ei, forward kinematics) and
// the camera's pose of a fixed target in each image, cam_T_target_i (ciT_o).
//
// Derivation (checked against docs/method.md §3, which it confirms). The target is fixed
// in the base frame, so for the reference pose {E},{c} and any pose {Ei},{ci}:
//   base_T_ee X cam_T_target = base_T_ee_i X cam_T_target_i
//   => X = A_i X B_i  with  A_i = EiT_E = (0T_Ei)^-1 0T_E,  B_i = cT_ci = cT_o (ciT_o)^-1.
// Splitting A_i X B_i = X into blocks gives docs/method.md's
//   RA_i R RB_i = R,   RA_i R tB_i + RA_i t + tA_i = t.
//
// Methods compared on the same input:
//   kronecker   docs/method.md §3 exactly: stacked kron(RA_i, RB_i^T) - I on the row-stacked
//               vec(R), smallest right singular vector, then least-squares t.
//   tsai, park, horaud, andreff, daniilidis   cv::calibrateHandEye (OpenCV 4.6), in
//               common/handeye_opencv/handeye_opencv.h, which also runs them all
//               side by side (CalibrateHandEye); this library links Eigen only.
//   refined     maximum-likelihood refinement of X together with the target pose
//               base_T_target (Levenberg-Marquardt), started from the linear
//               solution that fits the data best. This is the project's answer.
//
// Not a per-cycle function: it allocates and may throw std::invalid_argument for
// bad input (too few poses, parallel rotation axes, non-finite or non-rigid poses).

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "common/math/rotation.h"

namespace vsgrasp {

/// One calibration image: where the arm put the end-effector and where the camera
/// saw the target. Translations in cm.
struct HandEyePose {
  Transform base_T_ee;     ///< 0T_Ei, from the arm's forward kinematics.
  Transform cam_T_target;  ///< ciT_o, from the camera's pose estimate of the target.
};

enum class HandEyeMethod { kKronecker, kTsai, kPark, kHoraud, kAndreff, kDaniilidis, kRefined };

/// "kronecker", "tsai", "park", "horaud", "andreff", "daniilidis", "refined".
const char* HandEyeMethodName(HandEyeMethod method);

/// How well an ee_T_cam explains the data, over ALL pose pairs i < j (so the
/// figure does not depend on which pose is listed first). For each pair,
/// A = EjT_Ei, B = ciT_cj and A X B should equal X:
///   rotation_rad   RMS of the geodesic angle between RA R RB and R,
///   translation_cm RMS of |RA R tB + RA t + tA - t|.
struct HandEyeResidual {
  double rotation_rad = 0.0;
  double translation_cm = 0.0;
};

struct HandEyeOptions {
  /// Expected noise (1 sigma, per axis) of the camera's target pose. The refinement
  /// weights rotation and translation residuals by these; only their ratio matters
  /// for the answer. Defaults: a checkerboard pose at 30-60 cm.
  double camera_rotation_sigma_rad = 0.002;
  double camera_translation_sigma_cm = 0.5;
  /// Upper bound on the refinement's residual evaluations (it typically needs 5-10).
  int max_refinement_evaluations = 200;
};

/// A motion of docs/method.md §3: A = EiT_E and B = cT_ci, with A X B = X.
struct HandEyeMotion {
  Transform A;
  Transform B;
};

/// The motion from `reference` (docs/method.md's {E},{c}) to `other` ({Ei},{ci}).
HandEyeMotion HandEyeMotionBetween(const HandEyePose& reference, const HandEyePose& other);

/// docs/method.md §3's pairing: pose 0 with each of poses 1..n-1 (n-1 motions).
std::vector<HandEyeMotion> HandEyeReferenceMotions(const std::vector<HandEyePose>& poses);

/// Throws std::invalid_argument with a one-line message unless: at least 3 poses;
/// every pose finite and rigid (orthonormal rotation, det +1, to 1e-6); and at least
/// two motions from pose 0 that rotate the arm by >= kHandEyeMinMotionRad about
/// axes at least kHandEyeMinAxisSeparationRad apart (with parallel axes the
/// camera's offset along the axis is unobservable, and the Kronecker null space is
/// not one-dimensional).
void ValidateHandEyePoses(const std::vector<HandEyePose>& poses);
inline constexpr double kHandEyeMinMotionRad = 1.0 * M_PI / 180.0;
inline constexpr double kHandEyeMinAxisSeparationRad = 2.0 * M_PI / 180.0;

/// Row-stacked vec of docs/method.md §3: (M00, M01, M02, M10, ..., M22). Eigen stores
/// matrices column-major, so this is NOT Eigen::Map<Vector9d>(M.data()).
Eigen::Matrix<double, 9, 1> RowStackedVec(const Eigen::Matrix3d& M);
Eigen::Matrix3d MatrixFromRowStackedVec(const Eigen::Matrix<double, 9, 1>& v);

/// docs/method.md §3's block H = kron(RA, RB^T) - I: H RowStackedVec(X) =
/// RowStackedVec(RA X RB - X) for every 3x3 X.
Eigen::Matrix<double, 9, 9> HandEyeKroneckerBlock(const Eigen::Matrix3d& RA,
                                                  const Eigen::Matrix3d& RB);

/// docs/method.md §3's linear method. Validates the poses (throws as above).
Transform SolveHandEyeKronecker(const std::vector<HandEyePose>& poses);

/// Maximum-likelihood refinement, started from `initial_ee_T_cam`. Unknowns: X and
/// Y = base_T_target (12 parameters). Model: cam_T_target_i = X^-1 base_T_ee_i^-1 Y,
/// the arm poses exact. Residuals per pose: Log(R_pred R_meas^T) / sigma_rot and
/// (t_pred - t_meas) / sigma_t, in the camera frame. Minimized by Eigen's
/// Levenberg-Marquardt. Using every pose against one Y (instead of the pairwise
/// A X B = X residuals, which share each pose's noise among many pairs) is what
/// makes it the maximum-likelihood estimate when the camera poses carry
/// independent Gaussian noise. Writes the estimated Y to `base_T_target` if given.
/// Throws std::runtime_error if the optimizer returns a non-finite answer.
Transform RefineHandEye(const std::vector<HandEyePose>& poses, const Transform& initial_ee_T_cam,
                        const HandEyeOptions& options = {}, Transform* base_T_target = nullptr);

/// The refinement's cost (sum of squared weighted residuals) of `ee_T_cam`, with
/// base_T_target fitted to it in closed form (rotation: chordal mean projected onto
/// SO(3); translation: exact least squares). Writes that target pose if asked.
double HandEyeRefinementCost(const std::vector<HandEyePose>& poses, const Transform& ee_T_cam,
                             const HandEyeOptions& options = {},
                             Transform* base_T_target = nullptr);

/// Throws std::invalid_argument unless the sigmas are finite and positive and
/// max_refinement_evaluations >= 1.
void ValidateHandEyeOptions(const HandEyeOptions& options);

/// The pairwise residual defined at HandEyeResidual.
HandEyeResidual ComputeHandEyeResidual(const std::vector<HandEyePose>& poses,
                                       const Transform& ee_T_cam);

}  // namespace vsgrasp
