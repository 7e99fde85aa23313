#include "common/math/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace vsgrasp {
namespace {

// ---------------------------------------------------------------------------
// Independent references: the generic modified-DH product of docs/method.md §2's table
// and docs/method.md's printed formulas, written out literally.
// ---------------------------------------------------------------------------

struct DhRow {
  double alpha, a, theta_offset, d_offset;
  int joint;  // index into q, or -1 for the fixed tool row
  bool prismatic;
};

// docs/method.md §2, rows 1..6 and the tool row.
const std::array<DhRow, 7> kDhTable = {{
    {0.0, 0.0, M_PI / 2, 0.0, 0, false},
    {M_PI / 2, 0.0, 0.0, 0.0, 1, true},
    {-M_PI / 2, 0.0, -M_PI / 2, 25.0, 2, false},
    {-M_PI / 2, -6.5, 0.0, 0.0, 3, false},
    {M_PI / 2, 6.5, 0.0, 28.5, 4, false},
    {M_PI / 2, 0.0, 0.0, 0.0, 5, false},
    {-M_PI / 2, 0.0, 0.0, 28.0, -1, false},
}};

// RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
Transform DhLink(const DhRow& row, const JointVector& q) {
  const double theta = row.theta_offset + (row.joint >= 0 && !row.prismatic ? q[row.joint] : 0.0);
  const double d = row.d_offset + (row.prismatic ? q[row.joint] : 0.0);
  Transform rot_x = Transform::Identity(), trans_x = Transform::Identity();
  Transform rot_z = Transform::Identity(), trans_z = Transform::Identity();
  rot_x.linear() = RotX(row.alpha);
  trans_x.translation() = Eigen::Vector3d(row.a, 0, 0);
  rot_z.linear() = RotZ(theta);
  trans_z.translation() = Eigen::Vector3d(0, 0, d);
  return rot_x * trans_x * rot_z * trans_z;
}

// Product of the DH rows from row `first_row` (1-based) through the tool row:
// DhChain(q, i + 1) = iT_E, so DhChain(q, 1) = 0T_E.
Transform DhChain(const JointVector& q, int first_row) {
  Transform T = Transform::Identity();
  for (int i = first_row - 1; i < 7; ++i) T = T * DhLink(kDhTable[i], q);
  return T;
}

// 0T_i for i = 0..6 (frame i of the DH table; 0 is the base).
Transform DhBaseToLink(const JointVector& q, int link) {
  Transform T = Transform::Identity();
  for (int i = 0; i < link; ++i) T = T * DhLink(kDhTable[i], q);
  return T;
}

// docs/method.md §2's n o a p, typed in as printed.
Transform MethodClosedForm(const JointVector& q) {
  const double c1 = std::cos(q[0]), s1 = std::sin(q[0]), d2 = q[1];
  const double c13 = std::cos(q[0] + q[2]), s13 = std::sin(q[0] + q[2]);
  const double c4 = std::cos(q[3]), s4 = std::sin(q[3]);
  const double c5 = std::cos(q[4]), s5 = std::sin(q[4]);
  const double c6 = std::cos(q[5]), s6 = std::sin(q[5]);
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M(0, 0) = c13 * c4 * c5 * c6 + c13 * s4 * s6 - s13 * s5 * c6;
  M(1, 0) = s13 * c4 * c5 * c6 + s13 * s4 * s6 + c13 * s5 * c6;
  M(2, 0) = -s4 * c5 * c6 + c4 * s6;
  M(0, 1) = -c13 * c4 * s5 - s13 * c5;
  M(1, 1) = -s13 * c4 * s5 + c13 * c5;
  M(2, 1) = s4 * s5;
  M(0, 2) = -c13 * c4 * c5 * s6 + c13 * s4 * c6 + s13 * s5 * s6;
  M(1, 2) = -s13 * c4 * c5 * s6 + s13 * s4 * c6 - c13 * s5 * s6;
  M(2, 2) = s4 * c5 * s6 + c4 * c6;
  M(0, 3) = -28 * c13 * c4 * c5 * s6 + 28 * c13 * s4 * c6 + 6.5 * c13 * c4 + 28.5 * c13 * s4 -
            6.5 * c13 + 28 * s13 * s5 * s6 + d2 * c1;
  M(1, 3) = -28 * s13 * c4 * c5 * s6 + 28 * s13 * s4 * c6 + 6.5 * s13 * c4 + 28.5 * s13 * s4 -
            6.5 * s13 - 28 * c13 * s5 * s6 + d2 * s1;
  M(2, 3) = 28 * s4 * c5 * s6 + 28 * c4 * c6 - 6.5 * s4 + 28.5 * c4 + 25;
  Transform T;
  T.matrix() = M;
  return T;
}

// docs/method.md §2's IK formulas, typed in as printed (divisions by s4, s5 included).
std::array<JointVector, 4> MethodLiteralIk(const Transform& T) {
  const Eigen::Matrix3d R = T.linear();
  const double nx = R(0, 0), ny = R(1, 0);
  const double ox = R(0, 1), oy = R(1, 1), oz = R(2, 1);
  const double ax = R(0, 2), ay = R(1, 2), az = R(2, 2);
  const double px = T.translation().x(), py = T.translation().y(), pz = T.translation().z();
  const double R0 = std::sqrt(6.5 * 6.5 + 28.5 * 28.5);
  const double k = (28 * az - pz + 25) / R0;
  std::array<JointVector, 4> out;
  int idx = 0;
  for (double sign4 : {1.0, -1.0}) {
    const double t4 = std::atan2(28.5, 6.5) + std::atan2(k, sign4 * std::sqrt(1 - k * k));
    const double c4 = std::cos(t4), s4 = std::sin(t4);
    const double u = -c4 * oz / (s4 * std::sqrt(ox * ox + oy * oy));
    for (double sign_u : {1.0, -1.0}) {
      const double t13 = std::atan2(u, sign_u * std::sqrt(1 - u * u)) - std::atan2(ox, oy);
      const double c13 = std::cos(t13), s13 = std::sin(t13);
      const double t5 = std::atan2(oz / s4, -s13 * ox + c13 * oy);
      const double c5 = std::cos(t5), s5 = std::sin(t5);
      const double t6 = std::atan2((s13 * ax - c13 * ay) / s5, (-s13 * nx + c13 * ny) / s5);
      const double c6 = std::cos(t6), s6 = std::sin(t6);
      const double X =
          c13 * px + s13 * py + 28 * c4 * c5 * s6 - 28 * s4 * c6 - 6.5 * c4 - 28.5 * s4 + 6.5;
      const double Y = -28 * s5 * s6 + s13 * px - c13 * py;
      const double d2 = std::sqrt(X * X + Y * Y);
      const double t3 = std::atan2(Y, X);
      out[idx++] << t13 - t3, d2, t3, t4, t5, t6;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// Helpers.
// ---------------------------------------------------------------------------

JointVector RandomQ(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_real_distribution<double> drive(1.0, 150.0);
  JointVector q;
  q << angle(rng), drive(rng), angle(rng), angle(rng), angle(rng), angle(rng);
  return q;
}

// Largest joint difference, revolute joints compared modulo 2 pi.
double JointDistanceModTwoPi(const JointVector& a, const JointVector& b) {
  double worst = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double d = i == 1 ? a[i] - b[i] : WrapAngle(a[i] - b[i]);
    worst = std::max(worst, std::abs(d));
  }
  return worst;
}

double RotationError(const Transform& a, const Transform& b) {
  return RotationAngleBetween(a.linear(), b.linear());
}
double TranslationError(const Transform& a, const Transform& b) {
  return (a.translation() - b.translation()).norm();
}

bool ReproducesPose(const JointVector& q, const Transform& T, double tol) {
  const Transform back = ForwardKinematics(q);
  return RotationError(back, T) < tol && TranslationError(back, T) < tol;
}

bool AllFinite(const IkSolutions& ik) {
  for (const IkSolution& s : ik.solutions) {
    if (!s.q.allFinite()) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Forward kinematics and link transforms.
// ---------------------------------------------------------------------------

TEST(ForwardKinematicsTest, MatchesGenericDhProductOnRandomQ) {
  std::mt19937 rng(1);
  for (int i = 0; i < 2000; ++i) {
    const JointVector q = RandomQ(rng);
    const Transform T = ForwardKinematics(q);
    const Transform expected = DhChain(q, 1);
    EXPECT_LT((T.matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12)
        << "q = " << q.transpose();
  }
}

TEST(ForwardKinematicsTest, MatchesMethodPrintedClosedForm) {
  std::mt19937 rng(2);
  for (int i = 0; i < 2000; ++i) {
    const JointVector q = RandomQ(rng);
    EXPECT_LT((ForwardKinematics(q).matrix() - MethodClosedForm(q).matrix()).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST(ForwardKinematicsTest, HomePoseIsWhereTheTableSaysAndRotationIsRigid) {
  // q = 0: the base at the origin facing +y (theta1 offset pi/2), the arm
  // straight up: p = (0, 0, 25 + 28.5 + 28) with the elbow offsets cancelling.
  const Transform T = ForwardKinematics(JointVector::Zero());
  EXPECT_LT((T.translation() - Eigen::Vector3d(0, 0, 81.5)).norm(), 1e-12);
  EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-14);
  EXPECT_EQ(T.matrix().row(3), Eigen::RowVector4d(0, 0, 0, 1));
}

TEST(LinkToEndEffectorTransformsTest, EachMatchesTheDhProductFromThatLink) {
  std::mt19937 rng(3);
  for (int n = 0; n < 500; ++n) {
    const JointVector q = RandomQ(rng);
    const std::array<Transform, 7> link_T_ee = LinkToEndEffectorTransforms(q);
    for (int i = 0; i <= 6; ++i) {
      const Transform expected = DhChain(q, i + 1);
      EXPECT_LT((link_T_ee[i].matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12)
          << "link " << i << ", q = " << q.transpose();
    }
    EXPECT_LT((link_T_ee[0].matrix() - ForwardKinematics(q).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// ---------------------------------------------------------------------------
// Jacobian.
// ---------------------------------------------------------------------------

TEST(EndEffectorJacobianTest, MatchesFiniteDifferencesOfForwardKinematics) {
  std::mt19937 rng(4);
  const double h = 1e-6;
  for (int n = 0; n < 500; ++n) {
    const JointVector q = RandomQ(rng);
    const Jacobian J = EndEffectorJacobian(q);
    const Transform T = ForwardKinematics(q);
    const Eigen::Matrix3d Rt = T.linear().transpose();
    for (int j = 0; j < 6; ++j) {
      JointVector qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Transform Tp = ForwardKinematics(qp), Tm = ForwardKinematics(qm);
      // EE-frame twist: v = R^T dp, [w]x = R^T dR.
      const Eigen::Vector3d v = Rt * (Tp.translation() - Tm.translation()) / (2 * h);
      const Eigen::Matrix3d W = Rt * (Tp.linear() - Tm.linear()) / (2 * h);
      const Eigen::Vector3d w(W(2, 1), W(0, 2), W(1, 0));
      EXPECT_LT((J.block<3, 1>(0, j) - v).norm(), 1e-6) << "column " << j;
      EXPECT_LT((J.block<3, 1>(3, j) - w).norm(), 1e-7) << "column " << j;
      // The finite-difference W is skew up to the truncation error.
      EXPECT_LT((W + W.transpose()).norm(), 1e-7);
    }
  }
}

TEST(EndEffectorJacobianTest, MatchesGeometricJacobianFromDhFrames) {
  // Base-frame geometric Jacobian [z_i x (p_E - o_i); z_i] (revolute) and
  // [z_i; 0] (prismatic), from the DH frames, rotated into {E}.
  std::mt19937 rng(5);
  for (int n = 0; n < 500; ++n) {
    const JointVector q = RandomQ(rng);
    const Transform base_T_ee = DhChain(q, 1);
    Jacobian expected;
    for (int i = 1; i <= 6; ++i) {
      const Transform base_T_link = DhBaseToLink(q, i);
      const Eigen::Vector3d z = base_T_link.linear().col(2);
      const Eigen::Vector3d o = base_T_link.translation();
      Eigen::Matrix<double, 6, 1> col;
      if (i == 2) {
        col << z, Eigen::Vector3d::Zero();
      } else {
        col << z.cross(base_T_ee.translation() - o), z;
      }
      expected.block<3, 1>(0, i - 1) = base_T_ee.linear().transpose() * col.head<3>();
      expected.block<3, 1>(3, i - 1) = base_T_ee.linear().transpose() * col.tail<3>();
    }
    EXPECT_LT((EndEffectorJacobian(q) - expected).cwiseAbs().maxCoeff(), 1e-11);
  }
}

// ---------------------------------------------------------------------------
// Analytical inverse kinematics.
// ---------------------------------------------------------------------------

TEST(InverseKinematicsTest, RoundTripOnTenThousandRandomReachablePoses) {
  std::mt19937 rng(6);
  int total_solutions = 0;
  for (int n = 0; n < 10000; ++n) {
    const JointVector q = RandomQ(rng);
    const Transform T = ForwardKinematics(q);
    const IkSolutions ik = InverseKinematics(T);
    ASSERT_EQ(ik.status, IkStatus::kOk) << "q = " << q.transpose();
    ASSERT_GE(ik.count, 1);
    ASSERT_TRUE(AllFinite(ik));
    double closest = 1e9;
    for (int i = 0; i < ik.count; ++i) {
      const IkSolution& s = ik.solutions[i];
      EXPECT_EQ(s.status, IkSolutionStatus::kOk);
      const Transform back = ForwardKinematics(s.q);
      EXPECT_LT(RotationError(back, T), 1e-9) << "q = " << q.transpose() << " sol " << i;
      EXPECT_LT(TranslationError(back, T), 1e-9) << "q = " << q.transpose() << " sol " << i;
      closest = std::min(closest, JointDistanceModTwoPi(s.q, q));
    }
    EXPECT_LT(closest, 1e-7) << "no solution equals q = " << q.transpose();
    // Both u branches exist on a generic theta4 branch; a theta4 branch whose
    // |u| > 1 adds none, so generic poses have four or two solutions.
    EXPECT_TRUE(ik.count == 4 || ik.count == 2) << ik.count;
    total_solutions += ik.count;
  }
  // Most random poses have all four (72% with this seed: the rest lose
  // the theta4 branch that is not q's to |u| > 1).
  EXPECT_GT(total_solutions, 3 * 10000);
}

TEST(InverseKinematicsTest, EveryNumericSolutionIsAmongTheClosedFormOnes) {
  // Completeness: numeric IK from many random seeds finds no solution the closed
  // form misses (including on poses with only two closed-form solutions).
  std::mt19937 rng(10);
  int checked = 0, two_solution_poses = 0;
  for (int n = 0; n < 100; ++n) {
    const JointVector q = RandomQ(rng);
    const Transform T = ForwardKinematics(q);
    const IkSolutions ik = InverseKinematics(T);
    ASSERT_EQ(ik.status, IkStatus::kOk);
    two_solution_poses += ik.count == 2 ? 1 : 0;
    for (int seed_index = 0; seed_index < 30; ++seed_index) {
      NumericIkOptions options;
      options.max_iterations = 300;
      NumericIkResult numeric = NumericInverseKinematics(T, RandomQ(rng), options);
      if (!numeric.converged()) continue;
      JointVector found = numeric.q;
      if (found[1] < 0) {  // (theta1, -d2, theta3) = (theta1 + pi, d2, theta3 - pi)
        found[0] += M_PI;
        found[1] = -found[1];
        found[2] -= M_PI;
      }
      double closest = 1e9;
      for (int i = 0; i < ik.count; ++i) {
        closest = std::min(closest, JointDistanceModTwoPi(found, ik.solutions[i].q));
      }
      EXPECT_LT(closest, 1e-6) << "numeric solution " << found.transpose()
                               << " missing for q = " << q.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_GT(two_solution_poses, 0);
}

TEST(InverseKinematicsTest, FourDistinctSolutionsInSolutionOrder) {
  JointVector q;
  q << 0.3, 40.0, -0.4, 0.7, 1.1, -0.6;
  const IkSolutions ik = InverseKinematics(ForwardKinematics(q));
  ASSERT_EQ(ik.count, 4);
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      EXPECT_GT(JointDistanceModTwoPi(ik.solutions[i].q, ik.solutions[j].q), 1e-3);
    }
  }
  // Solutions 0, 1 share theta4 (the + branch), as do 2, 3.
  EXPECT_NEAR(ik.solutions[0].q[3], ik.solutions[1].q[3], 1e-12);
  EXPECT_NEAR(ik.solutions[2].q[3], ik.solutions[3].q[3], 1e-12);
  EXPECT_GT(std::abs(WrapAngle(ik.solutions[0].q[3] - ik.solutions[2].q[3])), 1e-3);
  // Default limits are docs/method.md's: all four are within them (d2 > 0).
  EXPECT_EQ(ik.NumWithinLimits(), 4);
}

TEST(InverseKinematicsTest, MethodFormulasAgreeWithOursAwayFromSingularities) {
  // The derivation check: docs/method.md's u, theta5, theta6, X, Y as printed give the
  // same four solutions as the division-free forms used in kinematics.cc.
  std::mt19937 rng(7);
  for (int n = 0; n < 2000; ++n) {
    const JointVector q = RandomQ(rng);
    if (std::abs(std::sin(q[3])) < 0.05 || std::abs(std::sin(q[4])) < 0.05) continue;
    const Transform T = ForwardKinematics(q);
    const IkSolutions ik = InverseKinematics(T);
    // docs/method.md's sqrt(1 - u^2) is NaN on a theta4 branch with |u| > 1, where ours
    // reports no solution: the counts agree.
    int literal_finite = 0;
    for (const JointVector& literal : MethodLiteralIk(T)) {
      if (!literal.allFinite()) continue;
      ++literal_finite;
      EXPECT_TRUE(ReproducesPose(literal, T, 1e-8));
      double closest = 1e9;
      for (int i = 0; i < ik.count; ++i) {
        closest = std::min(closest, JointDistanceModTwoPi(literal, ik.solutions[i].q));
      }
      EXPECT_LT(closest, 1e-7);
    }
    EXPECT_EQ(literal_finite, ik.count);
  }
}

TEST(InverseKinematicsTest, MethodTheta6FormFailsAtS5ZeroButOursHolds) {
  // theta5 = 0: docs/method.md's theta6 = atan2((s13 ax - c13 ay)/s5, (-s13 nx + c13 ny)/s5)
  // divides ~0 by ~0. The pose is not singular for theta6 (s6 = s4 3nx + c4 3nz,
  // c6 = s4 3ax + c4 3az), and ours reproduces it.
  JointVector q;
  q << 0.2, 35.0, 0.5, 0.8, 0.0, 0.9;
  const Transform T = ForwardKinematics(q);
  bool method_failed = false;
  for (const JointVector& literal : MethodLiteralIk(T)) {
    if (!literal.allFinite() || !ReproducesPose(literal, T, 1e-6)) method_failed = true;
  }
  EXPECT_TRUE(method_failed) << "docs/method.md's theta6 form unexpectedly held at s5 = 0";

  const IkSolutions ik = InverseKinematics(T);
  ASSERT_EQ(ik.status, IkStatus::kOk);
  ASSERT_TRUE(AllFinite(ik));
  double closest = 1e9;
  for (int i = 0; i < ik.count; ++i) {
    EXPECT_EQ(ik.solutions[i].status, IkSolutionStatus::kOk);
    EXPECT_TRUE(ReproducesPose(ik.solutions[i].q, T, 1e-9)) << "solution " << i;
    closest = std::min(closest, JointDistanceModTwoPi(ik.solutions[i].q, q));
  }
  EXPECT_LT(closest, 1e-9);
}

TEST(InverseKinematicsTest, SingularS4UsesFreeAngleFromReference) {
  // theta4 = 0: only theta1 + theta3 + theta5 is fixed. docs/method.md's u and theta5
  // divide by s4 = 0 (NaN); ours reports kSingularS4 with theta5 = q_ref's.
  JointVector q;
  q << 0.4, 50.0, -0.3, 0.0, 0.7, -1.2;
  const Transform T = ForwardKinematics(q);
  bool method_failed = false;
  for (const JointVector& literal : MethodLiteralIk(T)) {
    if (!literal.allFinite() || !ReproducesPose(literal, T, 1e-6)) method_failed = true;
  }
  EXPECT_TRUE(method_failed);

  for (const JointVector& q_ref : {JointVector(JointVector::Zero()), q}) {
    const IkSolutions ik = InverseKinematics(T, JointLimits{}, q_ref);
    ASSERT_EQ(ik.status, IkStatus::kOk);
    ASSERT_TRUE(AllFinite(ik));
    // The theta4 = 0 branch collapses to one solution; the other branch has two.
    ASSERT_EQ(ik.count, 3);
    int singular = 0;
    for (int i = 0; i < ik.count; ++i) {
      const IkSolution& s = ik.solutions[i];
      EXPECT_TRUE(ReproducesPose(s.q, T, 1e-9)) << "solution " << i;
      if (s.status == IkSolutionStatus::kSingularS4) {
        ++singular;
        EXPECT_NEAR(s.q[3], 0.0, 1e-12);
        EXPECT_NEAR(WrapAngle(s.q[4] - q_ref[4]), 0.0, 1e-12);
        if (q_ref == q) {
          EXPECT_LT(JointDistanceModTwoPi(s.q, q), 1e-9);
        }
      } else {
        EXPECT_EQ(s.status, IkSolutionStatus::kOk);
      }
    }
    EXPECT_EQ(singular, 1);
  }
}

TEST(InverseKinematicsTest, SingularOxOyUsesFreeAngleFromReference) {
  // c4 = c5 = 0 makes o vertical (ox = oy = 0): theta1 + theta3 and theta6 are
  // coupled. The solution takes theta1 + theta3 from q_ref.
  JointVector q;
  q << 0.6, 45.0, 0.2, M_PI / 2, M_PI / 2, 0.3;
  const Transform T = ForwardKinematics(q);
  ASSERT_LT(std::hypot(T.linear()(0, 1), T.linear()(1, 1)), 1e-15);
  for (const JointVector& q_ref : {JointVector(JointVector::Zero()), q}) {
    const IkSolutions ik = InverseKinematics(T, JointLimits{}, q_ref);
    ASSERT_EQ(ik.status, IkStatus::kOk);
    ASSERT_TRUE(AllFinite(ik));
    ASSERT_GE(ik.count, 1);
    bool found_singular = false;
    for (int i = 0; i < ik.count; ++i) {
      const IkSolution& s = ik.solutions[i];
      EXPECT_TRUE(ReproducesPose(s.q, T, 1e-9)) << "solution " << i;
      if (s.status == IkSolutionStatus::kSingularOxOy) {
        found_singular = true;
        EXPECT_NEAR(WrapAngle(s.q[0] + s.q[2] - q_ref[0] - q_ref[2]), 0.0, 1e-12);
        if (q_ref == q) {
          EXPECT_LT(JointDistanceModTwoPi(s.q, q), 1e-9);
        }
      }
    }
    EXPECT_TRUE(found_singular);
  }
}

TEST(InverseKinematicsTest, BaseAtOriginIsDefinedAndOutsideDefaultLimits) {
  JointVector q;
  q << 0.5, 0.0, -0.8, 0.9, 0.4, 0.2;  // d2 = 0
  const Transform T = ForwardKinematics(q);
  const IkSolutions ik = InverseKinematics(T, JointLimits{}, q);
  ASSERT_EQ(ik.status, IkStatus::kOk);
  ASSERT_TRUE(AllFinite(ik));
  bool found = false;
  for (int i = 0; i < ik.count; ++i) {
    const IkSolution& s = ik.solutions[i];
    EXPECT_TRUE(ReproducesPose(s.q, T, 1e-9));
    if (s.status == IkSolutionStatus::kBaseAtOrigin) {
      found = true;
      EXPECT_EQ(s.q[1], 0.0);
      EXPECT_FALSE(s.within_limits);  // docs/method.md's d2 > 0
      EXPECT_LT(JointDistanceModTwoPi(s.q, q), 1e-9);
    }
  }
  EXPECT_TRUE(found);
  // The selector never picks the out-of-range d2 = 0 solution, even from q.
  const int best = SelectSolution(ik, q);
  if (best >= 0) {
    EXPECT_NE(ik.solutions[best].status, IkSolutionStatus::kBaseAtOrigin);
  }
}

TEST(InverseKinematicsTest, UnreachableHeightGivesStatusAndNoSolutions) {
  // pz - 25 - 28 az must lie in [-R0, R0] = [-29.2, 29.2] cm.
  Transform T = Transform::Identity();  // az = 1
  T.translation() = Eigen::Vector3d(10, 20, 25 + 28 + 29.3);
  IkSolutions ik = InverseKinematics(T);
  EXPECT_EQ(ik.status, IkStatus::kUnreachablePosition);
  EXPECT_EQ(ik.count, 0);
  EXPECT_TRUE(AllFinite(ik));
  EXPECT_EQ(SelectSolution(ik, JointVector::Zero()), -1);
  T.translation().z() = 25 + 28 - 29.3;
  EXPECT_EQ(InverseKinematics(T).status, IkStatus::kUnreachablePosition);
  // Just inside is reachable.
  T.translation().z() = 25 + 28 + 29.1;
  EXPECT_EQ(InverseKinematics(T).status, IkStatus::kOk);
}

TEST(InverseKinematicsTest, UnreachableOrientationGivesStatusAndNoSolutions) {
  // o tilted 0.1 rad from vertical: |u| = (6.5/28.5) cos(0.1)/sin(0.1) = 2.3 on
  // both theta4 branches when k = 0.
  const double eps = 0.1;
  Eigen::Matrix3d R;
  R.col(1) = Eigen::Vector3d(0, std::sin(eps), std::cos(eps));
  R.col(2) = Eigen::Vector3d(0, std::cos(eps), -std::sin(eps));
  R.col(0) = R.col(1).cross(R.col(2));
  Transform T = Transform::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(30, -5, 25 + 28 * R(2, 2));  // k = 0
  const IkSolutions ik = InverseKinematics(T);
  EXPECT_EQ(ik.status, IkStatus::kUnreachableOrientation);
  EXPECT_EQ(ik.count, 0);
  EXPECT_TRUE(AllFinite(ik));
}

TEST(InverseKinematicsTest, NearBoundaryPosesAreClampedNotNaN) {
  // k = 1 exactly (theta4 - phi = pi/2), then pushed 1e-11 beyond: clamped, the
  // theta4 branches collapse, and the result reproduces the pose to rounding.
  const double phi = std::atan2(28.5, 6.5);
  JointVector q;
  q << 0.1, 60.0, 0.2, phi + M_PI / 2, 0.6, -0.4;
  Transform T = ForwardKinematics(q);
  T.translation().z() -= 1e-11 * std::hypot(6.5, 28.5);
  const IkSolutions ik = InverseKinematics(T);
  ASSERT_EQ(ik.status, IkStatus::kOk);
  ASSERT_TRUE(AllFinite(ik));
  EXPECT_EQ(ik.count, 2);
  for (int i = 0; i < ik.count; ++i) EXPECT_TRUE(ReproducesPose(ik.solutions[i].q, T, 1e-9));
  // Beyond the clamp tolerance it is unreachable.
  T.translation().z() -= 1e-6;
  EXPECT_EQ(InverseKinematics(T).status, IkStatus::kUnreachablePosition);

  // c5 = 0 gives |u| = 1: the u branches meet; no NaN from sqrt(1 - u^2).
  q << 0.1, 60.0, 0.2, 0.9, M_PI / 2, -0.4;
  T = ForwardKinematics(q);
  const IkSolutions ik2 = InverseKinematics(T);
  ASSERT_EQ(ik2.status, IkStatus::kOk);
  ASSERT_TRUE(AllFinite(ik2));
  for (int i = 0; i < ik2.count; ++i) EXPECT_TRUE(ReproducesPose(ik2.solutions[i].q, T, 1e-9));
}

TEST(InverseKinematicsTest, ArbitraryPosesNeverGiveNaN) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  std::uniform_real_distribution<double> coord(-200.0, 200.0);
  int reachable = 0, unreachable = 0;
  for (int n = 0; n < 20000; ++n) {
    const Transform T = TransformFromRpyP(Eigen::Vector3d(angle(rng), angle(rng), angle(rng)),
                                          Eigen::Vector3d(coord(rng), coord(rng), coord(rng)));
    const IkSolutions ik = InverseKinematics(T);
    ASSERT_TRUE(AllFinite(ik));
    if (ik.status == IkStatus::kOk) {
      ++reachable;
      for (int i = 0; i < ik.count; ++i) {
        EXPECT_TRUE(ReproducesPose(ik.solutions[i].q, T, 1e-9));
      }
    } else {
      ++unreachable;
      EXPECT_EQ(ik.count, 0);
    }
  }
  EXPECT_GT(reachable, 0);
  EXPECT_GT(unreachable, 0);
}

TEST(InverseKinematicsTest, NonFiniteInputIsInvalid) {
  Transform T = ForwardKinematics(JointVector::Constant(0.3));
  T.translation().x() = std::nan("");
  IkSolutions ik = InverseKinematics(T);
  EXPECT_EQ(ik.status, IkStatus::kInvalidInput);
  EXPECT_EQ(ik.count, 0);
  T = ForwardKinematics(JointVector::Constant(0.3));
  T.linear()(1, 1) = INFINITY;
  EXPECT_EQ(InverseKinematics(T).status, IkStatus::kInvalidInput);
  EXPECT_EQ(InverseKinematics(ForwardKinematics(JointVector::Constant(0.3)), JointLimits{},
                              JointVector::Constant(NAN))
                .status,
            IkStatus::kInvalidInput);
}

TEST(InverseKinematicsTest, JointLimitsMarkSolutionsWithoutDroppingThem) {
  JointVector q;
  q << 0.3, 40.0, -0.4, 0.7, 1.1, -0.6;
  const Transform T = ForwardKinematics(q);
  JointLimits limits;
  limits.lower[3] = 0.0;
  limits.upper[3] = 1.5;  // keep only the theta4 branch near 0.7
  const IkSolutions ik = InverseKinematics(T, limits);
  ASSERT_EQ(ik.count, 4);
  for (int i = 0; i < ik.count; ++i) {
    const double t4 = ik.solutions[i].q[3];
    EXPECT_EQ(ik.solutions[i].within_limits, t4 > 0.0 && t4 <= 1.5);
  }
  EXPECT_EQ(ik.NumWithinLimits(), 2);
  const int best = SelectSolution(ik, q);
  ASSERT_GE(best, 0);
  EXPECT_LT(JointDistanceModTwoPi(ik.solutions[best].q, q), 1e-9);
}

// ---------------------------------------------------------------------------
// FastAtan2 (the atan2 of the IK).
// ---------------------------------------------------------------------------

TEST(FastAtan2Test, MatchesLongDoubleAtan2EverywhereToAFewUlp) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> exponent(-30.0, 30.0);
  double worst = 0.0;
  for (int n = 0; n < 2000000; ++n) {
    const double scale = std::pow(10.0, exponent(rng));
    const double y = unit(rng) * scale, x = unit(rng) * (n % 3 == 0 ? 1.0 : scale);
    const long double exact = std::atan2(static_cast<long double>(y), static_cast<long double>(x));
    worst = std::max(worst, static_cast<double>(std::abs(internal::FastAtan2(y, x) - exact)));
  }
  EXPECT_LT(worst, 1e-15);
  // The table points, axes, diagonals and every quadrant.
  for (int k = 0; k <= 8; ++k) {
    for (double sy : {1.0, -1.0}) {
      for (double sx : {1.0, -1.0}) {
        for (bool swap : {false, true}) {
          const double y = sy * (swap ? 8.0 : k), x = sx * (swap ? k : 8.0);
          const long double exact =
              std::atan2(static_cast<long double>(y), static_cast<long double>(x));
          EXPECT_LT(std::abs(internal::FastAtan2(y, x) - exact), 1e-15) << y << " " << x;
        }
      }
    }
  }
}

TEST(FastAtan2Test, KeepsStdAtan2ConventionsAtZerosInfinitiesAndNaN) {
  const double inf = INFINITY;
  const double cases[][2] = {{0.0, 0.0},    {-0.0, 0.0},   {0.0, -0.0},    {-0.0, -0.0},
                             {0.0, 1.0},    {-0.0, 1.0},   {0.0, -1.0},    {-0.0, -1.0},
                             {1.0, 0.0},    {-1.0, 0.0},   {1.0, -0.0},    {inf, 1.0},
                             {1.0, inf},    {1.0, -inf},   {inf, inf},     {-inf, -inf},
                             {5e-324, 1.0}, {1.0, 5e-324}, {1e308, 1e-308}};
  for (const auto& c : cases) {
    const double fast = internal::FastAtan2(c[0], c[1]), ref = std::atan2(c[0], c[1]);
    EXPECT_NEAR(fast, ref, 1e-15) << c[0] << " " << c[1];
    EXPECT_EQ(std::signbit(fast), std::signbit(ref)) << c[0] << " " << c[1];
  }
  EXPECT_TRUE(std::isnan(internal::FastAtan2(NAN, 1.0)));
  EXPECT_TRUE(std::isnan(internal::FastAtan2(1.0, NAN)));
}

TEST(FastAtan2Test, FiniteCoreAndPairEqualTheScalarBitForBit) {
  // The IK uses the unguarded core and the two-lane version; both must give
  // exactly FastAtan2's double (whose accuracy the tests above establish),
  // including the signed zeros and +-pi of the zero cases.
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> exponent(-30.0, 30.0);
  std::vector<double> values = {0.0, -0.0, 1.0, -1.0, 5e-324, -5e-324, 1e308, -1e308, 0.5, -0.5};
  for (int n = 0; n < 200000; ++n) {
    values.push_back(unit(rng) * std::pow(10.0, n % 2 == 0 ? 0.0 : exponent(rng)));
  }
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; };
  int mismatches = 0;
  for (size_t i = 0; i + 3 < values.size(); i += 2) {
    const double y0 = values[i], x0 = values[i + 1], y1 = values[i + 2], x1 = values[i + 3];
    const double ref0 = internal::FastAtan2(y0, x0), ref1 = internal::FastAtan2(y1, x1);
    double a0 = NAN, a1 = NAN;
    internal::FastAtan2FinitePair(y0, x0, y1, x1, &a0, &a1);
    mismatches += same(a0, ref0) && same(a1, ref1) ? 0 : 1;
    mismatches += same(internal::FastAtan2Finite(y0, x0), ref0) ? 0 : 1;
  }
  EXPECT_EQ(mismatches, 0);
  // Every sign combination of zeros, both lanes.
  for (double y : {0.0, -0.0}) {
    for (double x : {0.0, -0.0}) {
      double a0 = NAN, a1 = NAN;
      internal::FastAtan2FinitePair(y, x, -y, x, &a0, &a1);
      EXPECT_TRUE(same(a0, std::atan2(y, x))) << y << " " << x;
      EXPECT_TRUE(same(a1, std::atan2(-y, x))) << -y << " " << x;
    }
  }
}

// ---------------------------------------------------------------------------
// Selector.
// ---------------------------------------------------------------------------

IkSolutions MakeSolutions(std::initializer_list<JointVector> qs) {
  IkSolutions ik;
  ik.status = IkStatus::kOk;
  for (const JointVector& q : qs) {
    ik.solutions[ik.count].q = q;
    ik.solutions[ik.count].within_limits = true;
    ++ik.count;
  }
  return ik;
}

TEST(SelectSolutionTest, PicksShortestWrappedPath) {
  JointVector from = JointVector::Zero();
  from[1] = 10.0;
  from[3] = 3.0;
  JointVector a = from, b = from;
  a[3] = 2.0;   // 1.0 rad away without wrapping
  b[3] = -3.0;  // 6.0 rad unwrapped but only 0.28 rad the short way
  const IkSolutions ik = MakeSolutions({a, b});
  EXPECT_EQ(SelectSolution(ik, from), 1);
  EXPECT_NEAR(WeightedJointDistance(from, b), std::pow(2 * M_PI - 6.0, 2), 1e-12);
}

TEST(SelectSolutionTest, SkipsSolutionsOutsideLimitsAndReturnsMinusOneForNone) {
  const JointVector from = JointVector::Zero();
  JointVector near = from, far = from;
  near[4] = 0.1;
  far[4] = 1.0;
  IkSolutions ik = MakeSolutions({near, far});
  EXPECT_EQ(SelectSolution(ik, from), 0);
  ik.solutions[0].within_limits = false;
  EXPECT_EQ(SelectSolution(ik, from), 1);
  ik.solutions[1].within_limits = false;
  EXPECT_EQ(SelectSolution(ik, from), -1);
  EXPECT_EQ(SelectSolution(IkSolutions{}, from), -1);
}

TEST(SelectSolutionTest, WeightsTradeDrivingAgainstTurning) {
  JointVector from = JointVector::Zero();
  from[1] = 50.0;
  JointVector drive = from, turn = from;
  drive[1] = 70.0;  // 20 cm of driving
  turn[0] = 0.5;    // 0.5 rad of base turn
  const IkSolutions ik = MakeSolutions({drive, turn});
  // Default: 20 cm counts as 20/28.5 = 0.70 rad, more than 0.5 rad.
  EXPECT_EQ(SelectSolution(ik, from), 1);
  SelectionWeights w;
  w.w[0] = 3.0;  // turning the base is expensive
  EXPECT_EQ(SelectSolution(ik, from, w), 0);
}

// ---------------------------------------------------------------------------
// Numeric IK (reference).
// ---------------------------------------------------------------------------

TEST(NumericInverseKinematicsTest, ConvergesNearSeedAndAgreesWithClosedForm) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.1);
  int converged = 0;
  const int trials = 500;
  for (int n = 0; n < trials; ++n) {
    const JointVector q = RandomQ(rng);
    const Transform T = ForwardKinematics(q);
    JointVector seed = q;
    for (int i = 0; i < 6; ++i) seed[i] += i == 1 ? 10 * noise(rng) : noise(rng);
    const NumericIkResult numeric = NumericInverseKinematics(T, seed);
    ASSERT_TRUE(numeric.q.allFinite());
    if (!numeric.converged()) continue;
    ++converged;
    EXPECT_TRUE(ReproducesPose(numeric.q, T, 1e-9));
    // It lands on one of the analytical solutions.
    const IkSolutions ik = InverseKinematics(T);
    double closest = 1e9;
    for (int i = 0; i < ik.count; ++i) {
      closest = std::min(closest, JointDistanceModTwoPi(numeric.q, ik.solutions[i].q));
    }
    EXPECT_LT(closest, 1e-6);
  }
  EXPECT_GE(converged, trials * 95 / 100);
}

TEST(NumericInverseKinematicsTest, StatusesAreDefined) {
  const JointVector q = (JointVector() << 0.3, 40.0, -0.4, 0.7, 1.1, -0.6).finished();
  const Transform T = ForwardKinematics(q);
  EXPECT_EQ(NumericInverseKinematics(T, q).status, NumericIkStatus::kConverged);
  // Unreachable height (k > 1): the cap ends it, with a finite q and error.
  Transform high = T;
  high.translation().z() += 100.0;
  const NumericIkResult far = NumericInverseKinematics(high, q);
  EXPECT_EQ(far.status, NumericIkStatus::kMaxIterations);
  EXPECT_TRUE(far.q.allFinite());
  EXPECT_TRUE(std::isfinite(far.error));
  EXPECT_GT(far.error, 1.0);
  Transform bad = T;
  bad.translation().y() = NAN;
  const NumericIkResult invalid = NumericInverseKinematics(bad, q);
  EXPECT_EQ(invalid.status, NumericIkStatus::kInvalidInput);
  EXPECT_FALSE(invalid.converged());
  EXPECT_EQ(invalid.q, q);
}

// ---------------------------------------------------------------------------
// Newton-Raphson IK (the benchmark's baseline).
// ---------------------------------------------------------------------------

// q + N(0, 0.05 rad) on the revolute joints and N(0, 2 cm) on d2: the previous
// control cycle's q, the benchmark's warm start.
// A numeric IK may converge to (theta1 + pi, -d2, theta3 - pi), the same pose
// with d2 < 0, which the closed form (d2 = sqrt(X^2 + Y^2)) lists as its mirror.
JointVector MirrorToPositiveD2(JointVector q) {
  if (q[1] < 0) {
    q[0] = WrapAngle(q[0] + M_PI);
    q[1] = -q[1];
    q[2] = WrapAngle(q[2] - M_PI);
  }
  return q;
}

JointVector WarmSeed(const JointVector& q, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  JointVector seed = q;
  for (int i = 0; i < 6; ++i) seed[i] += (i == 1 ? 2.0 : 0.05) * noise(rng);
  return seed;
}

TEST(NewtonRaphsonInverseKinematicsTest, ConvergesFromWarmStartToAClosedFormSolution) {
  std::mt19937 rng(12);
  const int trials = 2000;
  int converged = 0, within_six = 0, same_solution = 0;
  for (int n = 0; n < trials; ++n) {
    const JointVector q = RandomQ(rng);
    const Transform T = ForwardKinematics(q);
    const JointVector seed = WarmSeed(q, rng);
    const NumericIkResult nr = NewtonRaphsonInverseKinematics(T, seed);
    ASSERT_TRUE(nr.q.allFinite());
    ASSERT_TRUE(std::isfinite(nr.error));
    if (!nr.converged()) continue;
    ++converged;
    within_six += nr.iterations <= 6 ? 1 : 0;
    EXPECT_LT(nr.error, 1e-10);
    EXPECT_TRUE(ReproducesPose(nr.q, T, 1e-10)) << "q = " << q.transpose();
    // It lands on one of the closed-form solutions, and the closed form
    // reproduces the same pose.
    const IkSolutions ik = InverseKinematics(T);
    ASSERT_EQ(ik.status, IkStatus::kOk);
    const JointVector found = MirrorToPositiveD2(nr.q);
    double closest = 1e9;
    for (int i = 0; i < ik.count; ++i) {
      EXPECT_TRUE(ReproducesPose(ik.solutions[i].q, T, 1e-9));
      closest = std::min(closest, JointDistanceModTwoPi(found, ik.solutions[i].q));
    }
    EXPECT_LT(closest, 1e-7) << "q = " << q.transpose() << ", found " << nr.q.transpose();
    same_solution += JointDistanceModTwoPi(nr.q, q) < 1e-7 ? 1 : 0;
  }
  // From 0.05 rad / 2 cm nearly every pose converges, most in 3-5 full steps,
  // and mostly to the seed's own solution. Near a singular J (s4 ~ 0, c5 ~ 0,
  // common among uniformly random q) the first steps are long: Newton then
  // wanders for up to the cap or lands in another solution's basin, a known
  // trait of the undamped method (measured with this seed: 99.75% converge,
  // 93.5% within 6 steps, 96% on the seed's own solution).
  EXPECT_GE(converged, trials * 99 / 100);
  EXPECT_GE(within_six, trials * 90 / 100);
  EXPECT_GE(same_solution, trials * 93 / 100);
}

TEST(NewtonRaphsonInverseKinematicsTest, ConvergesQuadratically) {
  // Error after k steps (the cap set to k): e_{k+1} <= C e_k^2 once e_k is
  // small. C grows near singular poses, so the test asks it of 90% of the
  // steps; a linearly converging iteration (a Jacobian in the wrong frame, a
  // damped step) has e_{k+1} / e_k^2 ~ 1 / e_k, far above C for small e_k.
  std::mt19937 rng(13);
  int checked = 0, quadratic = 0;
  for (int n = 0; n < 200; ++n) {
    const JointVector q = RandomQ(rng);
    const Transform T = ForwardKinematics(q);
    const JointVector seed = WarmSeed(q, rng);
    NewtonRaphsonOptions options;
    options.tolerance = 0.0;  // never stop early: we read the error of step k
    double previous = -1.0;
    for (int k = 0; k <= 6; ++k) {
      options.max_iterations = k;
      const NumericIkResult r = NewtonRaphsonInverseKinematics(T, seed, options);
      if (r.status == NumericIkStatus::kSingularJacobian) break;
      if (previous > 1e-12 && previous < 1e-2 && r.error > 1e-13) {
        quadratic += r.error < 50.0 * previous * previous ? 1 : 0;
        ++checked;
      }
      previous = r.error;
    }
  }
  EXPECT_GT(checked, 200);
  EXPECT_GE(quadratic, checked * 9 / 10);
}

TEST(NewtonRaphsonInverseKinematicsTest, SingularSeedReportsSingularJacobian) {
  // theta4 = 0 makes the theta5 axis vertical like theta1's and theta3's: J
  // loses rank and no Newton step exists. The seed comes back unchanged.
  JointVector seed;
  seed << 0.4, 50.0, -0.3, 0.0, 0.7, -1.2;
  JointVector q_goal = seed;
  q_goal[3] = 0.3;
  const NumericIkResult r = NewtonRaphsonInverseKinematics(ForwardKinematics(q_goal), seed);
  EXPECT_EQ(r.status, NumericIkStatus::kSingularJacobian);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.q, seed);
  EXPECT_TRUE(std::isfinite(r.error));
  EXPECT_GT(r.error, 0.1);
  // d2 = 0 puts the theta1 and theta3 axes on one line: singular too.
  seed << 0.4, 0.0, -0.3, 0.5, 0.7, -1.2;
  EXPECT_EQ(NewtonRaphsonInverseKinematics(ForwardKinematics(q_goal), seed).status,
            NumericIkStatus::kSingularJacobian);
}

TEST(NewtonRaphsonInverseKinematicsTest, UnreachablePoseFailsWithoutNaN) {
  // Too high (k > 1) and an orientation with |u| > 1 on both branches (as in
  // the closed-form tests): no q reproduces them, NR must stop with a status.
  Transform high = Transform::Identity();
  high.translation() = Eigen::Vector3d(10, 20, 25 + 28 + 40);
  const double eps = 0.1;
  Eigen::Matrix3d R;
  R.col(1) = Eigen::Vector3d(0, std::sin(eps), std::cos(eps));
  R.col(2) = Eigen::Vector3d(0, std::cos(eps), -std::sin(eps));
  R.col(0) = R.col(1).cross(R.col(2));
  Transform tilted = Transform::Identity();
  tilted.linear() = R;
  tilted.translation() = Eigen::Vector3d(30, -5, 25 + 28 * R(2, 2));
  ASSERT_EQ(InverseKinematics(high).status, IkStatus::kUnreachablePosition);
  ASSERT_EQ(InverseKinematics(tilted).status, IkStatus::kUnreachableOrientation);
  std::mt19937 rng(14);
  for (const Transform& T : {high, tilted}) {
    for (int n = 0; n < 50; ++n) {
      const NumericIkResult r = NewtonRaphsonInverseKinematics(T, RandomQ(rng));
      EXPECT_FALSE(r.converged());
      EXPECT_TRUE(r.status == NumericIkStatus::kMaxIterations ||
                  r.status == NumericIkStatus::kSingularJacobian)
          << ToString(r.status);
      EXPECT_TRUE(r.q.allFinite());
      EXPECT_TRUE(std::isfinite(r.error));
      EXPECT_GT(r.error, 1e-3);
      EXPECT_LE(r.iterations, NewtonRaphsonOptions{}.max_iterations);
    }
  }
}

TEST(NewtonRaphsonInverseKinematicsTest, NonFiniteInputIsInvalid) {
  const JointVector q = JointVector::Constant(0.3);
  Transform T = ForwardKinematics(q);
  T.linear()(0, 2) = INFINITY;
  NumericIkResult r = NewtonRaphsonInverseKinematics(T, q);
  EXPECT_EQ(r.status, NumericIkStatus::kInvalidInput);
  EXPECT_EQ(r.q, q);
  EXPECT_EQ(r.iterations, 0);
  r = NewtonRaphsonInverseKinematics(ForwardKinematics(q), JointVector::Constant(NAN));
  EXPECT_EQ(r.status, NumericIkStatus::kInvalidInput);
  EXPECT_TRUE(r.q.allFinite());
  EXPECT_FALSE(std::isfinite(r.error));
  r = NumericInverseKinematics(ForwardKinematics(q), JointVector::Constant(NAN));
  EXPECT_EQ(r.status, NumericIkStatus::kInvalidInput);
  EXPECT_TRUE(r.q.allFinite());
}

}  // namespace
}  // namespace vsgrasp
