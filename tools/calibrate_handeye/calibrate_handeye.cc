#include "tools/calibrate_handeye/calibrate_handeye.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "common/io/cli.h"
#include "common/math/kinematics.h"

namespace vsgrasp::handeye_cal {
namespace {

constexpr const char* kModuleNames[4] = {
    "module 1 (arm_j1, vertical)", "module 2 (theta4, shoulder)",
    "module 3 (theta5, upper-arm roll)", "module 4 (theta6, wrist)"};

double Deg(double rad) { return rad * 180.0 / M_PI; }

std::string Format(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b, c, d);
  return buffer;
}

// Rotation vector (axis * angle) of R.
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

double AngleOf(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

// The index permutations of a cols x rows corner grid that map the grid onto
// itself (how findChessboardCorners may order a symmetric board): for a square
// grid the 8 of the dihedral group, else the 4 that keep the shape.
std::vector<std::vector<int>> GridSymmetries(int cols, int rows) {
  std::vector<std::vector<int>> out;
  for (int s = 0; s < 8; ++s) {
    const bool transpose = s >= 4;
    if (transpose && cols != rows) continue;
    const bool flip_x = s & 1, flip_y = s & 2;
    std::vector<int> perm(cols * rows);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        int cc = flip_x ? cols - 1 - c : c;
        int rr = flip_y ? rows - 1 - r : r;
        if (transpose) std::swap(cc, rr);
        perm[r * cols + c] = rr * cols + cc;
      }
    }
    out.push_back(perm);
  }
  return out;
}

Transform PoseFromRvecTvecMm(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Transform T = Transform::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r) / 10.0;  // mm -> cm
  }
  return T;
}

// Board poses for every ordering of the corners that the board's symmetry allows
// and that shows the board's front (its z away from the camera).
struct Candidate {
  Transform cam_T_target;
  std::vector<cv::Point2f> corners;  // in the order of CheckerboardObjectPoints
};

bool SolvePose(const std::vector<cv::Point2f>& image, const CheckerboardSpec& board,
               const CameraModel& camera, Transform* cam_T_target) {
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(CheckerboardObjectPoints(board), image, cv::Mat(camera.K), camera.distortion,
                    rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
    return false;
  }
  *cam_T_target = PoseFromRvecTvecMm(rvec, tvec);
  return cam_T_target->matrix().allFinite();
}

std::vector<Candidate> CandidatePoses(const std::vector<cv::Point2f>& corners,
                                      const CheckerboardSpec& board, const CameraModel& camera) {
  std::vector<Candidate> out;
  for (const std::vector<int>& perm : GridSymmetries(board.cols, board.rows)) {
    std::vector<cv::Point2f> image(corners.size());
    for (size_t i = 0; i < corners.size(); ++i) image[i] = corners[perm[i]];
    Transform T;
    if (!SolvePose(image, board, camera, &T) || T.translation().z() <= 0) continue;
    if (T.linear().col(2).dot(T.translation()) <= 0) continue;  // seen from behind
    out.push_back({T, image});
  }
  return out;
}

struct MotionDiagnosis {
  double observability = 0;             // smallest singular value of stacked (I - RA_i)
  Eigen::Vector3d weak_direction_ee;    // its singular vector, in {E} of view 0
  Eigen::Vector3d rotation_spread_deg;  // sqrt of eigenvalues of sum(theta^2 a a^T), ascending
  Eigen::Matrix3d rotation_axes;        // the matching eigenvectors, in {E} of view 0
};

MotionDiagnosis Diagnose(const std::vector<HandEyePose>& poses) {
  MotionDiagnosis d;
  const std::vector<HandEyeMotion> motions = HandEyeReferenceMotions(poses);
  Eigen::MatrixXd stacked(3 * std::max<size_t>(motions.size(), 1), 3);
  stacked.setZero();
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < motions.size(); ++i) {
    const Eigen::Matrix3d RA = motions[i].A.linear();
    stacked.block<3, 3>(3 * i, 0) = Eigen::Matrix3d::Identity() - RA;
    const Eigen::Vector3d w = LogSO3(RA);
    spread += w * w.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(stacked, Eigen::ComputeFullV);
  d.observability = svd.singularValues()(2);
  d.weak_direction_ee = svd.matrixV().col(2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(spread);
  for (int k = 0; k < 3; ++k)
    d.rotation_spread_deg(k) = Deg(std::sqrt(std::max(0.0, es.eigenvalues()(k))));
  d.rotation_axes = es.eigenvectors();
  return d;
}

// The module whose rotation axis is most nearly perpendicular to `direction`
// (a rotation about it moves the camera offset along `direction`), or most
// nearly parallel when `parallel`.
int BestModule(const std::array<Eigen::Vector3d, 4>& axes, const Eigen::Vector3d& direction,
               bool parallel) {
  int best = 0;
  double best_score = -1;
  for (int k = 0; k < 4; ++k) {
    const double along = std::abs(axes[k].dot(direction));
    const double score = parallel ? along : std::sqrt(std::max(0.0, 1.0 - along * along));
    if (score > best_score) {
      best_score = score;
      best = k;
    }
  }
  return best;
}

// Pose-set advice from the motions alone: which module to add a movement of.
void AdviseMovements(const std::vector<HandEyePose>& poses, const ArmJoints& reference_joints,
                     const Settings& settings, MotionDiagnosis* diagnosis, Result* result) {
  *diagnosis = Diagnose(poses);
  const std::array<Eigen::Vector3d, 4> axes = ModuleAxesInEe(reference_joints);
  result->translation_observability = diagnosis->observability;
  if (diagnosis->rotation_spread_deg(1) < 3.0) {
    const Eigen::Vector3d main_axis = diagnosis->rotation_axes.col(2);
    // Name every module turning about (nearly) that axis: with theta5 at 0 the
    // shoulder and wrist axes are parallel.
    std::string along;
    for (int k = 0; k < 4; ++k) {
      if (std::abs(axes[k].dot(main_axis)) > std::cos(10 * M_PI / 180)) {
        along += (along.empty() ? "" : " and ") + std::string(kModuleNames[k]);
      }
    }
    if (along.empty()) along = kModuleNames[BestModule(axes, main_axis, true)];
    // The module whose axis is the farthest from the main one adds a second axis.
    const int add = BestModule(axes, main_axis, false);
    result->problems.push_back(
        Format("rotations about one axis only (%.1f deg about the axis of ",
               diagnosis->rotation_spread_deg(2)) +
        along + Format("; %.1f deg about any other)", diagnosis->rotation_spread_deg(1)));
    result->advice.push_back("add movements of " + std::string(kModuleNames[add]) +
                             " (0.2 to 0.4 rad each way) with the board kept in view");
  }
  if (diagnosis->observability < settings.min_translation_observability) {
    const Eigen::Vector3d v = diagnosis->weak_direction_ee;
    const int add = BestModule(axes, v, false);
    result->problems.push_back(
        Format("the camera offset along {E} direction (%.2f, %.2f, %.2f) is poorly observed", v.x(),
               v.y(), v.z()) +
        Format(" (observability %.3f < %.3f: the rotations are too small or about too few axes)",
               diagnosis->observability, settings.min_translation_observability));
    result->advice.push_back("add larger movements of " + std::string(kModuleNames[add]) +
                             ", whose axis is the most nearly perpendicular to that direction");
  }
}

int DistortionCount(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone:
      return 0;
    case DistortionModel::kRadial2:
      return 2;
    case DistortionModel::kRadial2Tangential:
      return 4;
    case DistortionModel::kRadial3Tangential:
      return 5;
  }
  return 0;
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-14) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// The joint model: cam_T_target_i = X^-1 base_T_ee_i^-1 Y, projected through K and
// OpenCV's distortion (k1, k2, p1, p2, k3). Parameters: fx fy cx cy, the fitted
// distortion coefficients, then rotation-vector increments and translations of X
// and Y (rotations about the start: R = Exp(w) R0).
struct JointProblem {
  const std::vector<std::vector<cv::Point2f>>* corners;
  const std::vector<Transform>* base_T_ee;
  std::vector<Eigen::Vector3d> object_cm;
  int n_dist = 0;
  Eigen::Matrix3d RX0, RY0;

  int NumParams() const { return 4 + n_dist + 12; }

  void Unpack(const Eigen::VectorXd& p, CameraModel* cam, Transform* X, Transform* Y) const {
    cam->K = cv::Matx33d(p(0), 0, p(2), 0, p(1), p(3), 0, 0, 1);
    cam->distortion = cv::Mat::zeros(1, 5, CV_64F);
    for (int k = 0; k < n_dist; ++k) cam->distortion.at<double>(0, k) = p(4 + k);
    const int o = 4 + n_dist;
    *X = Transform::Identity();
    X->linear() = ExpSO3(p.segment<3>(o)) * RX0;
    X->translation() = p.segment<3>(o + 3);
    *Y = Transform::Identity();
    Y->linear() = ExpSO3(p.segment<3>(o + 6)) * RY0;
    Y->translation() = p.segment<3>(o + 9);
  }

  Eigen::VectorXd Residuals(const Eigen::VectorXd& p) const {
    CameraModel cam;
    Transform X, Y;
    Unpack(p, &cam, &X, &Y);
    double d[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < n_dist; ++k) d[k] = p(4 + k);
    size_t count = 0;
    for (const auto& c : *corners) count += c.size();
    Eigen::VectorXd r(2 * count);
    size_t row = 0;
    const Transform Xinv = X.inverse();
    for (size_t i = 0; i < corners->size(); ++i) {
      const Transform T = Xinv * (*base_T_ee)[i].inverse() * Y;
      for (size_t j = 0; j < (*corners)[i].size(); ++j) {
        const Eigen::Vector3d P = T * object_cm[j];
        const double x = P.x() / P.z(), y = P.y() / P.z();
        const double r2 = x * x + y * y;
        const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
        const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
        const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
        r(row++) = p(0) * xd + p(2) - (*corners)[i][j].x;
        r(row++) = p(1) * yd + p(3) - (*corners)[i][j].y;
      }
    }
    return r;
  }
};

struct JointFit {
  bool ok = false;
  CameraModel camera;
  Transform ee_T_cam = Transform::Identity(), base_T_target = Transform::Identity();
  double rms_px = 0;
};

// Levenberg-Marquardt on the reprojection error of every corner of every view,
// over intrinsics, distortion, ee_T_cam and base_T_target together: the
// maximum-likelihood estimate when the corners carry independent Gaussian noise
// and the arm's kinematics are exact. The arm's known motions fix the metric
// scale and the camera poses up to these 12 parameters, which is what makes the
// intrinsics well determined from a small board seen at similar tilts (Zhang
// alone, with a free pose per view, is not).
JointFit RefineJointly(const std::vector<std::vector<cv::Point2f>>& corners,
                       const std::vector<Transform>& base_T_ee, const CheckerboardSpec& board,
                       const CameraModel& camera0, const Transform& X0, const Transform& Y0,
                       DistortionModel model) {
  JointProblem pr;
  pr.corners = &corners;
  pr.base_T_ee = &base_T_ee;
  for (const cv::Point3f& q : CheckerboardObjectPoints(board))
    pr.object_cm.emplace_back(q.x / 10.0, q.y / 10.0, q.z / 10.0);
  pr.n_dist = DistortionCount(model);
  pr.RX0 = X0.linear();
  pr.RY0 = Y0.linear();
  Eigen::VectorXd p = Eigen::VectorXd::Zero(pr.NumParams());
  p(0) = camera0.K(0, 0);
  p(1) = camera0.K(1, 1);
  p(2) = camera0.K(0, 2);
  p(3) = camera0.K(1, 2);
  for (int k = 0; k < pr.n_dist; ++k) p(4 + k) = camera0.distortion.at<double>(0, k);
  const int o = 4 + pr.n_dist;
  p.segment<3>(o + 3) = X0.translation();
  p.segment<3>(o + 9) = Y0.translation();

  Eigen::VectorXd r = pr.Residuals(p);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  for (int iter = 0; iter < 200 && std::isfinite(cost); ++iter) {
    Eigen::MatrixXd J(r.size(), p.size());
    for (int k = 0; k < p.size(); ++k) {
      const double h = k < 4 ? 1e-4 : 1e-7;
      Eigen::VectorXd q = p;
      q(k) += h;
      J.col(k) = (pr.Residuals(q) - r) / h;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 20; ++tries) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd step = -A.ldlt().solve(g);
      if (!step.allFinite()) break;
      Eigen::VectorXd q = p + step;
      // Re-centre the rotations so increments stay small.
      const Eigen::VectorXd rq = pr.Residuals(q);
      const double cq = rq.squaredNorm();
      if (std::isfinite(cq) && cq < cost) {
        const bool converged = cost - cq < 1e-12 * cost || step.norm() < 1e-12;
        p = q;
        r = rq;
        cost = cq;
        lambda = std::max(lambda / 3, 1e-9);
        improved = true;
        if (converged) iter = 1000;
        break;
      }
      lambda *= 4;
    }
    if (!improved) break;
  }
  JointFit fit;
  if (!p.allFinite() || !std::isfinite(cost) || r.size() == 0) return fit;
  pr.Unpack(p, &fit.camera, &fit.ee_T_cam, &fit.base_T_target);
  fit.camera.width = camera0.width;
  fit.camera.height = camera0.height;
  fit.rms_px = std::sqrt(cost / (r.size() / 2));
  fit.ok = fit.camera.K(0, 0) > 0 && fit.camera.K(1, 1) > 0;
  return fit;
}

}  // namespace

Transform BaseTEeOfArm(const ArmJoints& j) {
  JointVector q;
  q << 0.0, 0.0, j[0], j[1], j[2], j[3];
  return ForwardKinematics(q);
}

std::array<Eigen::Vector3d, 4> ModuleAxesInEe(const ArmJoints& joints) {
  std::array<Eigen::Vector3d, 4> axes;
  const Eigen::Matrix3d R0 = BaseTEeOfArm(joints).linear();
  constexpr double h = 1e-6;
  for (int k = 0; k < 4; ++k) {
    ArmJoints moved = joints;
    moved[k] += h;
    axes[k] = (LogSO3(R0.transpose() * BaseTEeOfArm(moved).linear()) / h).normalized();
  }
  return axes;
}

MovementSet DefaultMovements() {
  // Offsets (rad) of modules 1..4 from the start, picked greedily from a grid of
  // 0.075 rad steps for the largest spread of end-effector rotations among the
  // configurations that keep the whole 140 mm card in the image, the camera 17-33
  // cm from the board and the TCP 6 cm or more in front of it (README.md).
  MovementSet set;
  set.relative = true;
  set.configurations = {
      {0.300, 0.000, -0.450, 0.000},   {-0.300, 0.075, 0.300, 0.075},
      {-0.300, -0.225, 0.375, -0.150}, {0.000, -0.225, -0.150, -0.150},
      {0.225, -0.225, -0.225, -0.150}, {-0.225, -0.075, 0.150, -0.075},
      {0.150, -0.075, -0.300, -0.075}, {0.300, -0.225, -0.375, -0.150},
      {-0.075, -0.150, 0.075, -0.075}, {-0.300, 0.075, 0.375, 0.075},
      {0.225, -0.225, -0.375, -0.150}, {0.075, -0.225, -0.225, -0.225},
      {0.300, 0.000, -0.375, 0.000},   {-0.225, -0.225, 0.300, -0.225},
      {0.300, -0.150, -0.300, -0.150}, {-0.150, -0.225, 0.075, -0.150},
      {0.075, -0.150, -0.075, -0.150}, {0.075, -0.225, -0.150, -0.150},
      {-0.075, -0.225, 0.000, -0.225}, {-0.225, -0.075, 0.225, -0.075},
      {0.150, -0.150, -0.225, -0.150}, {-0.075, 0.000, 0.075, 0.000},
      {-0.300, -0.075, 0.375, -0.075}, {0.075, -0.225, -0.075, -0.150},
  };
  return set;
}

MovementSet MovementsFromJson(const nlohmann::json& j) {
  if (!j.is_object())
    throw cli::CliError("movements: expected an object {\"configurations\": [...]}");
  for (const auto& item : j.items()) {
    if (item.key() != "relative" && item.key() != "configurations") {
      throw cli::CliError("movements: unknown key '" + item.key() +
                          "' (known: relative, configurations)");
    }
  }
  MovementSet set;
  if (j.contains("relative")) {
    if (!j["relative"].is_boolean())
      throw cli::CliError("movements.relative: expected true or false");
    set.relative = j["relative"].get<bool>();
  }
  if (!j.contains("configurations") || !j["configurations"].is_array()) {
    throw cli::CliError("movements: missing array 'configurations'");
  }
  const nlohmann::json& list = j["configurations"];
  if (list.size() < 2)
    throw cli::CliError("movements.configurations: at least 2 are needed (3 views in all)");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string what = "movements.configurations[" + std::to_string(i) + "]";
    if (!list[i].is_array() || list[i].size() != 4) {
      throw cli::CliError(what + ": expected [j1, theta4, theta5, theta6] in rad");
    }
    ArmJoints q;
    for (int k = 0; k < 4; ++k) {
      q[k] = cli::FiniteNumberFromJson(list[i][k], what + "[" + std::to_string(k) + "]");
      if (std::abs(q[k]) > M_PI)
        throw cli::CliError(what + ": joint values must be within [-pi, pi]");
    }
    set.configurations.push_back(q);
  }
  return set;
}

std::vector<ArmJoints> Targets(const MovementSet& set, const ArmJoints& start) {
  std::vector<ArmJoints> out;
  for (const ArmJoints& c : set.configurations) {
    ArmJoints t = c;
    if (set.relative) {
      for (int k = 0; k < 4; ++k) t[k] += start[k];
    }
    out.push_back(t);
  }
  return out;
}

Result Calibrate(const std::vector<BoardView>& views, const Settings& settings) {
  if (!(settings.min_views >= 3)) throw std::invalid_argument("Settings.min_views must be >= 3");
  Result result;
  std::vector<CalibrationImage> images;
  for (const BoardView& v : views) images.push_back({v.name, v.image});
  CalibrationOptions zhang = settings.intrinsics;
  zhang.min_images = std::max(zhang.min_images, 3);
  result.intrinsics = CalibrateFromCheckerboard(images, settings.board, zhang);
  result.views.resize(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    ViewReport& r = result.views[i];
    r.name = views[i].name;
    r.base_T_ee = BaseTEeOfArm(views[i].joints);
    const ImageReport& ir = result.intrinsics.images[i];
    r.rms_px = ir.rms_px;
    r.reject_reason = ir.used ? "" : ir.reject_reason;
  }
  if (result.intrinsics.status != CalibrationStatus::kOk) {
    result.problems.push_back("intrinsics: " + result.intrinsics.message);
    result.advice.push_back(
        "make sure the whole board (with its white border) is in view and sharp at every "
        "configuration");
    return result;
  }
  const CameraModel& camera = result.intrinsics.camera;

  // Board poses; the reference is the first view where the board was found.
  // Another view's corner order may be any symmetry of the grid: take the one
  // whose rotation from the reference matches the arm's (the rotation angle of
  // B_i = cT_ci equals that of A_i = EiT_E, whatever ee_T_cam is).
  int reference = -1;
  std::vector<HandEyePose> poses;
  std::vector<int> pose_view;
  std::vector<std::vector<cv::Point2f>> pose_corners;
  std::vector<cv::Point2f> reference_corners;
  for (size_t i = 0; i < views.size(); ++i) {
    ViewReport& r = result.views[i];
    if (!result.intrinsics.images[i].used) continue;
    const std::vector<Candidate> candidates =
        CandidatePoses(result.intrinsics.images[i].corners_px, settings.board, camera);
    if (candidates.empty()) {
      r.reject_reason = "no board pose found (solvePnP failed)";
      continue;
    }
    if (reference < 0) {
      reference = static_cast<int>(i);
      r.cam_T_target = candidates.front().cam_T_target;
      reference_corners = candidates.front().corners;
    } else {
      const Transform& ref_cam_T_target = result.views[reference].cam_T_target;
      const double arm_angle =
          AngleOf(r.base_T_ee.linear().transpose() * result.views[reference].base_T_ee.linear());
      double best = 1e9;
      for (const Candidate& c : candidates) {
        const double cam_angle =
            AngleOf(ref_cam_T_target.linear() * c.cam_T_target.linear().transpose());
        if (std::abs(cam_angle - arm_angle) < best) {
          best = std::abs(cam_angle - arm_angle);
          r.cam_T_target = c.cam_T_target;
          reference_corners = c.corners;
        }
      }
      if (best > settings.max_view_angle_mismatch_rad) {
        r.reject_reason = Format(
            "the board turned %.2f deg more or less than the arm: board moved, arm not settled, or "
            "a misdetection",
            Deg(best));
        continue;
      }
    }
    r.used = true;
    poses.push_back({r.base_T_ee, r.cam_T_target});
    pose_view.push_back(static_cast<int>(i));
    pose_corners.push_back(reference_corners);
  }
  MotionDiagnosis diagnosis;
  if (poses.size() >= 2)
    AdviseMovements(poses, views[reference].joints, settings, &diagnosis, &result);
  if (static_cast<int>(poses.size()) < settings.min_views) {
    result.problems.push_back(
        Format("only %.0f usable views (at least %.0f needed)", poses.size(), settings.min_views));
    result.advice.push_back("add configurations that keep the whole board in view");
    return result;
  }
  HandEyeResult linear;
  try {
    ValidateHandEyePoses(poses);
    linear = CalibrateHandEye(poses, settings.handeye);  // on Zhang's poses: the start
  } catch (const std::exception& e) {
    result.problems.push_back(std::string("hand-eye: ") + e.what());
    if (result.advice.empty()) result.advice.push_back("add movements of more than one module");
    return result;
  }

  // Intrinsics, ee_T_cam and the board pose together on the reprojection error.
  std::vector<Transform> base_T_ee;
  for (const HandEyePose& pose : poses) base_T_ee.push_back(pose.base_T_ee);
  const JointFit fit =
      RefineJointly(pose_corners, base_T_ee, settings.board, camera, linear.ee_T_cam,
                    linear.base_T_target, settings.intrinsics.distortion);
  if (!fit.ok) {
    result.problems.push_back("the joint refinement of intrinsics and ee_T_cam failed");
    return result;
  }
  result.camera = fit.camera;
  result.joint_rms_px = fit.rms_px;
  result.ee_T_cam = fit.ee_T_cam;
  result.base_T_target = fit.base_T_target;

  // Every method again on the board poses the joint intrinsics give, for
  // comparison, and the pairwise residual of the answer on them.
  for (size_t i = 0; i < poses.size(); ++i) {
    Transform T;
    if (SolvePose(pose_corners[i], settings.board, fit.camera, &T)) poses[i].cam_T_target = T;
    result.views[pose_view[i]].cam_T_target = poses[i].cam_T_target;
  }
  try {
    result.handeye = CalibrateHandEye(poses, settings.handeye);
  } catch (const std::exception& e) {
    result.handeye = linear;
  }
  result.handeye_solved = true;
  result.residual = ComputeHandEyeResidual(poses, fit.ee_T_cam);

  // Jackknife (leave one view out, the whole joint fit again).
  const Transform& X = fit.ee_T_cam;
  double sum_rot2 = 0, sum_t2 = 0;
  const size_t n_views = poses.size();
  for (size_t leave = 0; leave < n_views; ++leave) {
    std::vector<std::vector<cv::Point2f>> c;
    std::vector<Transform> e;
    for (size_t i = 0; i < n_views; ++i) {
      if (i == leave) continue;
      c.push_back(pose_corners[i]);
      e.push_back(base_T_ee[i]);
    }
    const JointFit sub = RefineJointly(c, e, settings.board, fit.camera, fit.ee_T_cam,
                                       fit.base_T_target, settings.intrinsics.distortion);
    if (!sub.ok) {
      sum_rot2 += 1e6;
      sum_t2 += 1e6;
      continue;
    }
    sum_rot2 += std::pow(AngleOf(sub.ee_T_cam.linear() * X.linear().transpose()), 2);
    sum_t2 += (sub.ee_T_cam.translation() - X.translation()).squaredNorm();
  }
  const double n = static_cast<double>(n_views);
  result.rotation_std_rad = std::sqrt((n - 1) / n * sum_rot2);
  result.translation_std_cm = std::sqrt((n - 1) / n * sum_t2);

  // The view that fits worst (against the fitted target pose).
  double worst_t = -1;
  std::string worst_name;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Transform predicted = X.inverse() * poses[i].base_T_ee.inverse() * fit.base_T_target;
    const double err = (predicted.translation() - poses[i].cam_T_target.translation()).norm();
    if (err > worst_t) {
      worst_t = err;
      worst_name = views[pose_view[i]].name;
    }
  }

  const HandEyeResidual& res = result.residual;
  bool residual_poor = false;
  if (res.rotation_rad > settings.max_rotation_residual_rad) {
    residual_poor = true;
    result.problems.push_back(Format("rotation residual %.3f deg RMS > %.3f deg",
                                     Deg(res.rotation_rad),
                                     Deg(settings.max_rotation_residual_rad)));
  }
  if (res.translation_cm > settings.max_translation_residual_cm) {
    residual_poor = true;
    result.problems.push_back(Format("translation residual %.2f mm RMS > %.2f mm",
                                     10 * res.translation_cm,
                                     10 * settings.max_translation_residual_cm));
  }
  if (fit.rms_px > settings.max_joint_rms_px) {
    residual_poor = true;
    result.problems.push_back(Format("reprojection error of the joint fit %.2f px RMS > %.2f px",
                                     fit.rms_px, settings.max_joint_rms_px));
  }
  if (residual_poor) {
    result.advice.push_back(
        "the views disagree with the arm's motions: check that the board and base did not move and "
        "the arm "
        "settled; the view that fits worst is '" +
        worst_name + Format("' (%.1f mm off)", 10 * worst_t));
  }
  if (result.rotation_std_rad > settings.max_rotation_std_rad ||
      result.translation_std_cm > settings.max_translation_std_cm) {
    result.problems.push_back(
        Format("uncertain: leaving one view out moves ee_T_cam by %.3f deg and %.2f mm (limits "
               "%.3f deg, %.2f mm)",
               Deg(result.rotation_std_rad), 10 * result.translation_std_cm,
               Deg(settings.max_rotation_std_rad), 10 * settings.max_translation_std_cm));
    const int add =
        BestModule(ModuleAxesInEe(views[reference].joints), diagnosis.weak_direction_ee, false);
    result.advice.push_back("add more views, with larger movements of " +
                            std::string(kModuleNames[add]));
  }
  result.accepted = result.problems.empty();
  return result;
}

nlohmann::json HandEyeFileJson(const Result& result) {
  auto residual = [](const HandEyeResidual& r) {
    return nlohmann::json{{"rotation_rad", r.rotation_rad}, {"translation_cm", r.translation_cm}};
  };
  nlohmann::json methods = nlohmann::json::object();
  for (const HandEyeSolution& s : result.handeye.solutions) {
    methods[HandEyeMethodName(s.method)] =
        s.ok ? nlohmann::json{{"ee_T_cam", cli::TransformToJson(s.ee_T_cam)},
                              {"residual", residual(s.residual)}}
             : nlohmann::json{{"error", s.error}};
  }
  nlohmann::json views = nlohmann::json::array();
  for (const ViewReport& v : result.views) {
    nlohmann::json j = {{"name", v.name}, {"used", v.used}, {"rms_px", v.rms_px}};
    if (!v.used) j["reject_reason"] = v.reject_reason;
    views.push_back(j);
  }
  methods["joint"] = {{"ee_T_cam", cli::TransformToJson(result.ee_T_cam)},
                      {"residual", residual(result.residual)}};
  return {{"ee_T_cam", cli::TransformToJson(result.ee_T_cam)},
          {"method", "joint"},
          {"residual", residual(result.residual)},
          {"reprojection_rms_px", result.joint_rms_px},
          {"base_T_target", cli::TransformToJson(result.base_T_target)},
          {"methods", methods},
          {"uncertainty",
           {{"rotation_std_deg", Deg(result.rotation_std_rad)},
            {"translation_std_mm", 10 * result.translation_std_cm}}},
          {"translation_observability", result.translation_observability},
          {"intrinsics_rms_px", result.intrinsics.rms_px},
          {"accepted", result.accepted},
          {"problems", result.problems},
          {"advice", result.advice},
          {"views", views}};
}

}  // namespace vsgrasp::handeye_cal
