#pragma once

// The eye-fixed approach of docs/method.md §4.1: an image-based law that drives the base
// toward a mark at constant speed while the yaw and arm joints keep the mark's
// centre at its desired image position, until the mark's area reaches a set
// fraction of its desired area (then the controller switches to the static
// look-and-move grasp of §4.2).
//
// Pure, allocation-free functions on fixed-size Eigen types, safe to call every
// cycle. None throws: degenerate input (a depth <= 0, an area <= 0, a NaN, a
// rank-deficient Jacobian) gives an ApproachStatus, and a non-Ok result always
// carries zero joint rates, never a NaN.
//
// Units: cm, rad, s. Image coordinates are normalized (K^-1 applied). Areas
// (m00) may be in any unit (pixels^2 is usual) as long as the current and the
// desired area use the same one; only their ratio enters.
//
// Twists are ordered [v; w] as in kinematics.h: v the velocity of the frame's
// origin (cm/s), w the angular velocity (rad/s), both expressed in that frame.

#include <Eigen/Core>

#include "common/math/kinematics.h"
#include "common/math/rotation.h"

namespace vsgrasp {

/// Rate of the normalized image point (x, y) per camera twist [v; w] of {c} in {c}.
using InteractionMatrix = Eigen::Matrix<double, 2, 6>;
/// L_cm: rate of the normalized image point per joint rate qdot.
using FeatureJacobian = Eigen::Matrix<double, 2, 6>;
/// A 6x6 map between twists [v; w] of two rigidly attached frames.
using TwistTransform = Eigen::Matrix<double, 6, 6>;

enum class ApproachStatus {
  kOk = 0,
  kBadDepth,       ///< depth (or the depth estimate) not finite or <= 0
  kBadArea,        ///< m00 or m00* not finite or <= 0
  kBadFeature,     ///< an image coordinate not finite
  kBadGains,       ///< a gain not finite or out of range (see ApproachGains)
  kBadPose,        ///< q or ee_T_cam not finite
  kRankDeficient,  ///< L_dperp has rank < 2: no joint rates centre the mark
  kNonFinite,      ///< the result overflowed (a safety net; never expected)
};

/// A short stable name for logs ("ok", "bad_depth", ...).
const char* ToString(ApproachStatus status);

/// The interaction matrix of a static point feature (docs/method.md §4.1, first factor):
/// [xdot; ydot] = L [v; w] for the camera twist of {c} in {c}, with (x, y) the
/// normalized coordinates and depth_cm = Z > 0 the point's depth in {c}.
///
///   L = [ -1/Z   0    x/Z   x*y      -(1+x^2)   y ]
///       [  0   -1/Z   y/Z   1+y^2    -x*y      -x ]
///
/// Correction to docs/method.md: its first row has -(1+y^2) in the w_y column. From
/// Pdot = -v - w x P and x = X/Z one gets xdot = ... - (1 + x^2) w_y ...; the
/// finite-difference test (PointInteractionMatrix.MatchesFiniteDifferences in
/// tests/common/math/approach_law_test.cc) confirms -(1+x^2) and shows docs/method.md's
/// entry wrong wherever x^2 != y^2.
/// Returns kBadDepth (and leaves *L untouched) for Z not finite or <= 0,
/// kBadFeature for non-finite x, y.
ApproachStatus PointInteractionMatrix(double x, double y, double depth_cm, InteractionMatrix* L);

/// cam_X_ee: maps the twist of {E} expressed in {E} to the twist of the rigidly
/// attached camera {c} expressed in {c}, given ee_T_cam = [R t] (the hand-eye
/// result, R = ER_c, t = Et_c in cm). docs/method.md §4.1's second factor:
///
///   cam_X_ee = [ R^T   -R^T [t]x ]
///              [  0       R^T    ]
///
/// Derivation (confirms docs/method.md's form): the camera origin sits at t in {E}, so
/// its velocity in {E} is v_E + w_E x t = v_E - [t]x w_E; rotate it into {c}
/// with R^T. The angular velocity is shared: w_c = R^T w_E.
TwistTransform TwistTransformCamFromEe(const Transform& ee_T_cam);

/// L_cm = L_point(x, y, Z) * cam_X_ee * E_J(q) (docs/method.md §4.1): the 2x6 rate of
/// the normalized image centre per joint rate, for a point static in the world
/// (the base frame {0} of the generalized chain). Statuses as
/// PointInteractionMatrix, plus kBadPose for non-finite q or ee_T_cam.
ApproachStatus FeatureJointJacobian(const Eigen::Vector2d& center_normalized, double depth_cm,
                                    const JointVector& q, const Transform& ee_T_cam,
                                    FeatureJacobian* L_cm);

/// docs/method.md §4.1's depth estimate from the area ratio, for a planar mark whose
/// image area scales as 1/Z^2: Z_hat = Z* sqrt(m00* / m00). Returns kBadArea
/// unless both areas are finite and > 0, kBadDepth unless Z* is finite and > 0.
ApproachStatus EstimateDepthFromArea(double area, double desired_area, double desired_depth_cm,
                                     double* depth_cm);

/// pinv(A) = A^T (A A^T)^-1 for a 2x4 A of full row rank, allocation-free.
/// Hand-written because the 2x2 Gram matrix gives both the inverse and the rank
/// test in closed form (Eigen's direct 2x2 eigen-solver for the singular
/// values): A is rank-deficient, and kRankDeficient returned, when
/// sigma_min < kMinSingularValueRatio * sigma_max or sigma_max <= kMinSingularValue.
/// No damping: docs/method.md asks for the pseudo-inverse, and the threshold keeps
/// cond(A A^T) <= 1e12, where the normal-equation form still has ~1e-4 relative
/// accuracy in double precision.
inline constexpr double kMinSingularValueRatio = 1e-6;
inline constexpr double kMinSingularValue = 1e-12;
ApproachStatus PseudoInverse2x4(const Eigen::Matrix<double, 2, 4>& A,
                                Eigen::Matrix<double, 4, 2>* pinv);

/// Gains of docs/method.md §4.1 with the reference's values (§5).
///
/// Units. The reference states none. Its law is a rate law, so lambda1 must be a
/// speed and lambda a rate, both per the same (unstated) time unit. The path the
/// robot follows depends only on their ratio, lambda1 : lambda; the time unit
/// only scales how fast it is followed. We read lambda1 in metres per time unit
/// (the reference's own "0.01" is absurd in cm: 0.01 cm/s would take hours)
/// and take the time unit as time_unit_s = 0.1 s, one cycle of a ~10 Hz vision
/// loop of the reference's era (640x480, colour segmentation + Hough). Then
///   forward speed  v      = 0.01 m / 0.1 s = 10 cm/s,
///   centring rate  lambda = 0.15 / 0.1 s   = 1.5 1/s (time constant 0.67 s),
/// so an approach from 1-3 m (stopping near 44 cm for Z_true* = 31 cm, alpha =
/// 0.5) takes about 6-26 s, and the mark is centred within a few seconds. The
/// plain m/s reading (time_unit_s = 1) gives the same path at 1 cm/s, i.e.
/// 1-4 minutes for 1-3 m, which is why it is not the default.
/// forward_speed_cm_s > 0 overrides lambda1 with an explicit speed.
struct ApproachGains {
  /// Switch when m00 >= alpha * m00*. Dimensionless, > 0.
  double alpha = 0.5;
  /// Forward-drive gain, metres per time unit, >= 0. The d2 rate is
  /// -lambda1 * sgn(e2), converted to cm/s (see ForwardSpeedCmPerS).
  double lambda1 = 0.01;
  /// Centring gain, 1 per time unit, >= 0: e1 decays as exp(-lambda t / time_unit_s).
  double lambda = 0.15;
  /// Z*, the depth (cm) at the desired pose, > 0; only used for the depth
  /// estimate. The reference used 25 cm while the true value was 31 cm.
  double desired_depth_cm = 25.0;
  /// The reading of the reference's time unit, seconds, > 0 (see above).
  double time_unit_s = 0.1;
  /// Optional explicit forward speed (cm/s). 0 means "use lambda1".
  double forward_speed_cm_s = 0.0;
};

/// ApproachStatus::kOk when every gain is finite and in range.
ApproachStatus ValidateGains(const ApproachGains& gains);
/// The d2 speed |qdot_d2| in cm/s: forward_speed_cm_s if > 0, else
/// 100 * lambda1 / time_unit_s.
double ForwardSpeedCmPerS(const ApproachGains& gains);
/// The centring rate in 1/s: lambda / time_unit_s.
double CenteringRatePerS(const ApproachGains& gains);

/// The two image features of docs/method.md §4.1.
struct ApproachFeatures {
  /// c_m: the ring centre, normalized image coordinates (K^-1 applied).
  Eigen::Vector2d center_normalized = Eigen::Vector2d::Zero();
  /// m00: the ring region's area (any unit, same for current and desired).
  double area = 0.0;
};

/// The output of one cycle of the approach law.
struct ApproachCommand {
  ApproachStatus status = ApproachStatus::kOk;
  /// qdot = (theta1, d2, theta3, theta4, theta5, theta6) rates in rad/s and
  /// cm/s; the theta3 rate is always 0. All zero unless status is kOk.
  JointVector qdot = JointVector::Zero();
  /// e2 >= 0: the area has reached alpha m00*, time to switch to §4.2. Valid
  /// whenever both areas are valid (even if the law itself failed later).
  bool switch_to_grasp = false;
  /// e2 = m00 - alpha m00* (area unit).
  double area_error = 0.0;
  /// e1 = c_m - c_m* (normalized image units).
  Eigen::Vector2d center_error = Eigen::Vector2d::Zero();
  /// Z_hat (cm), the depth the law used.
  double depth_estimate_cm = 0.0;
};

/// One cycle of docs/method.md §4.1's law at joint vector q:
///   e2 = m00 - alpha m00*,  e1 = c_m - c_m*,  Z_hat = Z* sqrt(m00*/m00),
///   L_cm = L_point(c_m, Z_hat) cam_X_ee E_J(q),
///   L_d = column 2 (d2), L_dperp = columns 1, 4, 5, 6 (theta3 unused),
///   qdot_d2 = -v sgn(e2)  (v = ForwardSpeedCmPerS; sgn(0) = 0),
///   qdot_dperp = -pinv(L_dperp) (lambda e1 + L_d qdot_d2),
/// so that, to first order, e1dot = -lambda e1 while the base drives.
/// The columns of L_dperp are all revolute (rad), so the minimum-norm pinv
/// compares like with like.
/// As in docs/method.md, e2 > 0 (mark larger than alpha m00*) makes qdot_d2 negative
/// (drive back); callers stop the approach as soon as switch_to_grasp is set.
ApproachCommand ComputeApproachLaw(const ApproachFeatures& current, const ApproachFeatures& desired,
                                   const JointVector& q, const Transform& ee_T_cam,
                                   const ApproachGains& gains);

/// docs/method.md §4.1's "practical reading" for the differential-drive base: every
/// cycle the generalized base joints are re-zeroed at the robot's current pose,
/// q = (0, 0, 0, theta4, theta5, theta6). There, theta1 turns the whole robot
/// about the vertical axis through its centre and d2 drives along its heading,
/// so the theta1 rate is the unicycle yaw rate w and the d2 rate its forward
/// speed v. d2 = 0 is outside docs/method.md's range d2 > 0 but harmless: FK and E_J
/// are polynomial in d2 (the law's test checks E_J against finite differences
/// at d2 = 0). There the theta1 and theta3 axes coincide, so columns 1 and 3 of
/// E_J are equal; theta3 is not used by the law, so L_dperp keeps its rank.
JointVector ApproachJointVector(const Eigen::Vector3d& arm_joints_rad);

/// The law's command in unicycle form.
struct UnicycleApproachCommand {
  /// The full law output at q = ApproachJointVector(arm joints).
  ApproachCommand law;
  /// Forward speed (cm/s) and yaw rate (rad/s, counter-clockwise seen from
  /// above) of the base; zero unless law.status is kOk.
  double v_cm_s = 0.0;
  double w_rad_s = 0.0;
  /// theta4..theta6 rates (rad/s).
  Eigen::Vector3d arm_rates_rad_s = Eigen::Vector3d::Zero();
};

/// ComputeApproachLaw at q = ApproachJointVector(arm_joints_rad), split into a
/// unicycle command and arm joint rates.
UnicycleApproachCommand ComputeUnicycleApproach(const ApproachFeatures& current,
                                                const ApproachFeatures& desired,
                                                const Eigen::Vector3d& arm_joints_rad,
                                                const Transform& ee_T_cam,
                                                const ApproachGains& gains);

}  // namespace vsgrasp
