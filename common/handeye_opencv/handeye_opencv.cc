#include "common/handeye_opencv/handeye_opencv.h"

#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <stdexcept>

namespace vsgrasp {

Transform SolveHandEyeOpenCv(const std::vector<HandEyePose>& poses, HandEyeMethod method) {
  cv::HandEyeCalibrationMethod cv_method;
  switch (method) {
    case HandEyeMethod::kTsai:
      cv_method = cv::CALIB_HAND_EYE_TSAI;
      break;
    case HandEyeMethod::kPark:
      cv_method = cv::CALIB_HAND_EYE_PARK;
      break;
    case HandEyeMethod::kHoraud:
      cv_method = cv::CALIB_HAND_EYE_HORAUD;
      break;
    case HandEyeMethod::kAndreff:
      cv_method = cv::CALIB_HAND_EYE_ANDREFF;
      break;
    case HandEyeMethod::kDaniilidis:
      cv_method = cv::CALIB_HAND_EYE_DANIILIDIS;
      break;
    default:
      throw std::invalid_argument(std::string("SolveHandEyeOpenCv: '") + HandEyeMethodName(method) +
                                  "' is not an OpenCV method");
  }
  ValidateHandEyePoses(poses);
  // OpenCV's names: gripper2base maps gripper coordinates to base = base_T_ee;
  // target2cam = cam_T_target; the answer cam2gripper = ee_T_cam (a test checks it).
  std::vector<cv::Mat> R_gripper2base, t_gripper2base, R_target2cam, t_target2cam;
  // Fresh cv::Mat per entry: eigen2cv copies into an existing Mat's buffer, and
  // cv::Mat copies share buffers, so reusing one Mat would alias every entry.
  auto to_mat = [](const auto& eigen_value) {
    cv::Mat m;
    cv::eigen2cv(eigen_value, m);
    return m;
  };
  for (const HandEyePose& pose : poses) {
    R_gripper2base.push_back(to_mat(Eigen::Matrix3d(pose.base_T_ee.linear())));
    t_gripper2base.push_back(to_mat(Eigen::Vector3d(pose.base_T_ee.translation())));
    R_target2cam.push_back(to_mat(Eigen::Matrix3d(pose.cam_T_target.linear())));
    t_target2cam.push_back(to_mat(Eigen::Vector3d(pose.cam_T_target.translation())));
  }
  cv::Mat R_cam2gripper, t_cam2gripper;
  try {
    cv::calibrateHandEye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam, R_cam2gripper,
                         t_cam2gripper, cv_method);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(std::string("cv::calibrateHandEye (") + HandEyeMethodName(method) +
                             ") failed: " + e.what());
  }
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::Mat R64, t64;
  R_cam2gripper.convertTo(R64, CV_64F);
  t_cam2gripper.convertTo(t64, CV_64F);
  cv::cv2eigen(R64, R);
  cv::cv2eigen(t64.reshape(1, 3), t);
  if (!R.allFinite() || !t.allFinite()) {
    throw std::runtime_error(std::string("cv::calibrateHandEye (") + HandEyeMethodName(method) +
                             ") returned a non-finite answer");
  }
  Transform X = Transform::Identity();
  // OpenCV's rotation is orthonormal only to its solver's precision; project it so
  // every method hands back a proper rotation.
  X.linear() = ProjectToRotation(R);
  X.translation() = t;
  return X;
}

HandEyeResult CalibrateHandEye(const std::vector<HandEyePose>& poses,
                               const HandEyeOptions& options) {
  ValidateHandEyePoses(poses);
  ValidateHandEyeOptions(options);
  HandEyeResult result;
  const HandEyeSolution* best_linear = nullptr;
  double best_linear_cost = std::numeric_limits<double>::infinity();
  result.solutions.reserve(kAllHandEyeMethods.size());  // keeps best_linear valid
  for (HandEyeMethod method : kAllHandEyeMethods) {
    HandEyeSolution solution;
    solution.method = method;
    try {
      if (method == HandEyeMethod::kKronecker) {
        solution.ee_T_cam = SolveHandEyeKronecker(poses);
      } else if (method == HandEyeMethod::kRefined) {
        if (best_linear == nullptr) throw std::runtime_error("no linear method succeeded");
        solution.ee_T_cam =
            RefineHandEye(poses, best_linear->ee_T_cam, options, &result.base_T_target);
      } else {
        solution.ee_T_cam = SolveHandEyeOpenCv(poses, method);
      }
      solution.ok = true;
      solution.residual = ComputeHandEyeResidual(poses, solution.ee_T_cam);
    } catch (const std::runtime_error& e) {
      solution.error = e.what();
    }
    result.solutions.push_back(solution);
    if (solution.ok && method != HandEyeMethod::kRefined) {
      const double cost = HandEyeRefinementCost(poses, solution.ee_T_cam, options);
      if (cost < best_linear_cost) {
        best_linear_cost = cost;
        best_linear = &result.solutions.back();
      }
    }
  }
  const HandEyeSolution& refined = result.solutions.back();
  const HandEyeSolution* chosen = refined.ok ? &refined : best_linear;
  if (chosen == nullptr) {
    // Kronecker cannot fail on validated input, so this is a bug, not bad data.
    throw std::logic_error("CalibrateHandEye: every method failed");
  }
  result.ee_T_cam = chosen->ee_T_cam;
  result.method = chosen->method;
  result.residual = chosen->residual;
  if (!refined.ok) HandEyeRefinementCost(poses, chosen->ee_T_cam, options, &result.base_T_target);
  return result;
}

}  // namespace vsgrasp
