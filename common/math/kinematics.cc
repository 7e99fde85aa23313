#include "common/math/kinematics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace vsgrasp {
namespace {

// docs/method.md §2's DH table, lengths in cm.
constexpr double kD3 = 25.0;     // d of link 3: height of the arm's shoulder
constexpr double kA5 = 6.5;      // |a4| = a5: the Powercube elbow offset
constexpr double kD5 = 28.5;     // d of link 5: upper arm
constexpr double kDTool = 28.0;  // d of the tool row: forearm + gripper

// R0 = sqrt(6.5^2 + 28.5^2) and phi = atan2(28.5, 6.5) of docs/method.md's theta4 formula,
// kept as cos/sin so theta4's sin/cos follow by the angle-sum formulas without a
// trigonometric call.
const double kR0 = std::hypot(kA5, kD5);
const double kCosPhi = kA5 / kR0;
const double kSinPhi = kD5 / kR0;
// 1 / R0, so k costs a multiplication: k heads the IK's longest dependency
// chain (k, sqrt(1 - k^2), u, sqrt(1 - u^2), theta6/theta3), where a division's
// latency counts. Differs from the division by at most an ulp of k, far inside
// IkTolerances::clamp.
const double kInvR0 = 1.0 / kR0;
const double kPhi = std::atan2(kD5, kA5);

// VSGRASP_NO_VECTOR_EXTENSIONS forces the scalar code (to test it).
#if defined(__GNUC__) && !defined(VSGRASP_NO_VECTOR_EXTENSIONS)
#define VSGRASP_KINEMATICS_VECTOR 1
#else
#define VSGRASP_KINEMATICS_VECTOR 0
#endif
#if VSGRASP_KINEMATICS_VECTOR
// Two doubles in one SSE2 (x86-64) / NEON (AArch64) register, with GCC/Clang
// vector extensions: the IK's independent scalar pairs (atan2s, wraps, limit
// compares) run as one instruction stream. Comparisons give I2 lanes of all
// ones or zeros, used as bit masks. (Eigen's packets would do the same but are
// Eigen-internal API.) Other compilers get the scalar code.
using V2 = double __attribute__((vector_size(16)));
using I2 = std::int64_t __attribute__((vector_size(16)));
#endif

// Sines and cosines shared by every expression of one q (computed once: the
// closed forms below reuse them instead of calling sin/cos per entry).
struct JointTrig {
  double s1, c1, s3, c3, s13, c13, s4, c4, s5, c5, s6, c6;
};

JointTrig ComputeTrig(const JointVector& q) {
  JointTrig t;
  t.s1 = std::sin(q[0]);
  t.c1 = std::cos(q[0]);
  t.s3 = std::sin(q[2]);
  t.c3 = std::cos(q[2]);
  // Angle-sum formulas instead of two more calls for theta1 + theta3.
  t.s13 = t.s1 * t.c3 + t.c1 * t.s3;
  t.c13 = t.c1 * t.c3 - t.s1 * t.s3;
  t.s4 = std::sin(q[3]);
  t.c4 = std::cos(q[3]);
  t.s5 = std::sin(q[4]);
  t.c5 = std::cos(q[4]);
  t.s6 = std::sin(q[5]);
  t.c6 = std::cos(q[5]);
  return t;
}

Transform MakeTransform(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Transform T;
  T.matrix().setIdentity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

// 3T_E, the arm part of the chain (links 4, 5, 6 and the tool), multiplied out
// by hand from the DH rows:
//   3T_4 = RotX(-pi/2) TransX(-6.5) RotZ(theta4)
//   4T_5 = RotX(pi/2) TransX(6.5) RotZ(theta5) TransZ(28.5)
//   5T_6 = RotX(pi/2) RotZ(theta6),   6T_E = RotX(-pi/2) TransZ(28).
// 0T_E is RotZ(theta1 + theta3) 3T_E plus the base translation, which is how
// docs/method.md's n o a p expressions factor.
void ArmToEndEffector(const JointTrig& t, Eigen::Matrix3d* R, Eigen::Vector3d* p) {
  const double c5c6 = t.c5 * t.c6, c5s6 = t.c5 * t.s6;
  *R << t.c4 * c5c6 + t.s4 * t.s6, -t.c4 * t.s5, -t.c4 * c5s6 + t.s4 * t.c6,  //
      t.s5 * t.c6, t.c5, -t.s5 * t.s6,                                        //
      -t.s4 * c5c6 + t.c4 * t.s6, t.s4 * t.s5, t.s4 * c5s6 + t.c4 * t.c6;
  *p << -kA5 + kA5 * t.c4 - kDTool * t.c4 * c5s6 + kD5 * t.s4 + kDTool * t.s4 * t.c6,
      -kDTool * t.s5 * t.s6, -kA5 * t.s4 + kDTool * t.s4 * c5s6 + kD5 * t.c4 + kDTool * t.c4 * t.c6;
}

// Whether every joint lies in its half-open range (lower, upper]: the six
// compares of a joint loop done three pairs at a time on 2-wide vectors (SSE2 /
// NEON), where the loop with an early exit costs 11% of InverseKinematics'
// instructions under callgrind (Eigen's minCoeff and a non-short-circuit loop
// cost more still). Same result as the loop: a NaN fails both compares.
#if VSGRASP_KINEMATICS_VECTOR
bool WithinLimits(const JointVector& q, const JointLimits& limits) {
  const auto load = [](const JointVector& v, int i) {
    V2 pair;
    std::memcpy(&pair, v.data() + i, sizeof(pair));
    return pair;
  };
  // Written out: GCC 12 neither unrolls the 3-step loop nor keeps its mask
  // accumulator in a vector register.
  const auto in_range = [&](int i) -> I2 {
    const V2 qi = load(q, i);
    return (qi > load(limits.lower, i)) & (qi <= load(limits.upper, i));
  };
  const I2 ok = in_range(0) & in_range(2) & in_range(4);
  return (ok[0] & ok[1]) != 0;
}
#else
bool WithinLimits(const JointVector& q, const JointLimits& limits) {
  for (int i = 0; i < 6; ++i) {
    if (!(q[i] > limits.lower[i] && q[i] <= limits.upper[i])) return false;
  }
  return true;
}
#endif

// Whether every entry is finite, without allFinite()'s early-exit loop: x * 0
// is 0 for a finite x and NaN for an infinite or NaN one, and a NaN survives the
// (vectorized) sum. Valid because the project builds without -ffast-math,
// which would fold x * 0 to 0.
template <typename Derived>
bool AllFiniteBranchFree(const Eigen::MatrixBase<Derived>& m) {
  return (m.array() * 0.0).sum() == 0.0;
}

double Clamp1(double x) { return std::clamp(x, -1.0, 1.0); }

// sqrt(x^2 + y^2) without std::hypot's overflow guards, which cost a few times
// a sqrt and are not needed here: the arguments are unit-vector entries or
// lengths in cm.
double Norm2(double x, double y) { return std::sqrt(x * x + y * y); }

// Maps an angle already within (-3 pi, 3 pi] to (-pi, pi]: cheaper than
// WrapAngle's remainder() for atan2 outputs and their differences, and the same
// result on that range (except that -0 becomes +0). Selects, not branches: the
// IK's angle differences fall on either side at random.
double WrapNear(double a) {
  const double down = a > M_PI ? -2.0 * M_PI : 0.0;
  const double up = a <= -M_PI ? 2.0 * M_PI : 0.0;
  return a + (down + up);
}

// WrapNear of two angles in the lanes of a 2-wide vector (same operations, same
// results): the four output angles of each IK solution are wrapped in two of
// these (the scalar wraps cost 13% of its instructions).
#if VSGRASP_KINEMATICS_VECTOR
void WrapNearPair(double a0, double a1, double* w0, double* w1) {
  const V2 a = {a0, a1};
  const V2 pi = {M_PI, M_PI}, minus_pi = {-M_PI, -M_PI};
  const V2 minus_two_pi = {-2.0 * M_PI, -2.0 * M_PI}, two_pi = {2.0 * M_PI, 2.0 * M_PI};
  const V2 down = V2((I2)minus_two_pi & (a > pi));
  const V2 up = V2((I2)two_pi & (a <= minus_pi));
  const V2 w = a + (down + up);
  *w0 = w[0];
  *w1 = w[1];
}
#else
void WrapNearPair(double a0, double a1, double* w0, double* w1) {
  *w0 = WrapNear(a0);
  *w1 = WrapNear(a1);
}
#endif

}  // namespace

namespace {

// Hand-written because libm's atan2 takes 72% of InverseKinematics' time (perf,
// 14 calls per pose) and its correctly-rounded slow paths buy nothing here;
// inline so the independent calls of one pose overlap.
// Method (no published code used): reduce to t = min/max in [0, 1], pick the
// nearest c = k/16 and use atan(t) = atan(c) + atan(z) with
// z = (t - c) / (1 + t c) = (min - c max) / (max + c min), |z| <= 1/32; the
// Taylor series of atan(z) to z^9 leaves a truncation below 3e-18. The table
// holds atan(k/16) rounded to double. Quadrant fixes as for atan2.
//
// Atan2Finite is the core for finite arguments (the IK's are: unit-vector
// entries, or lengths checked where they could overflow); Atan2Fast adds the
// std::atan2 fallback for infinities and NaN. Both give std::atan2's signed
// results at zeros: for x = y = 0 the floor on mx below makes mn / mx = 0 and
// z = 0, so the quadrant fixes return +-0 or +-pi from the signs alone, with no
// test of its own (one would cost 7% of the IK's instructions).
constexpr double kAtanSixteenths[17] = {0.0,
                                        0.06241880999595735,
                                        0.12435499454676144,
                                        0.18534794999569476,
                                        0.24497866312686414,
                                        0.3028848683749714,
                                        0.35877067027057225,
                                        0.4124104415973873,
                                        0.4636476090008061,
                                        0.5123894603107377,
                                        0.5585993153435624,
                                        0.6022873461349642,
                                        0.6435011087932844,
                                        0.6823165548747481,
                                        0.7188299996216245,
                                        0.7531512809621944,
                                        0.7853981633974483};

inline double Atan2Finite(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  // min/max compile to minsd/maxsd; a ?: on `ay > ax` compiles to a branch
  // that callgrind counts as mispredicted about one call in three. The floor
  // (the smallest subnormal) changes mx only when x = y = 0.
  const double mn = std::min(ax, ay);
  const double mx = std::max(std::max(ax, ay), std::numeric_limits<double>::denorm_min());
  const int k = static_cast<int>(16.0 * (mn / mx) + 0.5);
  const double c = 0.0625 * k;
  const double z = (mn - c * mx) / (mx + c * mn);
  const double z2 = z * z, z4 = z2 * z2;
  // atan(z) = z (1 - z^2/3 + z^4/5 - z^6/7 + z^8/9), in Estrin form (shorter
  // dependency chain than Horner).
  const double series = (1.0 - z2 * (1.0 / 3)) + z4 * ((1.0 / 5 - z2 * (1.0 / 7)) + z4 * (1.0 / 9));
  const double a = kAtanSixteenths[k] + z * series;  // atan(mn / mx), in [0, pi/4]
  // Quadrant fixes, |y| > |x| -> pi/2 - a, then x < 0 -> pi - that, without
  // branches (the signs are data-dependent: GCC makes the ?: forms branches,
  // which mispredict): |off - v| with off = 0 or the constant is exactly v or
  // off - v, as 0 <= a <= pi/4 and 0 <= b <= pi/2.
  const double b = std::abs(M_PI_2 * static_cast<double>(ay > ax) - a);
  const double d = std::abs(M_PI * static_cast<double>(std::signbit(x)) - b);
  return std::copysign(d, y);
}

inline double Atan2Fast(double y, double x) {
  // Infinities and NaN keep std::atan2's exact conventions.
  if (!(std::isfinite(x) && std::isfinite(y))) return std::atan2(y, x);
  return Atan2Finite(y, x);
}

// Two Atan2Finite at once, one per lane of a 2-wide vector (SSE2 on x86-64,
// NEON on AArch64): every atan2 of the IK comes in an independent pair (theta4's
// and beta per pose, gamma's and theta5's per theta4 branch, theta6's and
// theta3's per solution), so this halves the atan2 instructions, 40% of
// InverseKinematics' with scalar calls under callgrind. The lanes run exactly
// the scalar operations in the same order (no FMA contraction: the project does
// not build with -ffast-math or -march flags that enable it), so the results
// equal Atan2Finite's bit for bit (tested).
#if VSGRASP_KINEMATICS_VECTOR
inline void Atan2FinitePair(double y0, double x0, double y1, double x1, double* a0, double* a1) {
  constexpr std::int64_t kSign = std::numeric_limits<std::int64_t>::min();  // the sign bit
  const V2 y = {y0, y1}, x = {x0, x1};
  // Selects as bit masks (comparisons give lanes of all ones or zeros).
  const auto select = [](I2 mask, V2 a, V2 b) { return V2(((I2)a & mask) | ((I2)b & ~mask)); };
  const auto abs = [](V2 v) { return V2((I2)v & ~kSign); };
  const V2 ax = abs(x), ay = abs(y);
  const I2 ay_gt_ax = ay > ax;
  const V2 mn = select(ay_gt_ax, ax, ay);  // = std::min(ax, ay), also when equal
  const V2 mx0 = select(ay_gt_ax, ay, ax);
  const V2 floor = {std::numeric_limits<double>::denorm_min(),
                    std::numeric_limits<double>::denorm_min()};
  const V2 mx = select(mx0 > floor, mx0, floor);
  const V2 kf = 16.0 * (mn / mx) + 0.5;
  const int k0 = static_cast<int>(kf[0]), k1 = static_cast<int>(kf[1]);
  const V2 c = {0.0625 * k0, 0.0625 * k1};
  const V2 z = (mn - c * mx) / (mx + c * mn);
  const V2 z2 = z * z, z4 = z2 * z2;
  const V2 series = (1.0 - z2 * (1.0 / 3)) + z4 * ((1.0 / 5 - z2 * (1.0 / 7)) + z4 * (1.0 / 9));
  const V2 table = {kAtanSixteenths[k0], kAtanSixteenths[k1]};
  const V2 a = table + z * series;
  const V2 half_pi = {M_PI_2, M_PI_2}, pi = {M_PI, M_PI};
  const V2 b = abs(V2((I2)half_pi & ay_gt_ax) - a);
  const V2 d = abs(V2((I2)pi & ((I2)x < 0)) - b);  // integer < 0: the sign bit, -0 too
  const V2 result = V2((I2)d | ((I2)y & kSign));
  *a0 = result[0];
  *a1 = result[1];
}
#else
inline void Atan2FinitePair(double y0, double x0, double y1, double x1, double* a0, double* a1) {
  *a0 = Atan2Finite(y0, x0);
  *a1 = Atan2Finite(y1, x1);
}
#endif

}  // namespace

namespace internal {
double FastAtan2(double y, double x) { return Atan2Fast(y, x); }
double FastAtan2Finite(double y, double x) { return Atan2Finite(y, x); }
void FastAtan2FinitePair(double y0, double x0, double y1, double x1, double* a0, double* a1) {
  Atan2FinitePair(y0, x0, y1, x1, a0, a1);
}
}  // namespace internal

namespace {

// The bodies of ForwardKinematics, LinkToEndEffectorTransforms and
// EndEffectorJacobian on precomputed sines and cosines, so the Newton-Raphson IK
// evaluates the pose and the Jacobian of one q with one set of trig calls (the
// bulk of their cost), as a careful numeric implementation would.

Transform ForwardKinematicsFromTrig(const JointTrig& t, double d2) {
  // docs/method.md §2 closed form: R = RotZ(theta1+theta3) 3R_E, p = RotZ(theta1+theta3)
  // 3p_E + (d2 c1, d2 s1, 25). Expanding the products gives docs/method.md's nx..pz
  // term by term (checked against the DH product in the tests).
  Eigen::Matrix3d R3;
  Eigen::Vector3d p3;
  ArmToEndEffector(t, &R3, &p3);
  Transform T;
  T.matrix().setIdentity();
  auto R = T.linear();
  R.row(0) = t.c13 * R3.row(0) - t.s13 * R3.row(1);
  R.row(1) = t.s13 * R3.row(0) + t.c13 * R3.row(1);
  R.row(2) = R3.row(2);
  T.translation() << t.c13 * p3.x() - t.s13 * p3.y() + d2 * t.c1,
      t.s13 * p3.x() + t.c13 * p3.y() + d2 * t.s1, p3.z() + kD3;
  return T;
}

std::array<Transform, 7> LinkToEndEffectorTransformsFromTrig(const JointTrig& t, double d2) {
  std::array<Transform, 7> link_T_ee;

  // 6T_E = RotX(-pi/2) TransZ(28).
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  link_T_ee[6] = MakeTransform(R, Eigen::Vector3d(0, kDTool, 0));

  // 5T_E = 5T_6 6T_E = RotY(-theta6) with the tool offset along its z.
  R << t.c6, 0, -t.s6, 0, 1, 0, t.s6, 0, t.c6;
  link_T_ee[5] = MakeTransform(R, Eigen::Vector3d(-kDTool * t.s6, 0, kDTool * t.c6));

  // 4T_E = 4T_5 5T_E.
  R << t.c5 * t.c6, -t.s5, -t.c5 * t.s6,  //
      -t.s6, 0, -t.c6,                    //
      t.s5 * t.c6, t.c5, -t.s5 * t.s6;
  link_T_ee[4] = MakeTransform(
      R, Eigen::Vector3d(kA5 - kDTool * t.c5 * t.s6, -kD5 - kDTool * t.c6, -kDTool * t.s5 * t.s6));

  // 3T_E, shared with ForwardKinematics.
  Eigen::Matrix3d R3;
  Eigen::Vector3d p3;
  ArmToEndEffector(t, &R3, &p3);
  link_T_ee[3] = MakeTransform(R3, p3);

  // 2T_E = 2T_3 3T_E with 2T_3 = RotX(-pi/2) RotZ(theta3 - pi/2) TransZ(25)
  //      = [s3 c3 0; 0 0 1; c3 -s3 0], translation (0, 25, 0).
  Eigen::Matrix3d R2;
  R2.row(0) = t.s3 * R3.row(0) + t.c3 * R3.row(1);
  R2.row(1) = R3.row(2);
  R2.row(2) = t.c3 * R3.row(0) - t.s3 * R3.row(1);
  const Eigen::Vector3d p2(t.s3 * p3.x() + t.c3 * p3.y(), p3.z() + kD3,
                           t.c3 * p3.x() - t.s3 * p3.y());
  link_T_ee[2] = MakeTransform(R2, p2);

  // 1T_E = 1T_2 2T_E with 1T_2 = RotX(pi/2) TransZ(d2) = [1 0 0; 0 0 -1; 0 1 0],
  // translation (0, -d2, 0).
  Eigen::Matrix3d R1;
  R1.row(0) = R2.row(0);
  R1.row(1) = -R2.row(2);
  R1.row(2) = R2.row(1);
  const Eigen::Vector3d p1(p2.x(), -p2.z() - d2, p2.y());
  link_T_ee[1] = MakeTransform(R1, p1);

  // 0T_E = 0T_1 1T_E with 0T_1 = RotZ(pi/2 + theta1) = [-s1 -c1 0; c1 -s1 0; 0 0 1].
  Eigen::Matrix3d R0;
  R0.row(0) = -t.s1 * R1.row(0) - t.c1 * R1.row(1);
  R0.row(1) = t.c1 * R1.row(0) - t.s1 * R1.row(1);
  R0.row(2) = R1.row(2);
  link_T_ee[0] = MakeTransform(
      R0, Eigen::Vector3d(-t.s1 * p1.x() - t.c1 * p1.y(), t.c1 * p1.x() - t.s1 * p1.y(), p1.z()));
  return link_T_ee;
}

Jacobian EndEffectorJacobianFromTrig(const JointTrig& t, double d2) {
  // docs/method.md §2: with iT_E = [n o a p], joint i moves along / turns about z_i, which
  // is (nz, oz, az) in {E}; a revolute joint adds the velocity z_i x p seen in
  // {E}: (-nx py + ny px, -ox py + oy px, -ax py + ay px).
  const std::array<Transform, 7> link_T_ee = LinkToEndEffectorTransformsFromTrig(t, d2);
  Jacobian J;
  for (int i = 1; i <= 6; ++i) {
    const auto R = link_T_ee[i].linear();
    const auto p = link_T_ee[i].translation();
    const int col = i - 1;
    J.block<3, 1>(3, col) = R.row(2).transpose();
    if (i == 2) {
      J.block<3, 1>(0, col) = R.row(2).transpose();
      J.block<3, 1>(3, col).setZero();
    } else {
      J.block<3, 1>(0, col) = R.transpose() * Eigen::Vector3d(-p.y(), p.x(), 0.0);
    }
  }
  return J;
}

}  // namespace

Transform ForwardKinematics(const JointVector& q) {
  return ForwardKinematicsFromTrig(ComputeTrig(q), q[1]);
}

std::array<Transform, 7> LinkToEndEffectorTransforms(const JointVector& q) {
  return LinkToEndEffectorTransformsFromTrig(ComputeTrig(q), q[1]);
}

Jacobian EndEffectorJacobian(const JointVector& q) {
  return EndEffectorJacobianFromTrig(ComputeTrig(q), q[1]);
}

// ---------------------------------------------------------------------------
// Analytical inverse kinematics.
// ---------------------------------------------------------------------------

const char* ToString(IkStatus status) {
  switch (status) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kUnreachablePosition:
      return "unreachable: |k| > 1, the wrist cannot reach this height "
             "(pz - 25 - 28 az outside [-29.2, 29.2] cm)";
    case IkStatus::kUnreachableOrientation:
      return "unreachable: |u| > 1 on both theta4 branches, the orientation "
             "cannot be reached";
    case IkStatus::kInvalidInput:
      return "invalid input: the pose has a non-finite entry";
  }
  return "unknown";
}

const char* ToString(IkSolutionStatus status) {
  switch (status) {
    case IkSolutionStatus::kOk:
      return "ok";
    case IkSolutionStatus::kSingularS4:
      return "singular s4 = 0 (theta5 taken from q_ref)";
    case IkSolutionStatus::kSingularOxOy:
      return "singular ox = oy = 0 (theta1 + theta3 taken from q_ref)";
    case IkSolutionStatus::kBaseAtOrigin:
      return "singular X = Y = 0 (d2 = 0, theta3 taken from q_ref)";
  }
  return "unknown";
}

int IkSolutions::NumWithinLimits() const {
  int n = 0;
  for (int i = 0; i < count; ++i) n += solutions[i].within_limits ? 1 : 0;
  return n;
}

namespace {

// One theta1+theta3 / theta5 pair of a theta4 branch, before theta6 and the base.
struct WristCandidate {
  double theta13, s13, c13;
  double theta5, s5, c5;  // (s5, c5) of unit length
  IkSolutionStatus status;
};

// Mirror of an angle in [-pi, pi] about pi/2: atan2(y, -x) from a = atan2(y, x).
double MirrorAngle(double a) { return (a >= 0.0 ? M_PI : -M_PI) - a; }

}  // namespace

IkSolutions InverseKinematics(const Transform& base_T_ee, const JointLimits& limits,
                              const JointVector& q_ref, const IkTolerances& tol) {
  IkSolutions out;
  if (!AllFiniteBranchFree(base_T_ee.matrix()) || !AllFiniteBranchFree(q_ref)) {
    out.status = IkStatus::kInvalidInput;
    return out;
  }
  const auto R = base_T_ee.linear();
  const double nx = R(0, 0), ny = R(1, 0), nz = R(2, 0);
  const double ox = R(0, 1), oy = R(1, 1), oz = R(2, 1);
  const double ax = R(0, 2), ay = R(1, 2), az = R(2, 2);
  const Eigen::Vector3d p = base_T_ee.translation();

  // theta4 (docs/method.md): pz - 25 - 28 az = 28.5 c4 - 6.5 s4 = R0 sin(phi - theta4),
  // so sin(theta4 - phi) = k and theta4 = phi + atan2(k, +-sqrt(1 - k^2)).
  double k = (kDTool * az - p.z() + kD3) * kInvR0;
  if (!(std::abs(k) <= 1.0 + tol.clamp)) {
    out.status = IkStatus::kUnreachablePosition;
    return out;
  }
  k = Clamp1(k);
  const double root_k = std::sqrt(std::max(0.0, 1.0 - k * k));
  const int num_theta4 = root_k > 0.0 ? 2 : 1;
  // delta = theta4 - phi; the - branch is the mirror pi - delta (one atan2 for both).

  // (ox, oy) = r (sin beta, cos beta), beta = atan2(ox, oy) (docs/method.md's second atan2).
  const double r = Norm2(ox, oy);
  const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
  const double sin_beta = r > 0.0 ? ox * inv_r : 0.0;
  const double cos_beta = r > 0.0 ? oy * inv_r : 1.0;
  double delta_plus, beta;
  Atan2FinitePair(k, root_k, ox, oy, &delta_plus, &beta);

  for (int b4 = 0; b4 < num_theta4; ++b4) {
    const double cos_delta = b4 == 0 ? root_k : -root_k;
    const double s4 = kSinPhi * cos_delta + kCosPhi * k;
    const double c4 = kCosPhi * cos_delta - kSinPhi * k;
    const double theta4 = WrapNear(kPhi + (b4 == 0 ? delta_plus : MirrorAngle(delta_plus)));

    // theta1 + theta3: 3o = RotZ(-theta13) o = (-c4 s5, c5, s4 s5), whose x and z
    // entries give s4 (c13 ox + s13 oy) + c4 oz = 0, i.e. sin(theta13 + beta) = u
    // with u = -c4 oz / (s4 r), docs/method.md's u. Written as A sin(.) = B to test
    // reachability (|B| <= |A|) before dividing.
    const double A = s4 * r;
    const double B = -c4 * oz;
    if (std::abs(B) > std::abs(A) + tol.clamp) continue;  // |u| > 1 on this branch

    WristCandidate wrist[2];
    int num_wrist = 0;
    if (std::abs(s4) < tol.singular) {
      // s4 = 0: theta5 and theta13 turn about the same (vertical) axis; take
      // theta5 from q_ref and solve o = RotZ(theta13) (-c4 s5, c5, 0).
      WristCandidate& w = wrist[num_wrist++];
      w.status = IkSolutionStatus::kSingularS4;
      w.theta5 = WrapAngle(q_ref[4]);
      w.s5 = std::sin(w.theta5);
      w.c5 = std::cos(w.theta5);
      w.theta13 = WrapNear(Atan2Finite(oy, ox) - Atan2Finite(w.c5, -c4 * w.s5));
      w.s13 = std::sin(w.theta13);
      w.c13 = std::cos(w.theta13);
    } else if (r < tol.singular) {
      // ox = oy = 0 (reachable only with c4 = 0, checked by |B| <= |A| above):
      // theta13 and theta6 turn about the same axis; take theta13 from q_ref.
      // Then 3o = (0, 0, oz) and theta5 = atan2(s4 oz, 0).
      WristCandidate& w = wrist[num_wrist++];
      w.status = IkSolutionStatus::kSingularOxOy;
      w.theta13 = WrapAngle(q_ref[0] + q_ref[2]);
      w.s13 = std::sin(w.theta13);
      w.c13 = std::cos(w.theta13);
      w.s5 = s4 * oz;
      w.c5 = 0.0;
      w.theta5 = Atan2Finite(w.s5, w.c5);
      w.s5 = w.s5 >= 0.0 ? 1.0 : -1.0;
    } else {
      // theta13 = gamma - beta with sin(gamma) = u, cos(gamma) = +-sqrt(1 - u^2)
      // (docs/method.md: atan2(u, +-sqrt(1 - u^2)) - atan2(ox, oy)); the - branch is the
      // mirror pi - gamma. Then 3ox = r u and 3oy = r cos(gamma), so theta5
      // (s5 = s4 3oz - c4 3ox, c5 = 3oy, see below) needs no rotated o, and the
      // two branches share s5 and have opposite c5: theta5- = pi - theta5+.
      const double u = Clamp1(B / A);
      const double root_u = std::sqrt(std::max(0.0, 1.0 - u * u));
      num_wrist = root_u > 0.0 ? 2 : 1;
      // theta5: 3o = (-c4 s5, c5, s4 s5), so s5 = s4 3oz - c4 3ox, c5 = 3oy.
      // docs/method.md's form atan2(oz / s4, -s13 ox + c13 oy) is the same angle when
      // s4 != 0; this one needs no division and holds as s4 -> 0.
      // (s5, c5) needs no normalization: s5^2 + c5^2 = |o|^2 - res^2 with the
      // residual res = s4 3ox + c4 oz = A u - B, zero unless u was clamped and
      // then below tol.clamp, so |(s5, c5)| = 1 to within 1e-18.
      const double s5 = s4 * oz - c4 * r * u;
      const double c5 = r * root_u;
      double gamma_plus, theta5_plus;
      Atan2FinitePair(u, root_u, s5, c5, &gamma_plus, &theta5_plus);
      for (int bu = 0; bu < num_wrist; ++bu) {
        WristCandidate& w = wrist[bu];
        w.status = IkSolutionStatus::kOk;
        const double cos_gamma = bu == 0 ? root_u : -root_u;
        w.s13 = u * cos_beta - cos_gamma * sin_beta;
        w.c13 = cos_gamma * cos_beta + u * sin_beta;
        w.theta13 = WrapNear((bu == 0 ? gamma_plus : MirrorAngle(gamma_plus)) - beta);
        w.s5 = s5;
        w.c5 = bu == 0 ? c5 : -c5;
        w.theta5 = bu == 0 ? theta5_plus : WrapNear(MirrorAngle(theta5_plus));
      }
    }

    for (int bu = 0; bu < num_wrist; ++bu) {
      const WristCandidate& w = wrist[bu];
      const double s13 = w.s13, c13 = w.c13, s5 = w.s5, c5 = w.c5;

      // theta6: the middle row of 4R_E = 3R_4^T 3R_E is (-s6, 0, -c6) and reads
      // s6 = s4 3nx + c4 3nz, c6 = s4 3ax + c4 3az, with 3n = RotZ(-theta13) n.
      // docs/method.md divides (s13 ax - c13 ay) and (-s13 nx + c13 ny) by s5 instead,
      // which is 0/0 at s5 = 0 although the pose is not singular for theta6 there
      // (test InverseKinematicsTest.MethodTheta6FormFailsAtS5ZeroButOursHolds).
      const double n3x = c13 * nx + s13 * ny;
      const double a3x = c13 * ax + s13 * ay;
      // (-s6, res, -c6) is a row of the rotation 4R_E (res as above), so
      // (s6, c6) is of unit length to within 1e-18 without normalizing.
      const double s6 = s4 * n3x + c4 * nz;
      const double c6 = s4 * a3x + c4 * az;

      // docs/method.md's X = d2 c3, Y = d2 s3 (the base translation seen in frame 3 after
      // removing the arm's offset 3p_E); verified term by term against 3p_E.
      const double X = c13 * p.x() + s13 * p.y() + kDTool * c4 * c5 * s6 - kDTool * s4 * c6 -
                       kA5 * c4 - kD5 * s4 + kA5;
      const double Y = -kDTool * s5 * s6 + s13 * p.x() - c13 * p.y();
      const double d2 = Norm2(X, Y);
      IkSolutionStatus status = w.status;
      double theta6, theta3;
      if (std::isfinite(d2)) {
        Atan2FinitePair(s6, c6, Y, X, &theta6, &theta3);
      } else {
        // X, Y grow with |p| and can overflow for an absurd (finite) position:
        // the guarded atan2 then keeps std::atan2's answer for infinities.
        theta6 = Atan2Finite(s6, c6);
        theta3 = Atan2Fast(Y, X);
      }
      if (d2 < tol.singular) {
        status = IkSolutionStatus::kBaseAtOrigin;
        theta3 = WrapAngle(q_ref[2]);
      }

      IkSolution& sol = out.solutions[out.count++];
      // Every angle is in [-pi, pi] here; WrapNear moves -pi to pi and wraps
      // theta1 = theta13 - theta3.
      WrapNearPair(w.theta13 - theta3, theta3, &sol.q[0], &sol.q[2]);
      sol.q[1] = d2 < tol.singular ? 0.0 : d2;
      sol.q[3] = theta4;
      WrapNearPair(w.theta5, theta6, &sol.q[4], &sol.q[5]);
      sol.status = status;
      sol.within_limits = WithinLimits(sol.q, limits);
    }
  }
  out.status = out.count > 0 ? IkStatus::kOk : IkStatus::kUnreachableOrientation;
  return out;
}

double WeightedJointDistance(const JointVector& q_from, const JointVector& q,
                             const SelectionWeights& weights) {
  double cost = 0.0;
  for (int i = 0; i < 6; ++i) {
    // d2 (i = 1) is a length; every other joint an angle, compared the short way.
    double delta = q[i] - q_from[i];
    if (i != 1) {
      // WrapNear covers differences of wrapped angles; WrapAngle (a libm call)
      // only an out-of-range q_from.
      delta = std::abs(delta) <= 3.0 * M_PI ? WrapNear(delta) : WrapAngle(delta);
    }
    const double weighted = weights.w[i] * delta;
    cost += weighted * weighted;
  }
  return cost;
}

int SelectSolution(const IkSolutions& ik, const JointVector& q_from,
                   const SelectionWeights& weights) {
  int best = -1;
  double best_cost = 0.0;
  for (int i = 0; i < ik.count; ++i) {
    if (!ik.solutions[i].within_limits) continue;
    const double cost = WeightedJointDistance(q_from, ik.solutions[i].q, weights);
    if (best < 0 || cost < best_cost) {
      best = i;
      best_cost = cost;
    }
  }
  return best;
}

// ---------------------------------------------------------------------------
// Numeric inverse kinematics: Levenberg-Marquardt (fallback) and Newton-Raphson
// (baseline).
// ---------------------------------------------------------------------------

const char* ToString(NumericIkStatus status) {
  switch (status) {
    case NumericIkStatus::kConverged:
      return "converged";
    case NumericIkStatus::kMaxIterations:
      return "not converged within the iteration cap";
    case NumericIkStatus::kSingularJacobian:
      return "singular Jacobian: no Newton step";
    case NumericIkStatus::kInvalidInput:
      return "invalid input: a non-finite entry in the pose or the seed";
  }
  return "unknown";
}

namespace {

using Twist = Eigen::Matrix<double, 6, 1>;

// Pose error of T = 0T_E(q) as a twist in {E}, the frame of E_J:
// v = R^T (p* - p), w = log(R^T R*) (axis-angle vector, angle in [0, pi]).
Twist PoseErrorTwist(const Eigen::Matrix3d& R_goal, const Eigen::Vector3d& p_goal,
                     const Transform& T) {
  Twist e;
  e.head<3>() = T.linear().transpose() * (p_goal - T.translation());
  const Eigen::AngleAxisd rot(T.linear().transpose() * R_goal);
  e.tail<3>() = rot.angle() * rot.axis();
  return e;
}

Twist PoseErrorTwist(const Eigen::Matrix3d& R_goal, const Eigen::Vector3d& p_goal,
                     const JointVector& q) {
  return PoseErrorTwist(R_goal, p_goal, ForwardKinematics(q));
}

// Wraps the revolute joints of q to (-pi, pi]; WrapNear when the value allows
// (the common small step), WrapAngle after a large one.
void WrapRevoluteJoints(JointVector* q) {
  for (int i : {0, 2, 3, 4, 5}) {
    double& a = (*q)[i];
    a = std::abs(a) <= 3.0 * M_PI ? WrapNear(a) : WrapAngle(a);
  }
}

// The prologue both numeric solvers share: a non-finite goal or seed is
// kInvalidInput with an infinite error, and the seed comes back unless it is the
// non-finite part (never a NaN out); otherwise the iteration starts at the seed.
bool StartNumericIk(const Transform& base_T_ee, const JointVector& q_seed,
                    NumericIkResult* result) {
  if (q_seed.allFinite()) result->q = q_seed;
  if (base_T_ee.matrix().allFinite() && q_seed.allFinite()) return true;
  result->status = NumericIkStatus::kInvalidInput;
  result->error = std::numeric_limits<double>::infinity();
  return false;
}

}  // namespace

NumericIkResult NumericInverseKinematics(const Transform& base_T_ee, const JointVector& q_seed,
                                         const NumericIkOptions& options) {
  NumericIkResult result;
  if (!StartNumericIk(base_T_ee, q_seed, &result)) return result;
  const Eigen::Matrix3d R_goal = base_T_ee.linear();
  const Eigen::Vector3d p_goal = base_T_ee.translation();
  // Levenberg-Marquardt adaptation of the damping: divided by 10 after a step
  // that lowers the error (towards Gauss-Newton, quadratic convergence), times
  // 10 after one that does not (the step is then retried, shorter, from the
  // same q). A fixed damping converges only linearly near singular solutions.
  constexpr double kMinDamping = 1e-9, kMaxDamping = 1e3;
  double lambda = options.damping;
  Twist e = PoseErrorTwist(R_goal, p_goal, result.q);
  result.error = e.norm();
  Jacobian J = EndEffectorJacobian(result.q);
  for (int it = 0; it < options.max_iterations && result.error >= options.tolerance; ++it) {
    result.iterations = it + 1;
    // Damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e.
    Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
    JJt.diagonal().array() += lambda * lambda;
    JointVector dq = J.transpose() * JJt.ldlt().solve(e);
    double largest_angle = 0.0;
    for (int i : {0, 2, 3, 4, 5}) largest_angle = std::max(largest_angle, std::abs(dq[i]));
    if (largest_angle > options.max_angle_step) dq *= options.max_angle_step / largest_angle;
    JointVector q_try = result.q + dq;
    WrapRevoluteJoints(&q_try);
    const Twist e_try = PoseErrorTwist(R_goal, p_goal, q_try);
    const double error_try = e_try.norm();
    if (error_try < result.error) {
      result.q = q_try;
      e = e_try;
      result.error = error_try;
      lambda = std::max(lambda * 0.1, kMinDamping);
      if (result.error >= options.tolerance) J = EndEffectorJacobian(result.q);
    } else {
      lambda = std::min(lambda * 10.0, kMaxDamping);
    }
  }
  result.status = result.error < options.tolerance ? NumericIkStatus::kConverged
                                                   : NumericIkStatus::kMaxIterations;
  return result;
}

NumericIkResult NewtonRaphsonInverseKinematics(const Transform& base_T_ee,
                                               const JointVector& q_seed,
                                               const NewtonRaphsonOptions& options) {
  NumericIkResult result;
  if (!StartNumericIk(base_T_ee, q_seed, &result)) return result;
  const Eigen::Matrix3d R_goal = base_T_ee.linear();
  const Eigen::Vector3d p_goal = base_T_ee.translation();
  // Eigen's fixed-size partial-pivot LU: no heap, and its U diagonal gives the
  // singularity test for free.
  Eigen::PartialPivLU<Jacobian> lu;
  result.status = NumericIkStatus::kMaxIterations;
  for (int it = 0;; ++it) {
    // One set of sines and cosines serves the pose and, if needed, the Jacobian.
    const JointTrig trig = ComputeTrig(result.q);
    const Twist e = PoseErrorTwist(R_goal, p_goal, ForwardKinematicsFromTrig(trig, result.q[1]));
    result.error = e.norm();
    if (result.error < options.tolerance) {
      result.status = NumericIkStatus::kConverged;
      break;
    }
    if (it == options.max_iterations) break;
    lu.compute(EndEffectorJacobianFromTrig(trig, result.q[1]));
    const auto pivots = lu.matrixLU().diagonal().cwiseAbs();
    const JointVector dq = lu.solve(e);
    // A relative pivot test, as J's scale follows d2 and the link lengths; the
    // finiteness test catches what slips through (a NaN never reaches q).
    if (!(pivots.minCoeff() > options.singular_pivot * pivots.maxCoeff()) || !dq.allFinite()) {
      result.status = NumericIkStatus::kSingularJacobian;
      break;
    }
    result.q += dq;
    WrapRevoluteJoints(&result.q);
    result.iterations = it + 1;
  }
  return result;
}

}  // namespace vsgrasp
