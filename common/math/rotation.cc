#include "common/math/rotation.h"

#include <Eigen/SVD>
#include <cmath>

namespace vsgrasp {

Eigen::Matrix3d RotX(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}

Eigen::Matrix3d RotY(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}

Eigen::Matrix3d RotZ(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw) {
  return RotX(roll) * RotY(pitch) * RotZ(yaw);
}

Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy) {
  return RotationFromRpy(rpy.x(), rpy.y(), rpy.z());
}

Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R) {
  // R = Rx(r) Ry(p) Rz(y):
  //   R(0,2) = sin p,  R(1,2) = -sin r cos p,  R(2,2) = cos r cos p,
  //   R(0,1) = -cos p sin y,  R(0,0) = cos p cos y.
  const double cos_pitch = std::hypot(R(1, 2), R(2, 2));
  const double pitch = std::atan2(R(0, 2), cos_pitch);
  double roll, yaw;
  if (cos_pitch > 1e-12) {
    roll = std::atan2(-R(1, 2), R(2, 2));
    yaw = std::atan2(-R(0, 1), R(0, 0));
  } else {
    // Gimbal lock: with yaw = 0, R(2,1) = sin r and R(1,1) = cos r for either
    // sign of pitch.
    roll = std::atan2(R(2, 1), R(1, 1));
    yaw = 0.0;
  }
  return Eigen::Vector3d(WrapAngle(roll), pitch, WrapAngle(yaw));
}

Transform TransformFromRpyP(const Eigen::Vector3d& rpy, const Eigen::Vector3d& p_cm) {
  Transform T = Transform::Identity();
  T.linear() = RotationFromRpy(rpy);
  T.translation() = p_cm;
  return T;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

double WrapAngle(double angle) {
  // remainder() gives (-pi, pi] up to the tie at -pi, which maps to +pi below.
  double a = std::remainder(angle, 2.0 * M_PI);
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  // atan2 of (|axis * sin|, cos) stays accurate near 0 and pi, unlike acos.
  const Eigen::Matrix3d D = R_a.transpose() * R_b;
  const Eigen::Vector3d w(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  return std::atan2(0.5 * w.norm(), 0.5 * (D.trace() - 1.0));
}

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((U * V.transpose()).determinant() < 0) S(2, 2) = -1.0;
  return U * S * V.transpose();
}

}  // namespace vsgrasp
