#include "common/math/handeye.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/KroneckerProduct>
#include <unsupported/Eigen/LevenbergMarquardt>

namespace vsgrasp {
namespace {

using Vector9d = Eigen::Matrix<double, 9, 1>;

std::string Degrees(double rad) {
  std::ostringstream out;
  out.precision(3);
  out << rad * 180.0 / M_PI << " deg";
  return out.str();
}

// Rotation vector of R (the SO(3) logarithm). Through the quaternion, which Eigen's
// AngleAxis conversion keeps accurate near the identity, where the refinement's
// residuals live.
Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa{Eigen::Quaterniond(R)};
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d RotationExp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

void ValidateTransform(const Transform& T, const std::string& what) {
  if (!T.matrix().allFinite()) {
    throw std::invalid_argument(what + " is not finite");
  }
  const Eigen::Matrix3d R = T.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0) {
    throw std::invalid_argument(what + ": the rotation block is not a rotation matrix");
  }
  if ((T.matrix().row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) {
    throw std::invalid_argument(what + ": the last row must be [0, 0, 0, 1]");
  }
}

// Closed-form base_T_target for a given X: each pose predicts
// Y_i = base_T_ee_i X cam_T_target_i. The translation residual of pose i in the
// camera frame has the norm |t_Y - t_Yi| (rotations keep norms), so the mean of
// the t_Yi is its exact least-squares fit; the rotation is the chordal mean.
Transform FitTargetPose(const std::vector<HandEyePose>& poses, const Transform& ee_T_cam) {
  Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d translation_sum = Eigen::Vector3d::Zero();
  for (const HandEyePose& pose : poses) {
    const Transform Y_i = pose.base_T_ee * ee_T_cam * pose.cam_T_target;
    rotation_sum += Y_i.linear();
    translation_sum += Y_i.translation();
  }
  Transform Y = Transform::Identity();
  Y.linear() = ProjectToRotation(rotation_sum);
  Y.translation() = translation_sum / static_cast<double>(poses.size());
  return Y;
}

// The refinement's residual vector (6 per pose), see RefineHandEye.
void PoseResiduals(const std::vector<HandEyePose>& poses, const Transform& ee_T_cam,
                   const Transform& base_T_target, const HandEyeOptions& options,
                   Eigen::VectorXd* residuals) {
  const Transform cam_T_ee = ee_T_cam.inverse();
  for (size_t i = 0; i < poses.size(); ++i) {
    const Transform predicted = cam_T_ee * poses[i].base_T_ee.inverse() * base_T_target;
    const Transform& measured = poses[i].cam_T_target;
    residuals->segment<3>(6 * i) = RotationLog(predicted.linear() * measured.linear().transpose()) /
                                   options.camera_rotation_sigma_rad;
    residuals->segment<3>(6 * i + 3) =
        (predicted.translation() - measured.translation()) / options.camera_translation_sigma_cm;
  }
}

// Jacobians of the SO(3) exponential: Exp(w + dw) = Exp(J_l(w) dw) Exp(w) and
// Log(Exp(phi) Exp(rho)) = rho + J_l(rho)^-1 phi to first order (Barfoot, "State
// Estimation for Robotics", 7.1.3). Series near 0, where the closed forms lose digits.
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = Skew(w);
  if (theta < 1e-5) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * W +
         (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Eigen::Matrix3d InverseLeftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d W = Skew(w);
  if (theta < 1e-5) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 12.0;
  const double c =
      1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
}

// Parameters x = [w_X, t_X, w_Y, t_Y]: the rotations as rotation vectors of a left
// increment on the starting rotations, R = Exp(w) R0 (x = 0 is the start; singular
// only at |w| = 2 pi, far beyond any step from a linear solution), the translations
// in cm. Analytic Jacobian: central differences in Eigen's NumericalDiff step by
// sqrt(eps) |x_j|, which for rotation parameters near 1e-3 is 1e-11 and stalls the
// optimizer short of the minimum.
struct RefinementProblem : Eigen::DenseFunctor<double> {
  RefinementProblem(const std::vector<HandEyePose>& poses_in, const Eigen::Matrix3d& R_X0_in,
                    const Eigen::Matrix3d& R_Y0_in, const HandEyeOptions& options_in)
      : Eigen::DenseFunctor<double>(12, static_cast<int>(6 * poses_in.size())),
        poses(poses_in),
        R_X0(R_X0_in),
        R_Y0(R_Y0_in),
        options(options_in) {}

  void Unpack(const InputType& x, Transform* X, Transform* Y) const {
    *X = Transform::Identity();
    X->linear() = RotationExp(x.segment<3>(0)) * R_X0;
    X->translation() = x.segment<3>(3);
    *Y = Transform::Identity();
    Y->linear() = RotationExp(x.segment<3>(6)) * R_Y0;
    Y->translation() = x.segment<3>(9);
  }

  int operator()(const InputType& x, ValueType& fvec) const {
    Transform X, Y;
    Unpack(x, &X, &Y);
    Eigen::VectorXd r(values());
    PoseResiduals(poses, X, Y, options, &r);
    fvec = r;
    return 0;
  }

  // Pose i predicts R_pred = R_X^T R_Ei^T R_Y and t_pred = R_X^T u_i with
  // u_i = R_Ei^T (t_Y - t_Ei) - t_X. Left perturbations R_X <- Exp(dx) R_X and
  // R_Y <- Exp(dy) R_Y move R_pred by Exp(phi) on the left with
  // phi = -R_X^T dx and phi = R_X^T R_Ei^T dy; and t_pred by R_X^T [u_i]x dx.
  int df(const InputType& x, JacobianType& fjac) const {
    Transform X, Y;
    Unpack(x, &X, &Y);
    const Eigen::Matrix3d J_X = LeftJacobian(x.segment<3>(0));
    const Eigen::Matrix3d J_Y = LeftJacobian(x.segment<3>(6));
    const Eigen::Matrix3d R_Xt = X.linear().transpose();
    const double wr = 1.0 / options.camera_rotation_sigma_rad;
    const double wt = 1.0 / options.camera_translation_sigma_cm;
    fjac.setZero(values(), inputs());
    for (size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Matrix3d R_Eit = poses[i].base_T_ee.linear().transpose();
      const Eigen::Matrix3d R_pred = R_Xt * R_Eit * Y.linear();
      const Eigen::Matrix3d D =
          InverseLeftJacobian(RotationLog(R_pred * poses[i].cam_T_target.linear().transpose()));
      const Eigen::Vector3d u =
          R_Eit * (Y.translation() - poses[i].base_T_ee.translation()) - X.translation();
      const Eigen::Index row = static_cast<Eigen::Index>(6 * i);
      fjac.block<3, 3>(row, 0) = -wr * D * R_Xt * J_X;
      fjac.block<3, 3>(row, 6) = wr * D * R_Xt * R_Eit * J_Y;
      fjac.block<3, 3>(row + 3, 0) = wt * R_Xt * Skew(u) * J_X;
      fjac.block<3, 3>(row + 3, 3) = -wt * R_Xt;
      fjac.block<3, 3>(row + 3, 9) = wt * R_Xt * R_Eit;
    }
    return 0;
  }

  const std::vector<HandEyePose>& poses;
  Eigen::Matrix3d R_X0, R_Y0;
  HandEyeOptions options;
};

}  // namespace

void ValidateHandEyeOptions(const HandEyeOptions& options) {
  if (!(std::isfinite(options.camera_rotation_sigma_rad) &&
        options.camera_rotation_sigma_rad > 0.0 &&
        std::isfinite(options.camera_translation_sigma_cm) &&
        options.camera_translation_sigma_cm > 0.0)) {
    throw std::invalid_argument(
        "hand-eye options: the camera noise sigmas must be finite and positive");
  }
  if (options.max_refinement_evaluations < 1) {
    throw std::invalid_argument("hand-eye options: max_refinement_evaluations must be >= 1");
  }
}

const char* HandEyeMethodName(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kKronecker:
      return "kronecker";
    case HandEyeMethod::kTsai:
      return "tsai";
    case HandEyeMethod::kPark:
      return "park";
    case HandEyeMethod::kHoraud:
      return "horaud";
    case HandEyeMethod::kAndreff:
      return "andreff";
    case HandEyeMethod::kDaniilidis:
      return "daniilidis";
    case HandEyeMethod::kRefined:
      return "refined";
  }
  return "unknown";
}

HandEyeMotion HandEyeMotionBetween(const HandEyePose& reference, const HandEyePose& other) {
  // docs/method.md §3: A = EiT_E = (0T_Ei)^-1 0T_E, B = cT_ci = cT_o (ciT_o)^-1.
  HandEyeMotion motion;
  motion.A = other.base_T_ee.inverse() * reference.base_T_ee;
  motion.B = reference.cam_T_target * other.cam_T_target.inverse();
  return motion;
}

std::vector<HandEyeMotion> HandEyeReferenceMotions(const std::vector<HandEyePose>& poses) {
  std::vector<HandEyeMotion> motions;
  for (size_t i = 1; i < poses.size(); ++i) {
    motions.push_back(HandEyeMotionBetween(poses[0], poses[i]));
  }
  return motions;
}

void ValidateHandEyePoses(const std::vector<HandEyePose>& poses) {
  if (poses.size() < 3) {
    throw std::invalid_argument(
        "hand-eye calibration needs at least 3 poses (2 motions about different axes), got " +
        std::to_string(poses.size()));
  }
  for (size_t i = 0; i < poses.size(); ++i) {
    ValidateTransform(poses[i].base_T_ee, "pose " + std::to_string(i) + ": base_T_ee");
    ValidateTransform(poses[i].cam_T_target, "pose " + std::to_string(i) + ": cam_T_target");
  }
  // The arm poses are the accurate half of the data, so observability is judged
  // on the arm's motions RA_i (RB_i has the same rotation angle in exact data).
  std::vector<Eigen::Vector3d> axes;
  for (const HandEyeMotion& motion : HandEyeReferenceMotions(poses)) {
    const Eigen::AngleAxisd aa{Eigen::Quaterniond(motion.A.linear())};
    if (aa.angle() >= kHandEyeMinMotionRad) axes.push_back(aa.axis());
  }
  if (axes.size() < 2) {
    throw std::invalid_argument(
        "hand-eye calibration: only " + std::to_string(axes.size()) + " of the " +
        std::to_string(poses.size() - 1) + " arm motions from pose 0 rotate by at least " +
        Degrees(kHandEyeMinMotionRad) + "; rotate the arm about at least two different axes");
  }
  double largest_separation = 0.0;
  for (size_t i = 0; i < axes.size(); ++i) {
    for (size_t j = i + 1; j < axes.size(); ++j) {
      // Axes are lines: k and -k are the same axis.
      const double separation =
          std::atan2(axes[i].cross(axes[j]).norm(), std::abs(axes[i].dot(axes[j])));
      largest_separation = std::max(largest_separation, separation);
    }
  }
  if (largest_separation < kHandEyeMinAxisSeparationRad) {
    throw std::invalid_argument(
        "hand-eye calibration: the rotation axes of all arm motions are parallel (largest "
        "separation " +
        Degrees(largest_separation) + ", need " + Degrees(kHandEyeMinAxisSeparationRad) +
        "), so the camera offset along that axis is unobservable; rotate the arm about at "
        "least two different axes");
  }
}

Vector9d RowStackedVec(const Eigen::Matrix3d& M) {
  Vector9d v;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v[3 * r + c] = M(r, c);
  }
  return v;
}

Eigen::Matrix3d MatrixFromRowStackedVec(const Vector9d& v) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) M(r, c) = v[3 * r + c];
  }
  return M;
}

Eigen::Matrix<double, 9, 9> HandEyeKroneckerBlock(const Eigen::Matrix3d& RA,
                                                  const Eigen::Matrix3d& RB) {
  // Row-stacked vec obeys vec(A X B) = kron(A, B^T) vec(X): entry (p,q) of A X B is
  // sum_kl a_pk x_kl b_lq, and kron(A, B^T) at row 3p+q, column 3k+l is
  // a_pk (B^T)_ql = a_pk b_lq. (The column-stacked vec would need kron(B^T, A).)
  Eigen::Matrix<double, 9, 9> H = Eigen::kroneckerProduct(RA, RB.transpose());
  H -= Eigen::Matrix<double, 9, 9>::Identity();
  return H;
}

Transform SolveHandEyeKronecker(const std::vector<HandEyePose>& poses) {
  ValidateHandEyePoses(poses);
  const std::vector<HandEyeMotion> motions = HandEyeReferenceMotions(poses);
  const Eigen::Index n = static_cast<Eigen::Index>(motions.size());

  // Rotation: stacked blocks, right singular vector of the smallest singular value.
  Eigen::MatrixXd H(9 * n, 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    H.block<9, 9>(9 * i, 0) = HandEyeKroneckerBlock(motions[i].A.linear(), motions[i].B.linear());
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(H, Eigen::ComputeThinV);
  const Vector9d v = svd.matrixV().col(8);  // singular values are sorted decreasing
  // Scale to ||R||_F = sqrt(3), sign so that det > 0, then the nearest rotation.
  Eigen::Matrix3d M = MatrixFromRowStackedVec(v) * (std::sqrt(3.0) / v.norm());
  if (M.determinant() < 0.0) M = -M;
  const Eigen::Matrix3d R = ProjectToRotation(M);

  // Translation: least squares of the stacked (I - RA_i) t = RA_i R tB_i + tA_i.
  Eigen::MatrixXd C(3 * n, 3);
  Eigen::VectorXd d(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Matrix3d RA = motions[i].A.linear();
    C.block<3, 3>(3 * i, 0) = Eigen::Matrix3d::Identity() - RA;
    d.segment<3>(3 * i) = RA * R * motions[i].B.translation() + motions[i].A.translation();
  }
  Transform X = Transform::Identity();
  X.linear() = R;
  X.translation() = C.colPivHouseholderQr().solve(d);
  return X;
}

double HandEyeRefinementCost(const std::vector<HandEyePose>& poses, const Transform& ee_T_cam,
                             const HandEyeOptions& options, Transform* base_T_target) {
  ValidateHandEyeOptions(options);
  const Transform Y = FitTargetPose(poses, ee_T_cam);
  Eigen::VectorXd r(6 * poses.size());
  PoseResiduals(poses, ee_T_cam, Y, options, &r);
  if (base_T_target != nullptr) *base_T_target = Y;
  return r.squaredNorm();
}

Transform RefineHandEye(const std::vector<HandEyePose>& poses, const Transform& initial_ee_T_cam,
                        const HandEyeOptions& options, Transform* base_T_target) {
  ValidateHandEyePoses(poses);
  ValidateHandEyeOptions(options);
  ValidateTransform(initial_ee_T_cam, "RefineHandEye: initial ee_T_cam");
  const Transform Y0 = FitTargetPose(poses, initial_ee_T_cam);

  RefinementProblem problem(poses, initial_ee_T_cam.linear(), Y0.linear(), options);
  Eigen::LevenbergMarquardt<RefinementProblem> lm(problem);
  lm.setMaxfev(options.max_refinement_evaluations);
  lm.setXtol(1e-12);
  lm.setFtol(1e-14);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(12);
  x.segment<3>(3) = initial_ee_T_cam.translation();
  x.segment<3>(9) = Y0.translation();
  // Whatever the stopping reason (tolerance or evaluation budget), x is the best
  // point found; the check below guards against rounding.
  lm.minimize(x);
  if (!x.allFinite()) {
    throw std::runtime_error("RefineHandEye: the optimizer returned a non-finite answer");
  }
  Transform X, Y;
  problem.Unpack(x, &X, &Y);
  // Levenberg-Marquardt only accepts steps that lower the cost, so X fits at least
  // as well as the start; keep the start if rounding says otherwise.
  Eigen::VectorXd r0(6 * poses.size()), r1(6 * poses.size());
  PoseResiduals(poses, initial_ee_T_cam, Y0, options, &r0);
  PoseResiduals(poses, X, Y, options, &r1);
  if (!(r1.squaredNorm() <= r0.squaredNorm())) {
    X = initial_ee_T_cam;
    Y = Y0;
  }
  X.linear() = ProjectToRotation(X.linear());
  if (base_T_target != nullptr) *base_T_target = Y;
  return X;
}

HandEyeResidual ComputeHandEyeResidual(const std::vector<HandEyePose>& poses,
                                       const Transform& ee_T_cam) {
  double rotation_sq = 0.0, translation_sq = 0.0;
  int pairs = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 1; j < poses.size(); ++j) {
      const HandEyeMotion m = HandEyeMotionBetween(poses[i], poses[j]);
      const Transform AXB = m.A * ee_T_cam * m.B;
      const double angle = RotationAngleBetween(AXB.linear(), ee_T_cam.linear());
      rotation_sq += angle * angle;
      translation_sq += (AXB.translation() - ee_T_cam.translation()).squaredNorm();
      ++pairs;
    }
  }
  HandEyeResidual residual;
  if (pairs > 0) {
    residual.rotation_rad = std::sqrt(rotation_sq / pairs);
    residual.translation_cm = std::sqrt(translation_sq / pairs);
  }
  return residual;
}

}  // namespace vsgrasp
