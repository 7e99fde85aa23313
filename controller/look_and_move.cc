#include "controller/look_and_move.h"

namespace vsgrasp {

const char* ToString(LookStatus status) {
  switch (status) {
    case LookStatus::kOk:
      return "ok";
    case LookStatus::kTooFewPoints:
      return "too_few_points";
    case LookStatus::kHomographyFailed:
      return "homography_failed";
    case LookStatus::kPlaneFailed:
      return "plane_failed";
    case LookStatus::kPoseFailed:
      return "pose_failed";
  }
  return "unknown";
}

LookStatus HomographyLookAndMove::Fit(const Correspondences& c, Eigen::Matrix3d* H) {
  if (c.count < 4) return LookStatus::kTooFewPoints;
  // std::array<Vector2d, N> is N contiguous (x, y) pairs: a 2 x count map.
  const Eigen::Map<const Eigen::Matrix2Xd> a(c.from[0].data(), 2, c.count);
  const Eigen::Map<const Eigen::Matrix2Xd> b(c.to[0].data(), 2, c.count);
  if (options_.use_ransac) {
    auto mask = mask_.head(c.count);
    const RansacHomographyEstimate e = HomographyRansac(a, b, options_.ransac, mask);
    last_status_ = e.status;
    if (e.status != HomographyStatus::kOk) return LookStatus::kHomographyFailed;
    *H = e.H;
  } else {
    const HomographyEstimate e = HomographyDlt(a, b);
    last_status_ = e.status;
    if (e.status != HomographyStatus::kOk) return LookStatus::kHomographyFailed;
    *H = e.H;
  }
  return LookStatus::kOk;
}

LookStatus HomographyLookAndMove::EstimatePlane(const Correspondences& cam_to_cam_prime,
                                                const Transform& cam_prime_T_cam,
                                                Plane* plane_in_cam_prime) {
  Eigen::Matrix3d H;
  const LookStatus s = Fit(cam_to_cam_prime, &H);
  if (s != LookStatus::kOk) return s;
  const PlaneFromMotionEstimate e = PlaneFromKnownMotion(H, cam_prime_T_cam);
  last_status_ = e.status;
  if (e.status != HomographyStatus::kOk) return LookStatus::kPlaneFailed;
  *plane_in_cam_prime = e.plane_in_cam_prime;
  return LookStatus::kOk;
}

LookStatus HomographyLookAndMove::EstimatePose(const Correspondences& cam_prime_to_desired,
                                               const Plane& plane_in_cam_prime,
                                               Transform* cam_star_T_cam_prime) {
  Eigen::Matrix3d H;
  const LookStatus s = Fit(cam_prime_to_desired, &H);
  if (s != LookStatus::kOk) return s;
  const PoseFromHomographyEstimate e = PoseFromHomographyAndPlane(H, plane_in_cam_prime);
  last_status_ = e.status;
  if (e.status != HomographyStatus::kOk) return LookStatus::kPoseFailed;
  *cam_star_T_cam_prime = e.cam_star_T_cam_prime;
  return LookStatus::kOk;
}

Plane TransformPlane(const Transform& b_T_a, const Plane& plane_in_a) {
  Plane p;
  p.normal = b_T_a.linear() * plane_in_a.normal;
  p.distance_cm = plane_in_a.distance_cm - p.normal.dot(b_T_a.translation());
  return p;
}

}  // namespace vsgrasp
