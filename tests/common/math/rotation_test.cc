#include "common/math/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vsgrasp {
namespace {

TEST(RotationTest, RpyIsRotXThenRotYThenRotZAboutMovingAxes) {
  const double r = 0.3, p = -0.7, y = 1.9;
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  EXPECT_TRUE(RotationFromRpy(r, p, y).isApprox(expected, 1e-14));
}

TEST(RotationTest, RpyRoundTripsOnRandomAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_real_distribution<double> half(-M_PI / 2, M_PI / 2);
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Vector3d rpy(angle(rng), half(rng), angle(rng));
    const Eigen::Vector3d back = RpyFromRotation(RotationFromRpy(rpy));
    EXPECT_NEAR((back - rpy).norm(), 0.0, 1e-9) << rpy.transpose();
  }
}

TEST(RotationTest, GimbalLockStillReproducesTheRotation) {
  for (double pitch : {M_PI / 2, -M_PI / 2}) {
    const Eigen::Matrix3d R = RotationFromRpy(0.4, pitch, -1.1);
    const Eigen::Vector3d rpy = RpyFromRotation(R);
    EXPECT_TRUE(rpy.allFinite());
    EXPECT_EQ(rpy.z(), 0.0);
    EXPECT_TRUE(RotationFromRpy(rpy).isApprox(R, 1e-12));
  }
}

TEST(RotationTest, WrapAngleIsHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(WrapAngle(-M_PI), M_PI);
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-15);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * M_PI, 1e-15);
  EXPECT_DOUBLE_EQ(WrapAngle(0.25), 0.25);
}

TEST(RotationTest, ProjectToRotationFixesNoiseAndReflection) {
  const Eigen::Matrix3d R = RotationFromRpy(0.1, 0.2, 0.3);
  Eigen::Matrix3d noisy = R;
  noisy(0, 1) += 1e-3;
  const Eigen::Matrix3d P = ProjectToRotation(noisy);
  EXPECT_NEAR(P.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((P.transpose() * P).isIdentity(1e-12));
  EXPECT_LT(RotationAngleBetween(P, R), 1e-3);
  // A reflection projects to a proper rotation, never det = -1.
  EXPECT_NEAR(ProjectToRotation(-Eigen::Matrix3d::Identity()).determinant(), 1.0, 1e-12);
}

TEST(RotationTest, AngleBetweenIsAccurateNearZeroAndPi) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_NEAR(RotationAngleBetween(I, RotX(1e-8)), 1e-8, 1e-15);
  EXPECT_NEAR(RotationAngleBetween(I, RotZ(M_PI - 1e-6)), M_PI - 1e-6, 1e-9);
  EXPECT_NEAR(RotationAngleBetween(RotY(0.5), RotY(-0.25)), 0.75, 1e-14);
}

TEST(RotationTest, SkewIsCrossProduct) {
  const Eigen::Vector3d a(1, -2, 3), b(0.5, 4, -1);
  EXPECT_TRUE((Skew(a) * b).isApprox(a.cross(b)));
}

}  // namespace
}  // namespace vsgrasp
