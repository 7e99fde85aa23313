#pragma once

// pose_t <-> Eigen::Isometry3d: the one conversion every process and tool uses.
// pose_t is metres and a unit quaternion (w, x, y, z) (lcmtypes/pose_t.lcm); the
// project's transforms carry their translation in whatever unit the caller works
// in, given as units per metre (100 for cm, 1 for m). Header-only, as it needs
// nothing but Eigen and the generated type.

#include <Eigen/Geometry>

#include "vsgrasp_lcm/pose_t.hpp"

namespace vsgrasp::runtime {

/// The message of `T`, whose translation is in units of 1 / `units_per_m` m.
inline vsgrasp_lcm::pose_t PoseFromTransform(const Eigen::Isometry3d& T, double units_per_m) {
  vsgrasp_lcm::pose_t p{};
  for (int i = 0; i < 3; ++i) p.position_m[i] = T.translation()[i] / units_per_m;
  const Eigen::Quaterniond q(T.linear());
  p.orientation_wxyz[0] = q.w();
  p.orientation_wxyz[1] = q.x();
  p.orientation_wxyz[2] = q.y();
  p.orientation_wxyz[3] = q.z();
  return p;
}

/// The transform of `p`, its translation in units of 1 / `units_per_m` m. The
/// quaternion is normalized; a zero one (an unset pose) gives the identity
/// rotation rather than NaN.
inline Eigen::Isometry3d TransformFromPose(const vsgrasp_lcm::pose_t& p, double units_per_m) {
  Eigen::Quaterniond q(p.orientation_wxyz[0], p.orientation_wxyz[1], p.orientation_wxyz[2],
                       p.orientation_wxyz[3]);
  if (!(q.norm() > 1e-9)) q = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() =
      units_per_m * Eigen::Vector3d(p.position_m[0], p.position_m[1], p.position_m[2]);
  return T;
}

}  // namespace vsgrasp::runtime
