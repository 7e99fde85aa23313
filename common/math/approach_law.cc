#include "common/math/approach_law.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "common/base/assert.h"

namespace vsgrasp {
namespace {

bool Finite(double v) { return std::isfinite(v); }

bool FiniteTransform(const Transform& T) { return T.matrix().allFinite(); }

// sgn with sgn(0) = 0, as docs/method.md §4.1 writes it: exactly at the switching area
// the law asks for no forward motion.
double Sign(double v) { return static_cast<double>((v > 0.0) - (v < 0.0)); }

// Columns of L_cm that form L_dperp (docs/method.md §4.1): theta1, theta4, theta5,
// theta6 (0-based 0, 3, 4, 5). Column 1 (d2) is L_d; column 2 (theta3) unused.
constexpr int kDperpColumns[4] = {0, 3, 4, 5};
constexpr int kDriveColumn = 1;

}  // namespace

const char* ToString(ApproachStatus status) {
  switch (status) {
    case ApproachStatus::kOk:
      return "ok";
    case ApproachStatus::kBadDepth:
      return "bad_depth";
    case ApproachStatus::kBadArea:
      return "bad_area";
    case ApproachStatus::kBadFeature:
      return "bad_feature";
    case ApproachStatus::kBadGains:
      return "bad_gains";
    case ApproachStatus::kBadPose:
      return "bad_pose";
    case ApproachStatus::kRankDeficient:
      return "rank_deficient";
    case ApproachStatus::kNonFinite:
      return "non_finite";
  }
  return "unknown";
}

ApproachStatus PointInteractionMatrix(double x, double y, double depth_cm, InteractionMatrix* L) {
  VSGRASP_DEMAND(L != nullptr);
  if (!Finite(x) || !Finite(y)) return ApproachStatus::kBadFeature;
  if (!Finite(depth_cm) || depth_cm <= 0.0) return ApproachStatus::kBadDepth;
  const double inv_z = 1.0 / depth_cm;
  InteractionMatrix M;
  // Row 1, column 5 is -(1 + x^2), not docs/method.md's -(1 + y^2): see the header.
  M << -inv_z, 0.0, x * inv_z, x * y, -(1.0 + x * x), y, 0.0, -inv_z, y * inv_z, 1.0 + y * y,
      -x * y, -x;
  if (!M.allFinite()) return ApproachStatus::kNonFinite;
  *L = M;
  return ApproachStatus::kOk;
}

TwistTransform TwistTransformCamFromEe(const Transform& ee_T_cam) {
  const Eigen::Matrix3d Rt = ee_T_cam.linear().transpose();
  TwistTransform X;
  X.topLeftCorner<3, 3>() = Rt;
  X.topRightCorner<3, 3>() = -Rt * Skew(ee_T_cam.translation());
  X.bottomLeftCorner<3, 3>().setZero();
  X.bottomRightCorner<3, 3>() = Rt;
  return X;
}

ApproachStatus FeatureJointJacobian(const Eigen::Vector2d& center_normalized, double depth_cm,
                                    const JointVector& q, const Transform& ee_T_cam,
                                    FeatureJacobian* L_cm) {
  VSGRASP_DEMAND(L_cm != nullptr);
  if (!q.allFinite() || !FiniteTransform(ee_T_cam)) return ApproachStatus::kBadPose;
  InteractionMatrix L_point;
  const ApproachStatus s =
      PointInteractionMatrix(center_normalized.x(), center_normalized.y(), depth_cm, &L_point);
  if (s != ApproachStatus::kOk) return s;
  const FeatureJacobian L = L_point * TwistTransformCamFromEe(ee_T_cam) * EndEffectorJacobian(q);
  if (!L.allFinite()) return ApproachStatus::kNonFinite;
  *L_cm = L;
  return ApproachStatus::kOk;
}

ApproachStatus EstimateDepthFromArea(double area, double desired_area, double desired_depth_cm,
                                     double* depth_cm) {
  VSGRASP_DEMAND(depth_cm != nullptr);
  if (!Finite(area) || !Finite(desired_area) || area <= 0.0 || desired_area <= 0.0) {
    return ApproachStatus::kBadArea;
  }
  if (!Finite(desired_depth_cm) || desired_depth_cm <= 0.0) return ApproachStatus::kBadDepth;
  // The ratio first: area and desired_area may be huge (pixels^2) or tiny.
  const double z = desired_depth_cm * std::sqrt(desired_area / area);
  // Extreme but finite areas (1e-300 against 1e300) overflow or underflow the
  // ratio: reject them rather than pass an infinite or zero depth on.
  if (!Finite(z) || z <= 0.0) return ApproachStatus::kBadDepth;
  *depth_cm = z;
  return ApproachStatus::kOk;
}

ApproachStatus PseudoInverse2x4(const Eigen::Matrix<double, 2, 4>& A,
                                Eigen::Matrix<double, 4, 2>* pinv) {
  VSGRASP_DEMAND(pinv != nullptr);
  if (!A.allFinite()) return ApproachStatus::kNonFinite;
  const Eigen::Matrix2d gram = A * A.transpose();
  // Singular values of A are the square roots of the Gram matrix's eigenvalues;
  // computeDirect is Eigen's closed form for 2x2 (no iteration, no allocation).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;
  eig.computeDirect(gram, Eigen::EigenvaluesOnly);
  const double ev_min = std::max(eig.eigenvalues()(0), 0.0);  // ascending order
  const double ev_max = eig.eigenvalues()(1);
  const double sigma_min = std::sqrt(ev_min);
  const double sigma_max = std::sqrt(std::max(ev_max, 0.0));
  if (!(sigma_max > kMinSingularValue) || sigma_min < kMinSingularValueRatio * sigma_max) {
    return ApproachStatus::kRankDeficient;
  }
  const Eigen::Matrix<double, 4, 2> P = A.transpose() * gram.inverse();
  if (!P.allFinite()) return ApproachStatus::kNonFinite;
  *pinv = P;
  return ApproachStatus::kOk;
}

ApproachStatus ValidateGains(const ApproachGains& g) {
  const bool ok = Finite(g.alpha) && g.alpha > 0.0 && Finite(g.lambda1) && g.lambda1 >= 0.0 &&
                  Finite(g.lambda) && g.lambda >= 0.0 && Finite(g.desired_depth_cm) &&
                  g.desired_depth_cm > 0.0 && Finite(g.time_unit_s) && g.time_unit_s > 0.0 &&
                  Finite(g.forward_speed_cm_s) && g.forward_speed_cm_s >= 0.0 &&
                  Finite(ForwardSpeedCmPerS(g)) && Finite(CenteringRatePerS(g));
  return ok ? ApproachStatus::kOk : ApproachStatus::kBadGains;
}

double ForwardSpeedCmPerS(const ApproachGains& g) {
  if (g.forward_speed_cm_s > 0.0) return g.forward_speed_cm_s;
  return 100.0 * g.lambda1 / g.time_unit_s;  // m per time unit -> cm/s
}

double CenteringRatePerS(const ApproachGains& g) { return g.lambda / g.time_unit_s; }

ApproachCommand ComputeApproachLaw(const ApproachFeatures& current, const ApproachFeatures& desired,
                                   const JointVector& q, const Transform& ee_T_cam,
                                   const ApproachGains& gains) {
  ApproachCommand out;
  auto fail = [&out](ApproachStatus s) {
    out.status = s;
    out.qdot.setZero();
    return out;
  };
  if (ValidateGains(gains) != ApproachStatus::kOk) return fail(ApproachStatus::kBadGains);

  // Area feature first, so the switch decision is reported even if the
  // centring part fails (e.g. a rank-deficient posture right at the switch).
  double depth_cm = 0.0;
  const ApproachStatus depth_status =
      EstimateDepthFromArea(current.area, desired.area, gains.desired_depth_cm, &depth_cm);
  if (depth_status != ApproachStatus::kOk) return fail(depth_status);
  out.area_error = current.area - gains.alpha * desired.area;
  out.switch_to_grasp = out.area_error >= 0.0;
  out.depth_estimate_cm = depth_cm;

  if (!current.center_normalized.allFinite() || !desired.center_normalized.allFinite()) {
    return fail(ApproachStatus::kBadFeature);
  }
  out.center_error = current.center_normalized - desired.center_normalized;

  FeatureJacobian L_cm;
  const ApproachStatus jac_status =
      FeatureJointJacobian(current.center_normalized, depth_cm, q, ee_T_cam, &L_cm);
  if (jac_status != ApproachStatus::kOk) return fail(jac_status);

  Eigen::Matrix<double, 2, 4> L_dperp;
  for (int k = 0; k < 4; ++k) L_dperp.col(k) = L_cm.col(kDperpColumns[k]);
  const Eigen::Vector2d L_d = L_cm.col(kDriveColumn);

  Eigen::Matrix<double, 4, 2> L_dperp_pinv;
  const ApproachStatus pinv_status = PseudoInverse2x4(L_dperp, &L_dperp_pinv);
  if (pinv_status != ApproachStatus::kOk) return fail(pinv_status);

  const double qdot_d2 = -ForwardSpeedCmPerS(gains) * Sign(out.area_error);
  const Eigen::Vector4d qdot_dperp =
      -L_dperp_pinv * (CenteringRatePerS(gains) * out.center_error + L_d * qdot_d2);

  JointVector qdot = JointVector::Zero();
  qdot(kDriveColumn) = qdot_d2;
  for (int k = 0; k < 4; ++k) qdot(kDperpColumns[k]) = qdot_dperp(k);
  if (!qdot.allFinite()) return fail(ApproachStatus::kNonFinite);
  out.qdot = qdot;
  out.status = ApproachStatus::kOk;
  return out;
}

JointVector ApproachJointVector(const Eigen::Vector3d& arm_joints_rad) {
  JointVector q;
  q << 0.0, 0.0, 0.0, arm_joints_rad(0), arm_joints_rad(1), arm_joints_rad(2);
  return q;
}

UnicycleApproachCommand ComputeUnicycleApproach(const ApproachFeatures& current,
                                                const ApproachFeatures& desired,
                                                const Eigen::Vector3d& arm_joints_rad,
                                                const Transform& ee_T_cam,
                                                const ApproachGains& gains) {
  UnicycleApproachCommand out;
  out.law =
      ComputeApproachLaw(current, desired, ApproachJointVector(arm_joints_rad), ee_T_cam, gains);
  if (out.law.status != ApproachStatus::kOk) return out;
  // With the base joints re-zeroed at the robot's pose, theta1 is the yaw about
  // the robot's own vertical axis and d2 the drive along its heading (header).
  out.w_rad_s = out.law.qdot(0);
  out.v_cm_s = out.law.qdot(1);
  out.arm_rates_rad_s = out.law.qdot.tail<3>();
  return out;
}

}  // namespace vsgrasp
