#pragma once

// Homography estimation and the two-step homography pose method of docs/method.md §4.2:
//
//   * HomographyDlt     normalized DLT (Hartley) from N >= 4 correspondences;
//   * HomographyRansac  seeded, adaptive RANSAC over the DLT with a final refit;
//   * PlaneFromKnownMotion            step 1: the mark's plane from a known motion;
//   * PoseFromHomographyAndPlane      step 2: the camera pose from H and a known plane;
//   * PlaneFromMetricHomography       the plane from one view of a mark of known size;
//   * CamPrimeTCamFromArmMotion, BaseTEeStarFromCameraPose   the pose chain.
//
// Every function is pure, does not throw and does not allocate on the heap: bad
// input gives a HomographyStatus, never a NaN. Sizes that only a programming error
// can get wrong (two point sets of different length, a mask of the wrong size)
// are VSGRASP_DEMANDs.
//
// Homographies are named like transforms: b_H_a maps homogeneous image points of
// camera a to those of camera b, [x_b; 1] ~ b_H_a [x_a; 1].
//
// Plane convention (derived in homography.cc, it is the one docs/method.md's equations
// imply): a plane is {X : n^T X + d = 0} with n a unit normal pointing from the
// plane toward the camera and d > 0 its distance in cm. With b_T_a = [R t] and
// this convention the Euclidean homography is b_H_a ~ R - t n_a^T / d_a, exactly
// docs/method.md's "(R - t n^T / d)". (With the other common convention n^T X = d the
// sign of the t n^T term flips; see the tests.)
//
// Steps 1 and 2 need Euclidean homographies, i.e. from normalized image
// coordinates (K^-1 applied). The DLT and RANSAC accept either normalized or pixel
// coordinates; EuclideanHomographyFromPixelHomography converts.

#include <Eigen/Core>
#include <cstdint>

#include "common/math/rotation.h"

namespace vsgrasp {

enum class HomographyStatus {
  kOk = 0,
  kTooFewPoints,             ///< fewer than 4 correspondences (or than min_inliers)
  kNonFiniteInput,           ///< a NaN or infinity in the input
  kDegenerateConfiguration,  ///< points (nearly) collinear or coincident: H not unique
  kNoConsensus,              ///< RANSAC found no hypothesis with enough inliers
  kInvalidHomography,        ///< a given H is (nearly) singular or not finite
  kUnobservablePlane,        ///< step 1: no translation (pure rotation) or plane at infinity
  kInvalidPlane,             ///< step 2: normal not finite/non-zero or distance <= 0
};

/// A short English name of the status, for logs ("ok", "too few points", ...).
const char* ToString(HomographyStatus status);

/// 2xN image points, one correspondence per column. Accepts Eigen::Matrix2Xd and
/// Eigen::Map of contiguous (x, y) pairs without copying.
using ImagePoints = Eigen::Ref<const Eigen::Matrix2Xd>;
/// One flag per correspondence, true for inliers.
using InlierMask = Eigen::Array<bool, Eigen::Dynamic, 1>;

struct HomographyEstimate {
  HomographyStatus status = HomographyStatus::kTooFewPoints;
  /// points2 ~ H points1, ||H||_F = 1 and det(H) > 0; zero unless status is kOk.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
};

/// Normalized DLT (Hartley-Zisserman alg. 4.2): both point sets are moved to zero
/// centroid and mean distance sqrt(2), the 2N x 9 system is solved in that frame
/// and H is mapped back. Works for any N >= 4 with no size limit and no heap use
/// (see homography.cc for how A is reduced and why not A^T A). Collinear or
/// coincident points give kDegenerateConfiguration.
HomographyEstimate HomographyDlt(const ImagePoints& points1, const ImagePoints& points2);

/// As above, but only the correspondences with mask(i) true are used.
HomographyEstimate HomographyDlt(const ImagePoints& points1, const ImagePoints& points2,
                                 const Eigen::Ref<const InlierMask>& mask);

/// Transfer errors of one correspondence, in the units of the points:
/// forward = |x2 - h(H x1)|, backward = |x1 - h(H^-1 x2)| (h: dehomogenize).
/// The symmetric transfer error is sqrt((forward^2 + backward^2) / 2).
/// Returns +infinity if a point maps to infinity or H is singular.
double SymmetricTransferError(const Eigen::Matrix3d& H, const Eigen::Vector2d& point1,
                              const Eigen::Vector2d& point2);

struct RansacOptions {
  /// A correspondence is an inlier when its symmetric transfer error (above) is at
  /// most this, in the units of the points (pixels, or normalized coordinates:
  /// e.g. 2 px / focal length in px).
  double inlier_threshold = 2.0;
  /// Probability of drawing at least one all-inlier sample; sets the adaptive
  /// iteration count N = log(1 - p) / log(1 - w^4), w the best inlier ratio so far.
  double confidence = 0.999;
  int max_iterations = 2000;
  /// Fewer inliers than this gives kNoConsensus. A minimal sample always has 4, so
  /// the default asks for at least one more supporting point.
  int min_inliers = 5;
  /// Refits on the inliers (then re-classifies) at most this many times, stopping
  /// early when the inlier set no longer grows.
  int refit_rounds = 3;
  /// The RNG (std::mt19937_64) seed: equal seeds and inputs give equal results.
  std::uint64_t seed = 1;
};

struct RansacHomographyEstimate {
  HomographyStatus status = HomographyStatus::kTooFewPoints;
  /// points2 ~ H points1, ||H||_F = 1, det(H) > 0; zero unless status is kOk.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  int inlier_count = 0;
  /// Samples drawn (hypotheses scored), for diagnostics.
  int iterations = 0;
  /// RMS of the symmetric transfer error over the final inliers.
  double inlier_rms_error = 0.0;
};

/// RANSAC (MSAC scoring) over minimal 4-point fits, then the normalized DLT on the
/// inliers. `inliers` must have one entry per correspondence; it receives the
/// final inlier mask (all false unless status is kOk). Deterministic given
/// options.seed.
RansacHomographyEstimate HomographyRansac(const ImagePoints& points1, const ImagePoints& points2,
                                          const RansacOptions& options,
                                          Eigen::Ref<InlierMask> inliers);

/// K^-1 H_px K: the homography between normalized image coordinates from one
/// between pixel coordinates (same camera K for both images), ||.||_F = 1.
Eigen::Matrix3d EuclideanHomographyFromPixelHomography(const Eigen::Matrix3d& H_px,
                                                       const Eigen::Matrix3d& K);

/// The plane {X : normal^T X + distance_cm = 0}, normal unit and pointing from the
/// plane toward the camera, distance_cm > 0 (see the file comment).
struct Plane {
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();
  double distance_cm = 0.0;
};

struct PlaneFromMotionEstimate {
  HomographyStatus status = HomographyStatus::kInvalidHomography;
  Plane plane_in_cam;        ///< (n, d) in {c}
  Plane plane_in_cam_prime;  ///< (n', d') in {c'}: n' = R n, d' = d - n'^T t
  /// The scale in lambda H = R - t n^T / d for the H as given (its sign absorbs
  /// H's sign).
  double lambda = 0.0;
  /// |t| / d: how far the camera moved relative to the plane's distance. The plane
  /// is only as well determined as this is large compared with the noise of H.
  double baseline_ratio = 0.0;
  /// RMS residual of the nine equations (0 for a noiseless H).
  double residual_rms = 0.0;
};

/// docs/method.md §4.2 step 1. cam_prime_H_cam is the Euclidean homography from the image
/// at {c} to the image at {c'} (any scale and sign), cam_prime_T_cam the known
/// motion [R t] (cm). Solves r_j^T (lambda h_k) + (n_k/d) r_j^T t = delta_jk in
/// least squares for (lambda, n/d), then n' = R n, d' = d - n'^T t.
PlaneFromMotionEstimate PlaneFromKnownMotion(const Eigen::Matrix3d& cam_prime_H_cam,
                                             const Transform& cam_prime_T_cam);

/// The mark's plane in a camera frame from one view of it at known size:
/// cam_H_mark maps points of the mark's plane, (x, y) in cm in the mark's frame
/// (z = 0), to the camera's normalized image coordinates (any scale and sign).
/// It is H ~ [r1 r2 t] of cam_T_mark = [r1 r2 r3 t] (Zhang's planar pose), so
/// the plane through t with normal +-r1 x r2 follows without a second view.
/// docs/method.md §4.2 gets the plane from a known motion because the reference's mark
/// had no printed size; a mark whose payload carries its diameter needs no
/// motion, and none of the odometry a motion of the base would bring in.
/// kInvalidHomography for a singular or non-finite H, or one putting the mark
/// behind the camera.
struct PlaneFromViewEstimate {
  HomographyStatus status = HomographyStatus::kInvalidHomography;
  Plane plane_in_cam;
  /// |r1| and |r2| should be equal; their relative mismatch (0 noiseless).
  double column_norm_mismatch = 0.0;
};
PlaneFromViewEstimate PlaneFromMetricHomography(const Eigen::Matrix3d& cam_H_mark);

struct PoseFromHomographyEstimate {
  HomographyStatus status = HomographyStatus::kInvalidHomography;
  /// c*T_c': maps coordinates in {c'} to the desired camera frame {c*} (cm).
  Transform cam_star_T_cam_prime = Transform::Identity();
  /// The scale in alpha H = R - t n'^T / d' (H with ||H||_F = 1, det(H) > 0).
  double alpha = 0.0;
  /// |alpha r1| and |alpha r2| should both be 1; this is their largest deviation, a
  /// consistency measure of H with the given plane (0 for noiseless data).
  double row_norm_mismatch = 0.0;
};

/// docs/method.md §4.2 step 2. cam_star_H_cam_prime is the Euclidean homography from the
/// image at {c'} to the desired image (any scale and sign), plane_in_cam_prime the
/// plane from step 1.
PoseFromHomographyEstimate PoseFromHomographyAndPlane(const Eigen::Matrix3d& cam_star_H_cam_prime,
                                                      const Plane& plane_in_cam_prime);

/// R_k1 of docs/method.md §4.2 step 2: a rotation with R normal = e3 (normal must be
/// non-zero; it is normalized). About k1 = normal x e3 by acos(normal^T e3), and
/// RotX(pi) when normal = -e3 (k1 undefined).
Eigen::Matrix3d RotationTakingNormalToZ(const Eigen::Vector3d& normal);

/// c'T_c = (ET_c)^-1 (0T_E')^-1 0T_E ET_c (docs/method.md §4.2): the camera motion caused
/// by moving the end-effector from base_T_ee ({E}, image at {c}) to
/// base_T_ee_prime ({E'}, image at {c'}).
Transform CamPrimeTCamFromArmMotion(const Transform& base_T_ee, const Transform& base_T_ee_prime,
                                    const Transform& ee_T_cam);

/// 0T_E* = 0T_E' ET_c (c*T_c')^-1 (ET_c)^-1 (docs/method.md §4.2): the end-effector pose
/// that puts the camera at the desired pose {c*}.
Transform BaseTEeStarFromCameraPose(const Transform& base_T_ee_prime, const Transform& ee_T_cam,
                                    const Transform& cam_star_T_cam_prime);

}  // namespace vsgrasp
