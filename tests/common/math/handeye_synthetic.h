#pragma once

// Synthetic hand-eye data shared by handeye_test, handeye_benchmark and
// handeye_accuracy: an eye-in-hand camera looking at a fixed board from 30-60 cm,
// the base still, the arm tilting the view 10-30 deg about varied axes. The arm
// poses are exact (forward kinematics is accurate); the camera's target poses
// optionally carry Gaussian noise, as a checkerboard pose estimate does.

#include <cmath>
#include <random>
#include <vector>

#include "common/math/handeye.h"
#include "common/math/rotation.h"

namespace vsgrasp::test {

/// The true camera mounting used by every synthetic data set: about 10 cm from the
/// flange, optical axis roughly along the tool axis.
inline Transform TrueEeTCam() {
  return TransformFromRpyP(Eigen::Vector3d(0.05, -0.1, 1.6), Eigen::Vector3d(2.0, -4.5, 9.0));
}

/// The board on a table in front of the robot, normal (its z) pointing up.
inline Transform TrueBaseTTarget() {
  return TransformFromRpyP(Eigen::Vector3d(0.0, 0.0, 0.3), Eigen::Vector3d(60.0, 5.0, 10.0));
}

/// Three standard normals, drawn in a fixed order (function arguments have none).
inline Eigen::Vector3d RandomNormal3(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = normal(rng);
  return v;
}

inline Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  Eigen::Vector3d v;
  do {
    v = RandomNormal3(rng);
  } while (v.norm() < 1e-6);
  return v.normalized();
}

/// Rotation vector perturbation Exp(w), w ~ N(0, sigma^2 I). Always draws three
/// standard normals, so one seed gives the same noise direction for every sigma.
inline Eigen::Matrix3d RandomSmallRotation(double sigma_rad, std::mt19937& rng) {
  const Eigen::Vector3d w = sigma_rad * RandomNormal3(rng);
  if (w.norm() == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
}

/// target_T_cam of one view: the camera on a sphere of radius 30-60 cm about a
/// point near the board centre, its viewing direction tilted 10-30 deg from the
/// board normal toward a random azimuth, rolled up to +-30 deg about its optical axis.
inline Transform RandomTargetTCam(std::mt19937& rng) {
  std::uniform_real_distribution<double> tilt(10.0 * M_PI / 180.0, 30.0 * M_PI / 180.0);
  std::uniform_real_distribution<double> azimuth(-M_PI, M_PI);
  std::uniform_real_distribution<double> roll(-30.0 * M_PI / 180.0, 30.0 * M_PI / 180.0);
  std::uniform_real_distribution<double> distance(30.0, 60.0);
  std::uniform_real_distribution<double> aim(-3.0, 3.0);
  const double a = azimuth(rng), t = tilt(rng);
  const Eigen::Vector3d up(std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t));
  const double aim_x = aim(rng);
  const double aim_y = aim(rng);
  const Eigen::Vector3d aim_point(aim_x, aim_y, 0.0);
  const Eigen::Vector3d position = aim_point + distance(rng) * up;
  // Optical axis z toward the aim point; x, y completed, then rolled.
  const Eigen::Vector3d z = (aim_point - position).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY().cross(z);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  Transform target_T_cam = Transform::Identity();
  target_T_cam.linear() = R * RotZ(roll(rng));
  target_T_cam.translation() = position;
  return target_T_cam;
}

struct SyntheticHandEye {
  Transform ee_T_cam;
  Transform base_T_target;
  std::vector<HandEyePose> exact;  // consistent arm and camera poses
  std::vector<HandEyePose> noisy;  // the same, camera poses with noise
};

/// `num_poses` views; camera noise: rotation Exp(w), w ~ N(0, rotation_sigma^2 I),
/// applied on the camera side, translation + N(0, translation_sigma^2 I) in cm.
inline SyntheticHandEye MakeSyntheticHandEye(int num_poses, double rotation_sigma_rad,
                                             double translation_sigma_cm, std::mt19937& rng) {
  SyntheticHandEye data;
  data.ee_T_cam = TrueEeTCam();
  data.base_T_target = TrueBaseTTarget();
  for (int i = 0; i < num_poses; ++i) {
    const Transform target_T_cam = RandomTargetTCam(rng);
    HandEyePose pose;
    pose.cam_T_target = target_T_cam.inverse();
    pose.base_T_ee = data.base_T_target * target_T_cam * data.ee_T_cam.inverse();
    data.exact.push_back(pose);
    HandEyePose noisy = pose;
    noisy.cam_T_target.linear() =
        RandomSmallRotation(rotation_sigma_rad, rng) * pose.cam_T_target.linear();
    noisy.cam_T_target.translation() += translation_sigma_cm * RandomNormal3(rng);
    data.noisy.push_back(noisy);
  }
  return data;
}

/// Errors of an estimate against the truth.
inline double RotationErrorRad(const Transform& estimate, const Transform& truth) {
  return RotationAngleBetween(estimate.linear(), truth.linear());
}
inline double TranslationErrorCm(const Transform& estimate, const Transform& truth) {
  return (estimate.translation() - truth.translation()).norm();
}

}  // namespace vsgrasp::test
