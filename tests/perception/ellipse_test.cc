#include "perception/ellipse.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "common/math/rotation.h"

namespace vsgrasp {
namespace {

// docs/method.md §5 intrinsics.
Eigen::Matrix3d ReferenceK() {
  Eigen::Matrix3d K;
  K << 816.09924, 0, 391.05409, 0, 800.56461, 221.07601, 0, 0, 1;
  return K;
}

// image_H_plane for a plane (mm) at cam_T_mark.
Eigen::Matrix3d PlaneHomography(const Eigen::Matrix3d& R, const Eigen::Vector3d& t_mm) {
  Eigen::Matrix3d M;
  M.col(0) = R.col(0);
  M.col(1) = R.col(1);
  M.col(2) = t_mm;
  return ReferenceK() * M;
}

TEST(EllipseTest, ConicRoundTrip) {
  const Ellipse e{{123.4, 56.7}, 40.0, 12.5, 0.7};
  Ellipse back;
  ASSERT_TRUE(EllipseFromConic(ConicFromEllipse(e) * -3.7, &back));
  EXPECT_NEAR(back.center.x, 123.4, 1e-9);
  EXPECT_NEAR(back.center.y, 56.7, 1e-9);
  EXPECT_NEAR(back.semi_major, 40.0, 1e-9);
  EXPECT_NEAR(back.semi_minor, 12.5, 1e-9);
  EXPECT_NEAR(back.angle_rad, 0.7, 1e-9);
  // A point on the ellipse satisfies the conic.
  const double c = std::cos(0.7), s = std::sin(0.7);
  const Eigen::Vector3d p(123.4 + 40 * c * std::cos(1.0) - 12.5 * s * std::sin(1.0),
                          56.7 + 40 * s * std::cos(1.0) + 12.5 * c * std::sin(1.0), 1);
  EXPECT_NEAR(p.dot(ConicFromEllipse(e) * p), 0.0, 1e-9);
  // A hyperbola is not an ellipse.
  EXPECT_FALSE(EllipseFromConic(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), &back));
  // An imaginary ellipse (x^2 + y^2 + 1 = 0) neither.
  EXPECT_FALSE(EllipseFromConic(Eigen::Matrix3d::Identity(), &back));
  // RotatedRect conversion keeps the geometry.
  const Ellipse r = EllipseFromRotatedRect(RotatedRectFromEllipse(e));
  EXPECT_NEAR(r.semi_major, 40.0, 1e-4);
  EXPECT_NEAR(r.angle_rad, 0.7, 1e-6);
  const Ellipse swapped = EllipseFromRotatedRect(cv::RotatedRect({0, 0}, {10, 30}, 20));
  EXPECT_NEAR(swapped.semi_major, 15, 1e-9);
  EXPECT_NEAR(swapped.angle_rad, 110.0 * M_PI / 180.0 - M_PI, 1e-6);
}

TEST(EllipseTest, ConcentricCentreIsTheProjectedCentreUnderPerspective) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double max_ellipse_centre_offset = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const double tilt = (trial % 10) * (60.0 / 9.0) * M_PI / 180.0;
    const Eigen::Vector3d axis = Eigen::Vector3d(uni(rng), uni(rng), 0).normalized();
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(tilt, axis).toRotationMatrix() * RotZ(M_PI * uni(rng));
    const Eigen::Vector3d t(150 * uni(rng), 100 * uni(rng), 250 + 200 * (1 + uni(rng)));
    const Eigen::Matrix3d H = PlaneHomography(R, t);
    const double R_mm = 40.0;
    Ellipse outer, inner;
    ASSERT_TRUE(EllipseFromConic(ImageOfCircle(H, R_mm), &outer));
    ASSERT_TRUE(EllipseFromConic(ImageOfCircle(H, 0.8 * R_mm), &inner));
    const ConcentricFit fit = ConcentricCirclesCentre(outer, inner);
    ASSERT_TRUE(fit.ok);
    const Eigen::Vector3d c = H * Eigen::Vector3d(0, 0, 1);
    EXPECT_NEAR(fit.center_px.x, c.x() / c.z(), 1e-6);
    EXPECT_NEAR(fit.center_px.y, c.y() / c.z(), 1e-6);
    EXPECT_NEAR(fit.radius_ratio, 0.8, 1e-9);
    EXPECT_LT(fit.concentricity, 1e-8);
    max_ellipse_centre_offset =
        std::max(max_ellipse_centre_offset,
                 std::hypot(outer.center.x - c.x() / c.z(), outer.center.y - c.y() / c.z()));
  }
  // The reason for the method: the ellipse centre is off by pixels at 60 degrees.
  EXPECT_GT(max_ellipse_centre_offset, 2.0);
}

TEST(EllipseTest, RejectsNonConcentricPairs) {
  const Ellipse outer{{100, 100}, 50, 40, 0.3};
  Ellipse shifted{{112, 100}, 40, 32, 0.3};
  const ConcentricFit fit = ConcentricCirclesCentre(outer, shifted);
  // A shifted inner ellipse is not the image of a concentric circle; the split of
  // the double eigenvalue shows it.
  EXPECT_TRUE(!fit.ok || fit.concentricity > 0.05) << fit.concentricity;
  Ellipse wrong_ratio{{100, 100}, 25, 20, 0.3};
  const ConcentricFit f2 = ConcentricCirclesCentre(outer, wrong_ratio);
  ASSERT_TRUE(f2.ok);
  EXPECT_NEAR(f2.radius_ratio, 0.5, 1e-9);
}

}  // namespace
}  // namespace vsgrasp
