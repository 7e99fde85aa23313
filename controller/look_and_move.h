#pragma once

// The look-and-move computation of docs/method.md §4.2 behind an interface, so the
// phase machine can be tested with a fake and run with the homography method
// (HomographyLookAndMove, on common/math/homography.h).
//
// Correspondences are identified mark points (mark_point_t ids): the same id in
// two images is the same physical point, so no matching step is needed (the
// project's default). With use_ransac, RANSAC over those correspondences
// rejects outliers (the reference matched unordered corners by RANSAC; matching
// corners without identities needs descriptors, which perception does not send,
// so that part of the reference's option is not implemented here).

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "common/math/homography.h"
#include "common/math/rotation.h"
#include "controller/controller_io.h"

namespace vsgrasp {

/// Up to kMaxMarkPoints pairs of normalized image points, from = a, to = b.
struct Correspondences {
  int count = 0;
  std::array<Eigen::Vector2d, kMaxMarkPoints> from{};
  std::array<Eigen::Vector2d, kMaxMarkPoints> to{};

  void Clear() { count = 0; }
  bool Add(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    if (count >= kMaxMarkPoints) return false;
    from[count] = a;
    to[count] = b;
    ++count;
    return true;
  }
};

enum class LookStatus : std::uint8_t {
  kOk = 0,
  kTooFewPoints,  ///< fewer than 4 correspondences
  kHomographyFailed,
  kPlaneFailed,  ///< step 1 failed (no baseline, bad H)
  kPoseFailed,   ///< step 2 failed
};
const char* ToString(LookStatus status);

class LookAndMoveSolver {
 public:
  virtual ~LookAndMoveSolver() = default;

  /// docs/method.md §4.2 step 1: the mark's plane in {c'} from points at {c} (from) and
  /// {c'} (to) and the known motion c'T_c.
  virtual LookStatus EstimatePlane(const Correspondences& cam_to_cam_prime,
                                   const Transform& cam_prime_T_cam, Plane* plane_in_cam_prime) = 0;

  /// docs/method.md §4.2 step 2: c*T_c' from points at {c'} (from) and the desired image
  /// (to), and the plane in {c'}.
  virtual LookStatus EstimatePose(const Correspondences& cam_prime_to_desired,
                                  const Plane& plane_in_cam_prime,
                                  Transform* cam_star_T_cam_prime) = 0;
};

struct HomographyLookAndMoveOptions {
  bool use_ransac = false;
  /// Threshold in normalized units: 2 px at f = 800 px.
  RansacOptions ransac = [] {
    RansacOptions o;
    o.inlier_threshold = 2.0 / 800.0;
    return o;
  }();
};

/// docs/method.md §4.2 on common/math/homography.h: DLT (or RANSAC) homographies of
/// normalized points, PlaneFromKnownMotion, PoseFromHomographyAndPlane.
class HomographyLookAndMove final : public LookAndMoveSolver {
 public:
  explicit HomographyLookAndMove(const HomographyLookAndMoveOptions& options = {})
      : options_(options) {}

  LookStatus EstimatePlane(const Correspondences& cam_to_cam_prime,
                           const Transform& cam_prime_T_cam, Plane* plane_in_cam_prime) override;
  LookStatus EstimatePose(const Correspondences& cam_prime_to_desired,
                          const Plane& plane_in_cam_prime,
                          Transform* cam_star_T_cam_prime) override;

  /// The homography status of the last failure (diagnostics).
  HomographyStatus last_homography_status() const { return last_status_; }

 private:
  LookStatus Fit(const Correspondences& c, Eigen::Matrix3d* H);

  HomographyLookAndMoveOptions options_;
  HomographyStatus last_status_ = HomographyStatus::kOk;
  // Storage for the RANSAC inlier mask, sized once so the solver never
  // allocates per call.
  InlierMask mask_ = InlierMask::Constant(kMaxMarkPoints, false);
};

/// The plane {n^T X + d = 0} of frame a, expressed in frame b: n_b = R n_a,
/// d_b = d_a - n_b^T t for b_T_a = [R t] (the same rule docs/method.md's step 1 uses
/// for n', d').
Plane TransformPlane(const Transform& b_T_a, const Plane& plane_in_a);

}  // namespace vsgrasp
