#pragma once

// Rotations, rigid transforms and the roll-pitch-yaw convention of docs/method.md §2.
// Pure functions on fixed-size Eigen types: no I/O, no heap allocation.

#include <Eigen/Geometry>

namespace vsgrasp {

/// A rigid transform a_T_b: maps coordinates in frame b to frame a.
/// Translations are in centimetres throughout the math core (docs/method.md's unit).
using Transform = Eigen::Isometry3d;

/// docs/method.md §2 convention: R = RotX(roll) * RotY(pitch) * RotZ(yaw), rotations
/// about the moving axes in that order. Angles in radians.
Eigen::Matrix3d RotationFromRpy(double roll, double pitch, double yaw);
Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy);

/// Inverse of RotationFromRpy, returned as (roll, pitch, yaw) with pitch in
/// [-pi/2, pi/2] and roll, yaw in (-pi, pi]. At the gimbal lock (|pitch| = pi/2)
/// only roll + yaw (pitch > 0) or roll - yaw (pitch < 0) is defined; yaw is then
/// set to 0 so the answer is still a valid, reproducing triple.
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R);

/// Builds a_T_b from roll-pitch-yaw (rad) and a translation (cm).
Transform TransformFromRpyP(const Eigen::Vector3d& rpy, const Eigen::Vector3d& p_cm);

/// Elementary rotations and translations used by the DH chain.
Eigen::Matrix3d RotX(double angle);
Eigen::Matrix3d RotY(double angle);
Eigen::Matrix3d RotZ(double angle);

/// [v]x, the skew-symmetric matrix with [v]x w = v x w.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

/// Angle (rad) of the rotation R_a^T R_b, in [0, pi]: the geodesic distance.
double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

/// The nearest rotation (Frobenius norm) to an arbitrary 3x3 matrix, by the SVD
/// R = U V^T with the sign fixed so det(R) = +1 (docs/method.md §3 and §4.2).
Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M);

}  // namespace vsgrasp
