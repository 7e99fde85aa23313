#include "common/math/approach_law.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <random>

#include "common/math/kinematics.h"
#include "common/math/rotation.h"

namespace vsgrasp {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The frame reached from identity by following the body twist xi = [v; w] for
// h seconds, to first order in h (exact in the derivative at h = 0, which is
// all a central difference needs): rotation exp([w h]x), translation v h.
Transform TwistStep(const Vector6d& xi, double h) {
  Transform T = Transform::Identity();
  const Eigen::Vector3d w = xi.tail<3>() * h;
  if (w.norm() > 0.0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  T.translation() = xi.head<3>() * h;
  return T;
}

Eigen::Vector3d LogRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Central-difference body twist of a path a_T_b(h) through the identity at
// h = 0, from its values at +h and -h.
Vector6d BodyTwistByCentralDifference(const Transform& T_plus, const Transform& T_minus, double h) {
  Vector6d xi;
  xi.head<3>() = (T_plus.translation() - T_minus.translation()) / (2.0 * h);
  xi.tail<3>() = (LogRotation(T_plus.linear()) - LogRotation(T_minus.linear())) / (2.0 * h);
  return xi;
}

Eigen::Vector2d Project(const Eigen::Vector3d& P_cam) { return P_cam.head<2>() / P_cam.z(); }

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond qu(n(rng), n(rng), n(rng), n(rng));
  return qu.normalized().toRotationMatrix();
}

// A camera on the gripper looking along the gripper's approach axis a (z of
// {E}): optical axis z_c close to z_E (tilted 3 degrees toward the jaws), image
// x rotated a quarter turn from n, mounted 5 cm off the axis and 12 cm behind
// the fingertips. Realistic enough for a Powercube wrist camera, and generic
// (no zero entries) so that no term of the twist transform is tested as 0.
Transform WristCamera() {
  Transform ee_T_cam = Transform::Identity();
  ee_T_cam.linear() = RotZ(M_PI / 2) * RotX(0.05);
  ee_T_cam.translation() = Eigen::Vector3d(5.0, 1.0, -12.0);
  return ee_T_cam;
}

// An arm posture (theta4, theta5, theta6) with the camera (WristCamera) 36 cm
// ahead of the base's turning axis and 29 cm above the plane z0 = 0, looking
// forward (9 degrees left, 6 down), away from the theta5 = 0 wrist singularity.
Eigen::Vector3d ForwardLookingArm() { return Eigen::Vector3d(1.0, 0.25, -0.65); }

// ---------------------------------------------------------------------------
// Interaction matrix.

TEST(PointInteractionMatrix, MatchesFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-0.5, 0.5), depth(20.0, 300.0);
  const double h = 1e-5;
  for (int trial = 0; trial < 50; ++trial) {
    const double Z = depth(rng);
    const Eigen::Vector3d P(xy(rng) * Z, xy(rng) * Z, Z);  // in {c}
    const Eigen::Vector2d m = Project(P);
    InteractionMatrix L;
    ASSERT_EQ(PointInteractionMatrix(m.x(), m.y(), Z, &L), ApproachStatus::kOk);
    for (int k = 0; k < 6; ++k) {
      const Vector6d xi = Vector6d::Unit(k);
      // The camera moves to c' = c * TwistStep; the static point seen from c'.
      const Eigen::Vector2d m_plus = Project(TwistStep(xi, h).inverse() * P);
      const Eigen::Vector2d m_minus = Project(TwistStep(xi, -h).inverse() * P);
      const Eigen::Vector2d fd = (m_plus - m_minus) / (2.0 * h);
      EXPECT_NEAR((fd - L.col(k)).norm(), 0.0, 1e-7 * (1.0 + fd.norm()))
          << "trial " << trial << " column " << k;
    }
    // docs/method.md writes -(1 + y^2) in row 1 of the w_y column; the projection
    // says -(1 + x^2). Show that docs/method.md's entry is wrong wherever x^2 != y^2.
    if (std::abs(m.x() * m.x() - m.y() * m.y()) > 0.05) {
      const Eigen::Vector2d fd_wy = (Project(TwistStep(Vector6d::Unit(4), h).inverse() * P) -
                                     Project(TwistStep(Vector6d::Unit(4), -h).inverse() * P)) /
                                    (2.0 * h);
      EXPECT_GT(std::abs(fd_wy.x() - (-(1.0 + m.y() * m.y()))), 0.04);
    }
  }
}

TEST(PointInteractionMatrix, RejectsDegenerateInput) {
  InteractionMatrix L = InteractionMatrix::Constant(3.0);
  EXPECT_EQ(PointInteractionMatrix(0.1, 0.2, 0.0, &L), ApproachStatus::kBadDepth);
  EXPECT_EQ(PointInteractionMatrix(0.1, 0.2, -5.0, &L), ApproachStatus::kBadDepth);
  EXPECT_EQ(PointInteractionMatrix(0.1, 0.2, kNaN, &L), ApproachStatus::kBadDepth);
  EXPECT_EQ(PointInteractionMatrix(0.1, 0.2, kInf, &L), ApproachStatus::kBadDepth);
  EXPECT_EQ(PointInteractionMatrix(kNaN, 0.2, 30.0, &L), ApproachStatus::kBadFeature);
  EXPECT_EQ(PointInteractionMatrix(0.1, -kInf, 30.0, &L), ApproachStatus::kBadFeature);
  EXPECT_EQ(PointInteractionMatrix(1e200, 1e200, 30.0, &L), ApproachStatus::kNonFinite);
  EXPECT_TRUE((L.array() == 3.0).all()) << "a failed call must not write its output";
}

// ---------------------------------------------------------------------------
// Twist transform.

TEST(TwistTransformCamFromEe, MatchesFiniteDifferencesOfComposedPoses) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    Transform ee_T_cam = Transform::Identity();
    ee_T_cam.linear() = RandomRotation(rng);
    ee_T_cam.translation() = 10.0 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    Vector6d xi_ee;  // twist of {E} in {E}: cm/s, rad/s
    for (int k = 0; k < 6; ++k) xi_ee(k) = n(rng);
    // {E} moves to E(h) = E * TwistStep(xi_ee, h); the camera rides along, so
    // c0_T_c(h) = (E_T_c)^-1 TwistStep(xi_ee, h) E_T_c, whose derivative at
    // h = 0 is the camera's twist in {c}.
    const Transform c_plus = ee_T_cam.inverse() * TwistStep(xi_ee, h) * ee_T_cam;
    const Transform c_minus = ee_T_cam.inverse() * TwistStep(xi_ee, -h) * ee_T_cam;
    const Vector6d fd = BodyTwistByCentralDifference(c_plus, c_minus, h);
    const Vector6d xi_cam = TwistTransformCamFromEe(ee_T_cam) * xi_ee;
    EXPECT_NEAR((fd - xi_cam).norm(), 0.0, 1e-6 * (1.0 + fd.norm())) << "trial " << trial;
  }
}

TEST(TwistTransformCamFromEe, HandWorkedLeverArm) {
  // Camera 10 cm along z_E, same orientation: spinning {E} about x_E at 1 rad/s
  // moves the camera origin with w x t = (1,0,0) x (0,0,10) = (0,-10,0) cm/s.
  Transform ee_T_cam = Transform::Identity();
  ee_T_cam.translation() = Eigen::Vector3d(0.0, 0.0, 10.0);
  Vector6d xi_ee = Vector6d::Zero();
  xi_ee(3) = 1.0;
  Vector6d expected;
  expected << 0.0, -10.0, 0.0, 1.0, 0.0, 0.0;
  EXPECT_NEAR((TwistTransformCamFromEe(ee_T_cam) * xi_ee - expected).norm(), 0.0, 1e-12);
  // A camera rotated a quarter turn about z_E sees a translation along x_E as
  // one along -y_c.
  ee_T_cam = Transform::Identity();
  ee_T_cam.linear() = RotZ(M_PI / 2);
  xi_ee = Vector6d::Unit(0);
  expected = -Vector6d::Unit(1);
  EXPECT_NEAR((TwistTransformCamFromEe(ee_T_cam) * xi_ee - expected).norm(), 0.0, 1e-12);
}

// ---------------------------------------------------------------------------
// L_cm through forward kinematics.

// Central differences of FK(q) as a body twist, column by column: the
// reference for E_J(q).
Jacobian JacobianByFiniteDifferences(const JointVector& q, double h) {
  const Transform T0 = ForwardKinematics(q);
  Jacobian J;
  for (int i = 0; i < 6; ++i) {
    const Transform plus = T0.inverse() * ForwardKinematics(q + h * JointVector::Unit(i));
    const Transform minus = T0.inverse() * ForwardKinematics(q - h * JointVector::Unit(i));
    J.col(i) = BodyTwistByCentralDifference(plus, minus, h);
  }
  return J;
}

TEST(FeatureJointJacobian, EndEffectorJacobianIsValidAtZeroBaseJoints) {
  // The practical reading evaluates E_J at d2 = 0, the edge of docs/method.md's range.
  const JointVector q = ApproachJointVector(ForwardLookingArm());
  const Jacobian J = EndEffectorJacobian(q);
  ASSERT_TRUE(J.allFinite());
  EXPECT_NEAR((J - JacobianByFiniteDifferences(q, 1e-6)).norm(), 0.0, 1e-5 * (1.0 + J.norm()));
  // theta1 and theta3 then turn about the same vertical axis: equal columns,
  // which is why the law can leave theta3 out without losing rank.
  EXPECT_NEAR((J.col(0) - J.col(2)).norm(), 0.0, 1e-9);
}

TEST(FeatureJointJacobian, MatchesFiniteDifferencesThroughForwardKinematics) {
  const Transform ee_T_cam = WristCamera();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-2.5, 2.5), feature(-0.4, 0.4), depth(30.0, 250.0),
      reach(0.0, 200.0);
  std::vector<JointVector> postures;
  postures.push_back(ApproachJointVector(ForwardLookingArm()));  // d2 = 0 exactly
  for (int k = 0; k < 20; ++k) {
    JointVector q;
    q << angle(rng), reach(rng), angle(rng), angle(rng), angle(rng), angle(rng);
    postures.push_back(q);
  }
  const double h = 1e-6;
  for (const JointVector& q : postures) {
    const Transform base_T_cam = ForwardKinematics(q) * ee_T_cam;
    const Eigen::Vector2d m(feature(rng), feature(rng));
    const double Z = depth(rng);
    // A point static in {0}, seen at m with depth Z from the current camera.
    const Eigen::Vector3d P_base = base_T_cam * Eigen::Vector3d(m.x() * Z, m.y() * Z, Z);
    FeatureJacobian L_cm;
    ASSERT_EQ(FeatureJointJacobian(m, Z, q, ee_T_cam, &L_cm), ApproachStatus::kOk);
    for (int i = 0; i < 6; ++i) {
      auto seen = [&](double step) {
        const Transform T = ForwardKinematics(q + step * JointVector::Unit(i)) * ee_T_cam;
        return Project(T.inverse() * P_base);
      };
      const Eigen::Vector2d fd = (seen(h) - seen(-h)) / (2.0 * h);
      EXPECT_NEAR((fd - L_cm.col(i)).norm(), 0.0, 1e-5 * (1.0 + fd.norm()))
          << "joint " << i << " at q = " << q.transpose();
    }
  }
}

TEST(FeatureJointJacobian, RejectsDegenerateInput) {
  const JointVector q = ApproachJointVector(ForwardLookingArm());
  FeatureJacobian L;
  EXPECT_EQ(FeatureJointJacobian({0.1, 0.1}, 0.0, q, WristCamera(), &L), ApproachStatus::kBadDepth);
  EXPECT_EQ(FeatureJointJacobian({kNaN, 0.1}, 30.0, q, WristCamera(), &L),
            ApproachStatus::kBadFeature);
  JointVector q_bad = q;
  q_bad(4) = kNaN;
  EXPECT_EQ(FeatureJointJacobian({0.1, 0.1}, 30.0, q_bad, WristCamera(), &L),
            ApproachStatus::kBadPose);
  Transform cam_bad = WristCamera();
  cam_bad.translation().x() = kInf;
  EXPECT_EQ(FeatureJointJacobian({0.1, 0.1}, 30.0, q, cam_bad, &L), ApproachStatus::kBadPose);
}

// ---------------------------------------------------------------------------
// Depth from area.

TEST(EstimateDepthFromArea, InvertsTheInverseSquareArea) {
  // A mark of 1200 px^2 at 100 cm; desired depth (true) 31 cm.
  auto area_at = [](double Z) { return 1200.0 * (100.0 / Z) * (100.0 / Z); };
  const double desired_area = area_at(31.0);
  for (double Z : {31.0, 43.8, 80.0, 150.0, 300.0}) {
    double z_hat = 0.0;
    ASSERT_EQ(EstimateDepthFromArea(area_at(Z), desired_area, 31.0, &z_hat), ApproachStatus::kOk);
    EXPECT_NEAR(z_hat, Z, 1e-9 * Z);
    // A wrong Z* (the reference's 25 cm) scales every estimate by 25/31.
    ASSERT_EQ(EstimateDepthFromArea(area_at(Z), desired_area, 25.0, &z_hat), ApproachStatus::kOk);
    EXPECT_NEAR(z_hat, Z * 25.0 / 31.0, 1e-9 * Z);
  }
}

TEST(EstimateDepthFromArea, RejectsDegenerateInput) {
  double z = 42.0;
  EXPECT_EQ(EstimateDepthFromArea(0.0, 100.0, 25.0, &z), ApproachStatus::kBadArea);
  EXPECT_EQ(EstimateDepthFromArea(-1.0, 100.0, 25.0, &z), ApproachStatus::kBadArea);
  EXPECT_EQ(EstimateDepthFromArea(100.0, 0.0, 25.0, &z), ApproachStatus::kBadArea);
  EXPECT_EQ(EstimateDepthFromArea(kNaN, 100.0, 25.0, &z), ApproachStatus::kBadArea);
  EXPECT_EQ(EstimateDepthFromArea(100.0, kInf, 25.0, &z), ApproachStatus::kBadArea);
  EXPECT_EQ(EstimateDepthFromArea(100.0, 100.0, 0.0, &z), ApproachStatus::kBadDepth);
  EXPECT_EQ(EstimateDepthFromArea(100.0, 100.0, kNaN, &z), ApproachStatus::kBadDepth);
  // Finite inputs whose ratio overflows.
  EXPECT_EQ(EstimateDepthFromArea(1e-300, 1e300, 25.0, &z), ApproachStatus::kBadDepth);
  EXPECT_EQ(z, 42.0) << "a failed call must not write its output";
}

// ---------------------------------------------------------------------------
// Pseudo-inverse.

TEST(PseudoInverse2x4, MatchesEigenPseudoInverseAndPenroseConditions) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix<double, 2, 4> A;
    for (int k = 0; k < 8; ++k) A(k) = n(rng);
    Eigen::Matrix<double, 4, 2> P;
    ASSERT_EQ(PseudoInverse2x4(A, &P), ApproachStatus::kOk);
    const Eigen::MatrixXd reference =
        Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(A).pseudoInverse();
    EXPECT_NEAR((P - reference).norm(), 0.0, 1e-10 * reference.norm());
    EXPECT_NEAR((A * P - Eigen::Matrix2d::Identity()).norm(), 0.0, 1e-12);
    const Eigen::Matrix4d PA = P * A;
    EXPECT_NEAR((PA - PA.transpose()).norm(), 0.0, 1e-12);
  }
}

TEST(PseudoInverse2x4, RejectsRankDeficientAndNonFinite) {
  Eigen::Matrix<double, 4, 2> P = Eigen::Matrix<double, 4, 2>::Constant(9.0);
  Eigen::Matrix<double, 2, 4> A;
  A << 1, 2, 3, 4, 2, 4, 6, 8;  // rank 1
  EXPECT_EQ(PseudoInverse2x4(A, &P), ApproachStatus::kRankDeficient);
  A.row(1) += 1e-9 * Eigen::RowVector4d(1, -1, 1, -1);  // sigma ratio ~1e-10
  EXPECT_EQ(PseudoInverse2x4(A, &P), ApproachStatus::kRankDeficient);
  EXPECT_EQ(PseudoInverse2x4(Eigen::Matrix<double, 2, 4>::Zero(), &P),
            ApproachStatus::kRankDeficient);
  A(0, 0) = kNaN;
  EXPECT_EQ(PseudoInverse2x4(A, &P), ApproachStatus::kNonFinite);
  EXPECT_TRUE((P.array() == 9.0).all()) << "a failed call must not write its output";
  // Well conditioned but tiny is still full rank (the test is relative).
  A << 1e-6, 0, 0, 0, 0, 1e-6, 0, 0;
  EXPECT_EQ(PseudoInverse2x4(A, &P), ApproachStatus::kOk);
  EXPECT_NEAR(P(0, 0), 1e6, 1e-3);
}

// ---------------------------------------------------------------------------
// The law.

ApproachFeatures Features(double x, double y, double area) {
  ApproachFeatures f;
  f.center_normalized = Eigen::Vector2d(x, y);
  f.area = area;
  return f;
}

TEST(ApproachGains, DefaultsAndUnits) {
  const ApproachGains g;
  EXPECT_EQ(g.alpha, 0.5);
  EXPECT_EQ(g.lambda1, 0.01);
  EXPECT_EQ(g.lambda, 0.15);
  EXPECT_EQ(g.desired_depth_cm, 25.0);
  EXPECT_EQ(ValidateGains(g), ApproachStatus::kOk);
  EXPECT_NEAR(ForwardSpeedCmPerS(g), 10.0, 1e-12);  // 0.01 m per 0.1 s
  EXPECT_NEAR(CenteringRatePerS(g), 1.5, 1e-12);
  ApproachGains si = g;
  si.time_unit_s = 1.0;  // the plain m/s reading
  EXPECT_NEAR(ForwardSpeedCmPerS(si), 1.0, 1e-12);
  ApproachGains fixed = g;
  fixed.forward_speed_cm_s = 25.0;
  EXPECT_NEAR(ForwardSpeedCmPerS(fixed), 25.0, 1e-12);
  EXPECT_NEAR(CenteringRatePerS(fixed), 1.5, 1e-12);
}

TEST(ComputeApproachLaw, DrivesForwardWhileFarAndSwitchesAtTheArea) {
  const ApproachGains gains;
  const JointVector q = ApproachJointVector(ForwardLookingArm());
  const ApproachFeatures desired = Features(0.0, 0.0, 1000.0);
  const double v = ForwardSpeedCmPerS(gains);

  // Far: area a tenth of the desired one.
  ApproachCommand far =
      ComputeApproachLaw(Features(0.1, -0.05, 100.0), desired, q, WristCamera(), gains);
  ASSERT_EQ(far.status, ApproachStatus::kOk);
  EXPECT_FALSE(far.switch_to_grasp);
  EXPECT_DOUBLE_EQ(far.area_error, 100.0 - 500.0);
  EXPECT_DOUBLE_EQ(far.qdot(1), v);  // forward
  EXPECT_EQ(far.qdot(2), 0.0);       // theta3 unused
  EXPECT_NEAR(far.depth_estimate_cm, 25.0 * std::sqrt(10.0), 1e-9);
  EXPECT_NEAR((far.center_error - Eigen::Vector2d(0.1, -0.05)).norm(), 0.0, 1e-15);

  // Exactly at alpha m00*: switch, no forward motion (sgn(0) = 0).
  ApproachCommand at =
      ComputeApproachLaw(Features(0.0, 0.0, 500.0), desired, q, WristCamera(), gains);
  ASSERT_EQ(at.status, ApproachStatus::kOk);
  EXPECT_TRUE(at.switch_to_grasp);
  EXPECT_EQ(at.qdot(1), 0.0);
  EXPECT_NEAR(at.qdot.norm(), 0.0, 1e-15) << "centred and at the area: nothing to do";

  // Past it: still switched; the literal law would back off.
  ApproachCommand near =
      ComputeApproachLaw(Features(0.0, 0.0, 800.0), desired, q, WristCamera(), gains);
  ASSERT_EQ(near.status, ApproachStatus::kOk);
  EXPECT_TRUE(near.switch_to_grasp);
  EXPECT_DOUBLE_EQ(near.qdot(1), -v);
}

TEST(ComputeApproachLaw, CentringRatesCancelDrivingAndDecayTheError) {
  // To first order, L_cm qdot = -lambda e1: the drive's image motion is
  // cancelled and the centre error decays at the centring rate.
  const ApproachGains gains;
  const JointVector q = ApproachJointVector(ForwardLookingArm());
  const ApproachFeatures desired = Features(0.03, -0.02, 2000.0);
  for (const ApproachFeatures& current :
       {Features(0.2, 0.1, 150.0), Features(-0.3, 0.25, 400.0), Features(0.03, -0.02, 90.0)}) {
    const ApproachCommand cmd = ComputeApproachLaw(current, desired, q, WristCamera(), gains);
    ASSERT_EQ(cmd.status, ApproachStatus::kOk);
    FeatureJacobian L_cm;
    ASSERT_EQ(FeatureJointJacobian(current.center_normalized, cmd.depth_estimate_cm, q,
                                   WristCamera(), &L_cm),
              ApproachStatus::kOk);
    const Eigen::Vector2d e1 = current.center_normalized - desired.center_normalized;
    EXPECT_NEAR((L_cm * cmd.qdot + CenteringRatePerS(gains) * e1).norm(), 0.0, 1e-12);
    EXPECT_GT(cmd.qdot(1), 0.0);
    EXPECT_EQ(cmd.qdot(2), 0.0);
    // With the mark already centred, the non-drive joints still move: they
    // cancel the image motion that driving forward causes (nonzero off the
    // optical axis only).
    if (e1.norm() == 0.0) {
      EXPECT_GT(cmd.qdot.norm(), cmd.qdot(1));
    }
  }
}

TEST(ComputeApproachLaw, DegenerateInputGivesStatusAndZeroRates) {
  const ApproachGains gains;
  const JointVector q = ApproachJointVector(ForwardLookingArm());
  const Transform cam = WristCamera();
  const ApproachFeatures desired = Features(0.0, 0.0, 1000.0);
  struct Case {
    ApproachFeatures current, desired;
    JointVector q;
    Transform cam;
    ApproachGains gains;
    ApproachStatus expected;
  };
  std::vector<Case> cases;
  auto add = [&](ApproachFeatures c, ApproachFeatures d, JointVector qq, Transform t,
                 ApproachGains g, ApproachStatus s) {
    cases.push_back({c, d, qq, t, g, s});
  };
  add(Features(0.1, 0.1, 0.0), desired, q, cam, gains, ApproachStatus::kBadArea);
  add(Features(0.1, 0.1, -3.0), desired, q, cam, gains, ApproachStatus::kBadArea);
  add(Features(0.1, 0.1, kNaN), desired, q, cam, gains, ApproachStatus::kBadArea);
  add(Features(0.1, 0.1, 100.0), Features(0, 0, 0.0), q, cam, gains, ApproachStatus::kBadArea);
  add(Features(kNaN, 0.1, 100.0), desired, q, cam, gains, ApproachStatus::kBadFeature);
  add(Features(0.1, 0.1, 100.0), Features(kInf, 0, 1000.0), q, cam, gains,
      ApproachStatus::kBadFeature);
  add(Features(1e200, 1e200, 100.0), desired, q, cam, gains, ApproachStatus::kNonFinite);
  JointVector q_nan = q;
  q_nan(3) = kNaN;
  add(Features(0.1, 0.1, 100.0), desired, q_nan, cam, gains, ApproachStatus::kBadPose);
  Transform cam_nan = cam;
  cam_nan.linear()(1, 1) = kNaN;
  add(Features(0.1, 0.1, 100.0), desired, q, cam_nan, gains, ApproachStatus::kBadPose);
  for (auto mutate : std::vector<void (*)(ApproachGains*)>{
           [](ApproachGains* g) { g->alpha = 0.0; }, [](ApproachGains* g) { g->lambda = -0.1; },
           [](ApproachGains* g) { g->lambda1 = kNaN; },
           [](ApproachGains* g) { g->desired_depth_cm = 0.0; },
           [](ApproachGains* g) { g->time_unit_s = 0.0; },
           [](ApproachGains* g) { g->time_unit_s = 1e-320; },  // speed overflows
           [](ApproachGains* g) { g->forward_speed_cm_s = -1.0; }}) {
    ApproachGains g = gains;
    mutate(&g);
    add(Features(0.1, 0.1, 100.0), desired, q, cam, g, ApproachStatus::kBadGains);
  }
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const ApproachCommand cmd = ComputeApproachLaw(c.current, c.desired, c.q, c.cam, c.gains);
    EXPECT_EQ(cmd.status, c.expected) << "case " << k << ": " << ToString(cmd.status);
    EXPECT_TRUE(cmd.qdot.allFinite()) << "case " << k;
    EXPECT_EQ(cmd.qdot.norm(), 0.0) << "case " << k;
    const UnicycleApproachCommand u =
        ComputeUnicycleApproach(c.current, c.desired, c.q.tail<3>(), c.cam, c.gains);
    EXPECT_EQ(u.v_cm_s, 0.0);
    EXPECT_EQ(u.w_rad_s, 0.0);
    EXPECT_EQ(u.arm_rates_rad_s.norm(), 0.0);
  }
  // The switch is still reported when only the centring part fails.
  const ApproachCommand late =
      ComputeApproachLaw(Features(kNaN, 0.0, 900.0), desired, q, cam, gains);
  EXPECT_EQ(late.status, ApproachStatus::kBadFeature);
  EXPECT_TRUE(late.switch_to_grasp);
}

TEST(ComputeUnicycleApproach, SplitsTheLawAtZeroBaseJoints) {
  const ApproachGains gains;
  const Eigen::Vector3d arm = ForwardLookingArm();
  const JointVector q = ApproachJointVector(arm);
  EXPECT_EQ(q.head<3>().norm(), 0.0);
  EXPECT_EQ(q.tail<3>(), arm);
  const ApproachFeatures current = Features(0.15, -0.1, 120.0), desired = Features(0, 0, 900.0);
  const UnicycleApproachCommand u =
      ComputeUnicycleApproach(current, desired, arm, WristCamera(), gains);
  const ApproachCommand law = ComputeApproachLaw(current, desired, q, WristCamera(), gains);
  ASSERT_EQ(u.law.status, ApproachStatus::kOk);
  EXPECT_EQ(u.v_cm_s, law.qdot(1));
  EXPECT_EQ(u.w_rad_s, law.qdot(0));
  EXPECT_EQ(u.arm_rates_rad_s, law.qdot.tail<3>());
  EXPECT_DOUBLE_EQ(u.v_cm_s, ForwardSpeedCmPerS(gains));
}

// ---------------------------------------------------------------------------
// Kinematic closed loop: a unicycle base plus the arm, integrated at 100 Hz
// with the law every cycle, a static mark ahead in the world, the camera pose
// from FK and the hand-eye transform, the image from an ideal pinhole.

struct LoopCase {
  const char* name;
  double ahead_cm;                // mark ahead of the robot (along its initial heading)
  double left_cm;                 // and to its left
  double height_cm;               // mark centre above the floor plane of {0}
  double guess_desired_depth_cm;  // Z* given to the law
  Eigen::Vector2d desired_center;
  double max_center_error;  // allowed |e1| at the switch (normalized)
};

struct LoopResult {
  bool switched = false;
  bool stayed_in_view = true;
  double time_s = 0.0;
  double final_depth_cm = 0.0;
  double max_arm_change_rad = 0.0;
  Eigen::Vector2d final_center_error = Eigen::Vector2d::Constant(kNaN);
  // The first-order lag a wrong Z* predicts at the switch (see the test).
  Eigen::Vector2d predicted_lag = Eigen::Vector2d::Constant(kNaN);
  ApproachStatus status = ApproachStatus::kOk;
};

constexpr double kTrueDesiredDepthCm = 31.0;  // the reference's true value

LoopResult RunClosedLoop(const LoopCase& c) {
  const Transform ee_T_cam = WristCamera();
  // Reference intrinsics (docs/method.md §5) only to check the mark stays in the image.
  const double fx = 816.09924, fy = 800.56461, cx = 391.05409, cy = 221.07601;
  // A mark of fixed size: 1500 px^2 seen at 100 cm.
  auto area_at = [](double Z) { return 1500.0 * (100.0 / Z) * (100.0 / Z); };
  ApproachFeatures desired;
  desired.center_normalized = c.desired_center;
  desired.area = area_at(kTrueDesiredDepthCm);
  ApproachGains gains;
  gains.desired_depth_cm = c.guess_desired_depth_cm;

  const Eigen::Vector3d P_world(c.ahead_cm, c.left_cm, c.height_cm);
  double x = 0.0, y = 0.0, yaw = 0.0;  // base pose in the world (cm, rad)
  const Eigen::Vector3d arm0 = ForwardLookingArm();
  Eigen::Vector3d arm = arm0;
  const double dt = 0.01;
  LoopResult r;
  JointVector last_qdot = JointVector::Zero();
  for (int step = 0; step < 6000; ++step) {  // 60 s at most
    Transform world_T_base = Transform::Identity();
    world_T_base.linear() = RotZ(yaw);
    world_T_base.translation() = Eigen::Vector3d(x, y, 0.0);
    const Transform world_T_cam =
        world_T_base * ForwardKinematics(ApproachJointVector(arm)) * ee_T_cam;
    const Eigen::Vector3d P_cam = world_T_cam.inverse() * P_world;
    if (P_cam.z() <= 0.0) {
      r.stayed_in_view = false;
      break;
    }
    ApproachFeatures current;
    current.center_normalized = Project(P_cam);
    current.area = area_at(P_cam.z());
    const double u = fx * current.center_normalized.x() + cx;
    const double v = fy * current.center_normalized.y() + cy;
    if (u < 0.0 || u > 640.0 || v < 0.0 || v > 480.0) r.stayed_in_view = false;

    const UnicycleApproachCommand cmd =
        ComputeUnicycleApproach(current, desired, arm, ee_T_cam, gains);
    r.status = cmd.law.status;
    r.final_depth_cm = P_cam.z();
    r.final_center_error = cmd.law.center_error;
    r.time_s = step * dt;
    if (cmd.law.status != ApproachStatus::kOk) break;
    if (cmd.law.switch_to_grasp) {
      r.switched = true;
      // e1dot = L_true qdot = -lambda e1 + (L_true - L_hat) qdot, so a
      // quasi-static e1 sits at (L_true - L_hat) qdot / lambda.
      const JointVector q = ApproachJointVector(arm);
      FeatureJacobian L_true, L_hat;
      if (FeatureJointJacobian(current.center_normalized, P_cam.z(), q, ee_T_cam, &L_true) ==
              ApproachStatus::kOk &&
          FeatureJointJacobian(current.center_normalized, cmd.law.depth_estimate_cm, q, ee_T_cam,
                               &L_hat) == ApproachStatus::kOk) {
        r.predicted_lag = (L_true - L_hat) * last_qdot / CenteringRatePerS(gains);
      }
      break;
    }
    last_qdot = cmd.law.qdot;
    // Unicycle, midpoint heading (exact for straight segments, O(dt^3) on arcs).
    const double yaw_mid = yaw + 0.5 * cmd.w_rad_s * dt;
    x += cmd.v_cm_s * std::cos(yaw_mid) * dt;
    y += cmd.v_cm_s * std::sin(yaw_mid) * dt;
    yaw += cmd.w_rad_s * dt;
    arm += cmd.arm_rates_rad_s * dt;
    r.max_arm_change_rad = std::max(r.max_arm_change_rad, (arm - arm0).cwiseAbs().maxCoeff());
  }
  return r;
}

class ApproachClosedLoop : public ::testing::TestWithParam<LoopCase> {};

TEST_P(ApproachClosedLoop, CentresTheMarkAndReachesTheSwitchingArea) {
  const LoopCase& c = GetParam();
  const LoopResult r = RunClosedLoop(c);
  ASSERT_EQ(r.status, ApproachStatus::kOk) << ToString(r.status);
  EXPECT_TRUE(r.stayed_in_view);
  ASSERT_TRUE(r.switched) << "no switch after " << r.time_s << " s, depth " << r.final_depth_cm;
  // Centred. With the true Z* the law's model is exact and e1 decays to
  // numerical noise: 1e-3 normalized is under a pixel at f = 816 px. With the
  // reference's wrong guess (25 cm for 31 cm) the translational columns of
  // L_cm are 24% off, so part of the drive's image motion is not cancelled;
  // the proportional loop then lags by about |dL qdot| / lambda, which grows
  // as 1/Z toward the switch: a few pixels (1e-2 is 8 px), not a failure to
  // centre. The switch itself does not depend on Z*.
  EXPECT_LT(r.final_center_error.norm(), c.max_center_error) << r.final_center_error.transpose();
  // And the residual is the predicted lag (within the quasi-static
  // approximation), not an unexplained bias.
  EXPECT_LT((r.final_center_error - r.predicted_lag).norm(), 0.35 * r.predicted_lag.norm() + 2e-4)
      << "e1 " << r.final_center_error.transpose() << " predicted " << r.predicted_lag.transpose();
  // m00 = alpha m00* with m00 ~ 1/Z^2: Z = Z_true* / sqrt(alpha), whatever Z*.
  EXPECT_NEAR(r.final_depth_cm, kTrueDesiredDepthCm / std::sqrt(0.5), 0.3);
  // Tens of seconds for 1-3 m at the default reading of lambda1 (10 cm/s).
  EXPECT_GT(r.time_s, 3.0);
  EXPECT_LT(r.time_s, 40.0);
  EXPECT_LT(r.max_arm_change_rad, 1.5);
}

INSTANTIATE_TEST_SUITE_P(
    Approach, ApproachClosedLoop,
    ::testing::Values(
        LoopCase{"Near_Left_WrongGuess", 150.0, 30.0, 20.0, 25.0, {0.0, 0.0}, 1e-2},
        LoopCase{"Mid_Right_WrongGuess", 200.0, -40.0, 35.0, 25.0, {0.0, 0.0}, 1e-2},
        LoopCase{"Far_Left_WrongGuess", 300.0, 80.0, 10.0, 25.0, {0.0, 0.0}, 1e-2},
        LoopCase{"Far_OffCentreGoal_WrongGuess", 280.0, -60.0, 25.0, 25.0, {0.05, -0.04}, 1e-2},
        LoopCase{"Near_Left_TrueGuess", 150.0, 30.0, 20.0, kTrueDesiredDepthCm, {0.0, 0.0}, 1e-3},
        LoopCase{"Mid_Right_TrueGuess", 200.0, -40.0, 35.0, kTrueDesiredDepthCm, {0.0, 0.0}, 1e-3},
        LoopCase{"Far_Left_TrueGuess", 300.0, 80.0, 10.0, kTrueDesiredDepthCm, {0.0, 0.0}, 1e-3},
        LoopCase{"Far_OffCentreGoal_TrueGuess",
                 280.0,
                 -60.0,
                 25.0,
                 kTrueDesiredDepthCm,
                 {0.05, -0.04},
                 1e-3}),
    [](const ::testing::TestParamInfo<LoopCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace vsgrasp
