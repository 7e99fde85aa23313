#include "perception/ellipse.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

namespace vsgrasp {

double Ellipse::Area() const { return M_PI * semi_major * semi_minor; }

Ellipse EllipseFromRotatedRect(const cv::RotatedRect& r) {
  Ellipse e;
  e.center = cv::Point2d(r.center.x, r.center.y);
  double a = r.size.width / 2.0, b = r.size.height / 2.0;
  double angle = r.angle * M_PI / 180.0;
  if (b > a) {
    std::swap(a, b);
    angle += M_PI / 2.0;
  }
  // Wrap to (-pi/2, pi/2]: an ellipse's axis has no sign.
  angle = std::remainder(angle, M_PI);
  if (angle <= -M_PI / 2.0) angle += M_PI;
  e.semi_major = a;
  e.semi_minor = b;
  e.angle_rad = angle;
  return e;
}

cv::RotatedRect RotatedRectFromEllipse(const Ellipse& e) {
  return cv::RotatedRect(cv::Point2f(float(e.center.x), float(e.center.y)),
                         cv::Size2f(float(2 * e.semi_major), float(2 * e.semi_minor)),
                         float(e.angle_rad * 180.0 / M_PI));
}

Eigen::Matrix3d ConicFromEllipse(const Ellipse& e) {
  const double c = std::cos(e.angle_rad), s = std::sin(e.angle_rad);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  const Eigen::Matrix2d A =
      R *
      Eigen::Vector2d(1.0 / (e.semi_major * e.semi_major), 1.0 / (e.semi_minor * e.semi_minor))
          .asDiagonal() *
      R.transpose();
  const Eigen::Vector2d m(e.center.x, e.center.y);
  Eigen::Matrix3d C;
  C.topLeftCorner<2, 2>() = A;
  C.topRightCorner<2, 1>() = -A * m;
  C.bottomLeftCorner<1, 2>() = (-A * m).transpose();
  C(2, 2) = m.dot(A * m) - 1.0;
  return C;
}

bool EllipseFromConic(const Eigen::Matrix3d& C_in, Ellipse* e) {
  if (!C_in.allFinite()) return false;
  const Eigen::Matrix3d C = 0.5 * (C_in + C_in.transpose());
  const Eigen::Matrix2d A = C.topLeftCorner<2, 2>();
  const Eigen::Vector2d d = C.topRightCorner<2, 1>();
  const double det = A.determinant();
  if (!(det > 0.0)) return false;  // not an ellipse (or degenerate)
  const Eigen::Vector2d m = -A.inverse() * d;
  // Value at the centre; the conic is x^T C x = (p-m)^T A (p-m) + k0 with k0 = f + d.m.
  const double k0 = C(2, 2) + d.dot(m);
  // Real ellipse iff A is definite with the sign opposite to k0.
  const Eigen::Matrix2d An = A / (-k0);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(An);
  const Eigen::Vector2d lambda = eig.eigenvalues();  // ascending
  if (!(lambda[0] > 0.0) || !std::isfinite(lambda[1])) return false;
  e->center = cv::Point2d(m.x(), m.y());
  e->semi_major = 1.0 / std::sqrt(lambda[0]);
  e->semi_minor = 1.0 / std::sqrt(lambda[1]);
  const Eigen::Vector2d axis = eig.eigenvectors().col(0);
  double angle = std::atan2(axis.y(), axis.x());
  angle = std::remainder(angle, M_PI);
  if (angle <= -M_PI / 2.0) angle += M_PI;
  e->angle_rad = angle;
  return true;
}

Eigen::Matrix3d ImageOfCircle(const Eigen::Matrix3d& image_H_plane, double radius) {
  const Eigen::Matrix3d C = Eigen::Vector3d(1.0, 1.0, -radius * radius).asDiagonal();
  const Eigen::Matrix3d Hinv = image_H_plane.inverse();
  return Hinv.transpose() * C * Hinv;
}

ConcentricFit ConcentricCirclesCentre(const Ellipse& outer, const Ellipse& inner) {
  ConcentricFit fit;
  const double scale = outer.semi_major;
  if (!(scale > 0.0) || !(inner.semi_major > 0.0) || !(inner.semi_minor > 0.0) ||
      !(outer.semi_minor > 0.0)) {
    return fit;
  }
  // Normalising frame n = T p: origin at the outer centre, unit = outer major
  // semi-axis. A conic transforms as C_n = T^-T C T^-1.
  Eigen::Matrix3d T_inv;
  T_inv << scale, 0, outer.center.x, 0, scale, outer.center.y, 0, 0, 1;
  const Eigen::Matrix3d Co = T_inv.transpose() * ConicFromEllipse(outer) * T_inv;
  const Eigen::Matrix3d Ci = T_inv.transpose() * ConicFromEllipse(inner) * T_inv;
  const Eigen::Matrix3d M = Ci.inverse() * Co;
  if (!M.allFinite()) return fit;
  Eigen::EigenSolver<Eigen::Matrix3d> eig(M);
  if (eig.info() != Eigen::Success) return fit;
  const Eigen::Vector3cd lambda = eig.eigenvalues();
  // The single eigenvalue is real (complex ones come in conjugate pairs, so at
  // most the double pair can turn complex under noise). Pick the real eigenvalue
  // farthest from the mean of the other two.
  int best = -1;
  double best_gap = -1.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(lambda[i].imag()) > 1e-9 * std::abs(lambda[i])) continue;
    const std::complex<double> pair_mean = 0.5 * (lambda[(i + 1) % 3] + lambda[(i + 2) % 3]);
    const double gap = std::abs(lambda[i] - pair_mean) / std::max(1e-300, std::abs(pair_mean));
    if (gap > best_gap) {
      best_gap = gap;
      best = i;
    }
  }
  if (best < 0) return fit;
  const std::complex<double> l1 = lambda[(best + 1) % 3], l2 = lambda[(best + 2) % 3];
  const std::complex<double> pair_mean = 0.5 * (l1 + l2);
  const double single = lambda[best].real();
  const Eigen::Vector3d v = eig.eigenvectors().col(best).real();
  if (std::abs(v.z()) < 1e-12) return fit;  // centre at infinity: not a view of a ring
  const Eigen::Vector3d p = T_inv * (v / v.z());
  // Single = R^2/r^2 times the common factor, pair = 1 times it.
  const double ratio2 = pair_mean.real() / single;
  if (!(ratio2 > 0.0)) return fit;
  fit.ok = true;
  fit.center_px = cv::Point2d(p.x(), p.y());
  fit.radius_ratio = std::sqrt(ratio2);
  fit.concentricity = std::abs(l1 - l2) / std::abs(pair_mean);
  return fit;
}

}  // namespace vsgrasp
