#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/handeye_opencv/handeye_opencv.h"
#include "tests/common/math/handeye_synthetic.h"

namespace vsgrasp {
namespace {

using test::MakeSyntheticHandEye;
using test::RotationErrorRad;
using test::TranslationErrorCm;
using Vector9d = Eigen::Matrix<double, 9, 1>;

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  return Eigen::AngleAxisd(angle(rng), test::RandomUnitVector(rng)).toRotationMatrix();
}

// Expects `body` to throw std::invalid_argument whose message contains `needle`.
template <typename Body>
void ExpectInvalid(Body body, const std::string& needle) {
  try {
    body();
    ADD_FAILURE() << "expected std::invalid_argument mentioning '" << needle << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(HandEyeVec, RowStackedOrderIsNotEigensColumnMajorStorage) {
  Eigen::Matrix3d M;
  M << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  const Vector9d v = RowStackedVec(M);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(v[i], i + 1.0);
  // Eigen's own storage is column-major: mapping M.data() is the column-stacked vec.
  const Vector9d storage = Eigen::Map<const Vector9d>(M.data());
  EXPECT_EQ(storage[1], 4.0);
  EXPECT_NE((storage - v).norm(), 0.0);
  EXPECT_EQ(MatrixFromRowStackedVec(v), M);
}

TEST(HandEyeVec, KroneckerBlockActsOnRowStackedVec) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d RA = RandomRotation(rng), RB = RandomRotation(rng);
    Eigen::Matrix3d X;
    for (int i = 0; i < 9; ++i) X(i / 3, i % 3) = u(rng);  // any 3x3, not a rotation
    const Vector9d lhs = HandEyeKroneckerBlock(RA, RB) * RowStackedVec(X);
    EXPECT_LT((lhs - RowStackedVec(RA * X * RB - X)).norm(), 1e-12);
    // The same block applied to Eigen's column-major storage gives the wrong answer;
    // that is the mistake this test guards against.
    const Vector9d wrong = HandEyeKroneckerBlock(RA, RB) * Eigen::Map<const Vector9d>(X.data());
    EXPECT_GT((wrong - Eigen::Map<const Vector9d>(Eigen::Matrix3d(RA * X * RB - X).data())).norm(),
              1e-3);
  }
}

TEST(HandEyeMotions, MethodEquationsHoldOnExactData) {
  // docs/method.md §3's A_i = EiT_E, B_i = cT_ci satisfy A X B = X, i.e. its rotation
  // RA R RB = R and translation RA R tB + RA t + tA = t (derivation in handeye.h).
  std::mt19937 rng(11);
  const test::SyntheticHandEye data = MakeSyntheticHandEye(8, 0.0, 0.0, rng);
  const Transform& X = data.ee_T_cam;
  const Eigen::Matrix3d R = X.linear();
  const Eigen::Vector3d t = X.translation();
  for (const HandEyeMotion& m : HandEyeReferenceMotions(data.exact)) {
    const Eigen::Matrix3d RA = m.A.linear(), RB = m.B.linear();
    EXPECT_LT((RA * R * RB - R).norm(), 1e-12);
    EXPECT_LT((RA * R * m.B.translation() + RA * t + m.A.translation() - t).norm(), 1e-10);
    // The other reading of A (E_T_Ei instead of Ei_T_E) does not satisfy it.
    const Transform A_wrong = m.A.inverse();
    EXPECT_GT((A_wrong.linear() * R * RB - R).norm(), 1e-3);
  }
  EXPECT_EQ(HandEyeReferenceMotions(data.exact).size(), 7u);
}

TEST(HandEyeExact, EveryMethodRecoversTheMounting) {
  std::mt19937 rng(1);
  const test::SyntheticHandEye data = MakeSyntheticHandEye(10, 0.0, 0.0, rng);
  const Transform kronecker = SolveHandEyeKronecker(data.exact);
  EXPECT_LT(RotationErrorRad(kronecker, data.ee_T_cam), 1e-9);
  EXPECT_LT(TranslationErrorCm(kronecker, data.ee_T_cam), 1e-9);
  // OpenCV's answer cam2gripper is ee_T_cam itself (not its inverse).
  for (HandEyeMethod method : {HandEyeMethod::kTsai, HandEyeMethod::kPark, HandEyeMethod::kHoraud,
                               HandEyeMethod::kAndreff, HandEyeMethod::kDaniilidis}) {
    const Transform X = SolveHandEyeOpenCv(data.exact, method);
    EXPECT_LT(RotationErrorRad(X, data.ee_T_cam), 1e-6) << HandEyeMethodName(method);
    EXPECT_LT(TranslationErrorCm(X, data.ee_T_cam), 1e-5) << HandEyeMethodName(method);
  }
  // Refinement from a start 2 deg and 1 cm off lands back on the truth.
  Transform start = data.ee_T_cam;
  start.linear() = Eigen::AngleAxisd(0.035, Eigen::Vector3d(1, 2, 3).normalized()) * start.linear();
  start.translation() += Eigen::Vector3d(0.6, -0.5, 0.6);
  Transform base_T_target;
  const Transform refined = RefineHandEye(data.exact, start, {}, &base_T_target);
  EXPECT_LT(RotationErrorRad(refined, data.ee_T_cam), 1e-9);
  EXPECT_LT(TranslationErrorCm(refined, data.ee_T_cam), 1e-9);
  EXPECT_LT(RotationErrorRad(base_T_target, data.base_T_target), 1e-9);
  EXPECT_LT(TranslationErrorCm(base_T_target, data.base_T_target), 1e-8);
}

TEST(HandEyeExact, CalibrateReportsEveryMethodAndPicksRefined) {
  std::mt19937 rng(2);
  const test::SyntheticHandEye data = MakeSyntheticHandEye(10, 0.0, 0.0, rng);
  const HandEyeResult result = CalibrateHandEye(data.exact);
  ASSERT_EQ(result.solutions.size(), kAllHandEyeMethods.size());
  for (size_t i = 0; i < result.solutions.size(); ++i) {
    const HandEyeSolution& s = result.solutions[i];
    EXPECT_EQ(s.method, kAllHandEyeMethods[i]);
    EXPECT_TRUE(s.ok) << HandEyeMethodName(s.method) << ": " << s.error;
    EXPECT_LT(RotationErrorRad(s.ee_T_cam, data.ee_T_cam), 1e-6) << HandEyeMethodName(s.method);
    EXPECT_LT(s.residual.rotation_rad, 1e-6) << HandEyeMethodName(s.method);
    EXPECT_LT(s.residual.translation_cm, 1e-5) << HandEyeMethodName(s.method);
  }
  EXPECT_EQ(result.method, HandEyeMethod::kRefined);
  EXPECT_LT(RotationErrorRad(result.ee_T_cam, data.ee_T_cam), 1e-9);
  EXPECT_LT(TranslationErrorCm(result.ee_T_cam, data.ee_T_cam), 1e-9);
  EXPECT_LT(TranslationErrorCm(result.base_T_target, data.base_T_target), 1e-8);
  EXPECT_LT(result.residual.translation_cm, 1e-9);
}

TEST(HandEyeResidual, MeasuresAWrongMounting) {
  std::mt19937 rng(3);
  const test::SyntheticHandEye data = MakeSyntheticHandEye(6, 0.0, 0.0, rng);
  const HandEyeResidual exact = ComputeHandEyeResidual(data.exact, data.ee_T_cam);
  EXPECT_LT(exact.rotation_rad, 1e-12);
  EXPECT_LT(exact.translation_cm, 1e-10);
  // A mounting off by 0.05 rad and 2 cm: both residuals become clearly nonzero,
  // the rotation residual of the same order as the error.
  Transform wrong = data.ee_T_cam;
  wrong.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()) * wrong.linear();
  const HandEyeResidual r = ComputeHandEyeResidual(data.exact, wrong);
  EXPECT_GT(r.rotation_rad, 0.005);
  EXPECT_LT(r.rotation_rad, 0.2);
  Transform shifted = data.ee_T_cam;
  shifted.translation() += Eigen::Vector3d(2.0, 0.0, 0.0);
  const HandEyeResidual s = ComputeHandEyeResidual(data.exact, shifted);
  EXPECT_LT(s.rotation_rad, 1e-12);
  EXPECT_GT(s.translation_cm, 0.2);
}

TEST(HandEyeNoise, ErrorStaysBoundedAtRealisticNoise) {
  // 0.002 rad and 0.5 cm (1 sigma per axis) on the camera poses, 10 poses. The
  // accuracy harness measures median 0.16 deg / 0.77 cm for the refined answer
  // (p90 0.25 deg / 1.13 cm); the bounds leave room for the seed, not for a bug.
  std::mt19937 rng(42);
  std::vector<double> rot, trans;
  for (int trial = 0; trial < 20; ++trial) {
    const test::SyntheticHandEye data = MakeSyntheticHandEye(10, 0.002, 0.5, rng);
    const HandEyeResult result = CalibrateHandEye(data.noisy);
    EXPECT_EQ(result.method, HandEyeMethod::kRefined);
    rot.push_back(RotationErrorRad(result.ee_T_cam, data.ee_T_cam));
    trans.push_back(TranslationErrorCm(result.ee_T_cam, data.ee_T_cam));
    EXPECT_LT(rot.back(), 0.6 * M_PI / 180.0) << "trial " << trial;
    EXPECT_LT(trans.back(), 2.5) << "trial " << trial;
  }
  std::sort(rot.begin(), rot.end());
  std::sort(trans.begin(), trans.end());
  EXPECT_LT(rot[10], 0.3 * M_PI / 180.0);
  EXPECT_LT(trans[10], 1.2);
}

TEST(HandEyeNoise, ErrorGrowsGracefullyWithNoise) {
  // Same poses and noise directions, noise scaled by k: the error of the refined
  // answer should scale about linearly (no blow-up, no floor).
  const std::vector<double> scales = {0.0, 0.1, 1.0, 4.0};
  std::vector<double> rot(scales.size(), 0.0), trans(scales.size(), 0.0);
  for (int trial = 0; trial < 10; ++trial) {
    for (size_t k = 0; k < scales.size(); ++k) {
      std::mt19937 rng(100 + trial);
      const test::SyntheticHandEye data =
          MakeSyntheticHandEye(10, 0.002 * scales[k], 0.5 * scales[k], rng);
      const HandEyeResult result = CalibrateHandEye(data.noisy);
      rot[k] += RotationErrorRad(result.ee_T_cam, data.ee_T_cam) / 10.0;
      trans[k] += TranslationErrorCm(result.ee_T_cam, data.ee_T_cam) / 10.0;
    }
  }
  EXPECT_LT(rot[0], 1e-9);
  EXPECT_LT(trans[0], 1e-9);
  for (size_t k = 2; k < scales.size(); ++k) {
    const double ratio = scales[k] / scales[1];
    EXPECT_GT(rot[k], 0.5 * ratio * rot[1]) << "scale " << scales[k];
    EXPECT_LT(rot[k], 2.0 * ratio * rot[1]) << "scale " << scales[k];
    EXPECT_GT(trans[k], 0.5 * ratio * trans[1]) << "scale " << scales[k];
    EXPECT_LT(trans[k], 2.0 * ratio * trans[1]) << "scale " << scales[k];
  }
}

TEST(HandEyeNoise, RefinedFitsAtLeastAsWellAsEveryLinearMethod) {
  // The refinement minimizes HandEyeRefinementCost's objective, started from the
  // best linear answer, so no linear answer may fit the data better.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const test::SyntheticHandEye data = MakeSyntheticHandEye(10, 0.002, 0.5, rng);
    const HandEyeResult result = CalibrateHandEye(data.noisy);
    const double refined_cost = HandEyeRefinementCost(data.noisy, result.ee_T_cam);
    for (const HandEyeSolution& s : result.solutions) {
      ASSERT_TRUE(s.ok) << s.error;
      EXPECT_LE(refined_cost, HandEyeRefinementCost(data.noisy, s.ee_T_cam) + 1e-9)
          << HandEyeMethodName(s.method);
    }
  }
}

TEST(HandEyeReference, SixImagesFromKnownArmMovementsWithTheBaseStill) {
  // docs/method.md §5: six images of a 4 x 4 board of 22 mm squares from known arm
  // movements, the base still. Here: a start pose and five arm movements, each
  // turning the end-effector 10-30 deg about a different axis around the board,
  // at 25-40 cm (the board is small).
  const Transform ee_T_cam = test::TrueEeTCam();
  const Transform base_T_target = test::TrueBaseTTarget();
  const Transform base_T_cam_start =
      base_T_target *
      TransformFromRpyP(Eigen::Vector3d(M_PI, 0.0, 0.0), Eigen::Vector3d(4.4, 4.4, 32.0));
  const std::vector<Eigen::Vector3d> axes = {
      {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, -1, 0.3}, {0.2, 1, -0.4}};
  const std::vector<double> angles_deg = {15, -20, 25, -12, 30};
  std::vector<HandEyePose> poses;
  for (size_t i = 0; i <= axes.size(); ++i) {
    Transform turn = Transform::Identity();
    if (i > 0) {
      // Turn the camera about an axis through the board centre (4.4, 4.4, 0 in the
      // target frame), as an arm keeping the board in view does.
      const Eigen::Vector3d centre = base_T_target * Eigen::Vector3d(4.4, 4.4, 0.0);
      turn.linear() = Eigen::AngleAxisd(angles_deg[i - 1] * M_PI / 180.0, axes[i - 1].normalized())
                          .toRotationMatrix();
      turn.translation() = centre - turn.linear() * centre;
    }
    const Transform base_T_cam = turn * base_T_cam_start;
    HandEyePose pose;
    pose.base_T_ee = base_T_cam * ee_T_cam.inverse();
    pose.cam_T_target = base_T_cam.inverse() * base_T_target;
    poses.push_back(pose);
  }
  ASSERT_EQ(poses.size(), 6u);
  const HandEyeResult exact = CalibrateHandEye(poses);
  EXPECT_LT(RotationErrorRad(exact.ee_T_cam, ee_T_cam), 1e-9);
  EXPECT_LT(TranslationErrorCm(exact.ee_T_cam, ee_T_cam), 1e-9);
  // With the noise of a checkerboard pose (0.002 rad, 0.5 cm) on those six images.
  std::mt19937 rng(9);
  std::vector<HandEyePose> noisy = poses;
  for (HandEyePose& pose : noisy) {
    pose.cam_T_target.linear() = test::RandomSmallRotation(0.002, rng) * pose.cam_T_target.linear();
    pose.cam_T_target.translation() += 0.5 * test::RandomNormal3(rng);
  }
  const HandEyeResult result = CalibrateHandEye(noisy);
  EXPECT_LT(RotationErrorRad(result.ee_T_cam, ee_T_cam), 1.0 * M_PI / 180.0);
  EXPECT_LT(TranslationErrorCm(result.ee_T_cam, ee_T_cam), 3.0);
}

TEST(HandEyeValidation, RejectsFewerThanThreePoses) {
  std::mt19937 rng(4);
  const test::SyntheticHandEye data = MakeSyntheticHandEye(2, 0.0, 0.0, rng);
  ExpectInvalid([&] { CalibrateHandEye(data.exact); }, "at least 3 poses");
  ExpectInvalid([&] { SolveHandEyeKronecker({}); }, "got 0");
  ExpectInvalid([&] { SolveHandEyeOpenCv(data.exact, HandEyeMethod::kTsai); }, "at least 3");
}

TEST(HandEyeValidation, RejectsParallelRotationAxes) {
  // The arm turns only about one axis (a single wrist joint): the camera's offset
  // along that axis cannot be observed.
  const Transform ee_T_cam = test::TrueEeTCam();
  const Transform base_T_target = test::TrueBaseTTarget();
  const Transform base_T_ee0 =
      TransformFromRpyP(Eigen::Vector3d(M_PI, 0.1, 0.2), Eigen::Vector3d(50, 0, 60));
  const Eigen::Vector3d joint_axis_in_ee = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  std::vector<HandEyePose> poses;
  for (double angle_deg : {0.0, 10.0, -15.0, 25.0, 30.0}) {
    Transform turn = Transform::Identity();
    turn.linear() =
        Eigen::AngleAxisd(angle_deg * M_PI / 180.0, joint_axis_in_ee).toRotationMatrix();
    HandEyePose pose;
    pose.base_T_ee = base_T_ee0 * turn;
    pose.cam_T_target = (pose.base_T_ee * ee_T_cam).inverse() * base_T_target;
    poses.push_back(pose);
  }
  ExpectInvalid([&] { CalibrateHandEye(poses); }, "parallel");
  ExpectInvalid([&] { SolveHandEyeKronecker(poses); }, "unobservable");
  // One more movement about a different axis makes the problem well posed.
  HandEyePose extra;
  extra.base_T_ee = base_T_ee0 * Transform(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  extra.cam_T_target = (extra.base_T_ee * ee_T_cam).inverse() * base_T_target;
  poses.push_back(extra);
  const HandEyeResult result = CalibrateHandEye(poses);
  EXPECT_LT(RotationErrorRad(result.ee_T_cam, ee_T_cam), 1e-9);
  EXPECT_LT(TranslationErrorCm(result.ee_T_cam, ee_T_cam), 1e-9);
}

TEST(HandEyeValidation, RejectsTooSmallMotions) {
  std::mt19937 rng(6);
  test::SyntheticHandEye data = MakeSyntheticHandEye(4, 0.0, 0.0, rng);
  for (HandEyePose& pose : data.exact) pose = data.exact[0];  // the arm never moved
  ExpectInvalid([&] { CalibrateHandEye(data.exact); }, "only 0 of the 3 arm motions");
}

TEST(HandEyeValidation, RejectsNonFiniteAndNonRigidPoses) {
  std::mt19937 rng(8);
  const test::SyntheticHandEye data = MakeSyntheticHandEye(5, 0.0, 0.0, rng);
  std::vector<HandEyePose> poses = data.exact;
  poses[2].cam_T_target.translation().x() = std::nan("");
  ExpectInvalid([&] { CalibrateHandEye(poses); }, "pose 2: cam_T_target is not finite");
  poses = data.exact;
  poses[1].base_T_ee.linear() *= 1.01;
  ExpectInvalid([&] { CalibrateHandEye(poses); }, "pose 1: base_T_ee: the rotation block");
  HandEyeOptions options;
  options.camera_translation_sigma_cm = 0.0;
  ExpectInvalid([&] { CalibrateHandEye(data.exact, options); }, "sigmas");
  ExpectInvalid([&] { SolveHandEyeOpenCv(data.exact, HandEyeMethod::kRefined); },
                "not an OpenCV method");
}

TEST(HandEyeNames, AreTheCliKeys) {
  const std::vector<std::string> expected = {"kronecker", "tsai",       "park",   "horaud",
                                             "andreff",   "daniilidis", "refined"};
  ASSERT_EQ(kAllHandEyeMethods.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(HandEyeMethodName(kAllHandEyeMethods[i]), expected[i]);
  }
}

}  // namespace
}  // namespace vsgrasp
