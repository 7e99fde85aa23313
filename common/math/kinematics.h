#pragma once

// The generalized 6-DOF manipulator of docs/method.md §2: the tracked base as a
// rotation-translation-rotation chain (theta1, d2, theta3) followed by the three
// Powercube joints theta4..theta6, modified (Craig) DH parameters, lengths in cm.
//
// Every function here is pure, allocation-free and safe to call every cycle.
// None throws: inputs a user can get wrong (an unreachable pose) give a status.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "common/math/rotation.h"

namespace vsgrasp {

/// q = (theta1 [rad], d2 [cm], theta3, theta4, theta5, theta6 [rad]).
using JointVector = Eigen::Matrix<double, 6, 1>;
/// E_J(q): maps qdot to the twist [v (cm/s); w (rad/s)] of {E}, expressed in {E}.
using Jacobian = Eigen::Matrix<double, 6, 6>;

/// Joint ranges used to judge IK solutions. Defaults are docs/method.md §2's:
/// d2 > 0, revolute joints in (-pi, pi]. Tighten them to a real arm's limits.
struct JointLimits {
  JointVector lower = (JointVector() << -M_PI, 0.0, -M_PI, -M_PI, -M_PI, -M_PI).finished();
  JointVector upper = (JointVector() << M_PI, 1e9, M_PI, M_PI, M_PI, M_PI).finished();
};

/// 0T_E: closed-form forward kinematics (docs/method.md §2, the n o a p expressions).
Transform ForwardKinematics(const JointVector& q);

/// iT_E for i = 0..6: the transform from link frame i to the end-effector {E}
/// (link_T_ee[0] is 0T_E). Used by the Jacobian and by the controller.
std::array<Transform, 7> LinkToEndEffectorTransforms(const JointVector& q);

/// E_J(q), docs/method.md §2's column formulas.
Jacobian EndEffectorJacobian(const JointVector& q);

// ---------------------------------------------------------------------------
// Analytical inverse kinematics (docs/method.md §2, "Analytical inverse kinematics").
//
// Derivation used here (it agrees with docs/method.md's formulas; the checks are in
// kinematics.cc and in tests/common/math/kinematics_test.cc):
//   pz - 25 - 28 az = 28.5 c4 - 6.5 s4 = -R0 k       -> theta4, two branches
//   s4 (c13 ox + s13 oy) + c4 oz = 0                  -> theta1+theta3, two branches
//   3o = RotZ(-theta13) o = (-c4 s5, c5, s4 s5)       -> theta5
//   s6 = s4 3nx + c4 3nz,  c6 = s4 3ax + c4 3az       -> theta6
//   X = d2 c3, Y = d2 s3 (docs/method.md's X, Y)              -> d2 > 0, theta3, theta1
// theta5 and theta6 are taken without docs/method.md's divisions by s4 and s5, so a pose
// with s5 = 0 is solved exactly (docs/method.md's theta6 form gives atan2(0/0, 0/0)
// there) and s4 -> 0 degrades gracefully. docs/method.md's "four solutions in general"
// holds per theta4 branch: a branch with |u| > 1 has none, so a reachable
// generic pose has four or two (about 72% / 28% over uniformly random q).
// ---------------------------------------------------------------------------

/// Outcome of InverseKinematics for the pose as a whole.
enum class IkStatus : std::uint8_t {
  kOk,                      ///< count >= 1 closed-form solutions.
  kUnreachablePosition,     ///< |k| > 1: the wrist height cannot be reached.
  kUnreachableOrientation,  ///< |u| > 1 on both theta4 branches.
  kInvalidInput,            ///< a non-finite entry in the pose.
};

/// How one closed-form solution was obtained. A solution of every status
/// reproduces the pose (to rounding); the singular ones fix a free angle.
enum class IkSolutionStatus : std::uint8_t {
  /// The regular case: an isolated solution.
  kOk,
  /// s4 = 0: the theta5 axis is vertical, parallel to theta1/theta3, so only
  /// theta1+theta3 +- theta5 is fixed. theta5 is taken from q_ref (the free
  /// angle); the u branch collapses to one solution.
  kSingularS4,
  /// ox = oy = 0 (then c4 = c5 = 0): the o axis is vertical and only a sum of
  /// theta1+theta3 and theta6 is fixed. theta1+theta3 is taken from q_ref.
  kSingularOxOy,
  /// X = Y = 0: d2 = 0 and theta3 is free; theta3 is taken from q_ref. d2 = 0
  /// is outside docs/method.md's range d2 > 0, so such a solution is never within_limits
  /// with the default limits.
  kBaseAtOrigin,
};

/// Human-readable names, for logs and the CLI.
const char* ToString(IkStatus status);
const char* ToString(IkSolutionStatus status);

/// One closed-form solution. Revolute angles are wrapped to (-pi, pi].
struct IkSolution {
  JointVector q = JointVector::Zero();
  IkSolutionStatus status = IkSolutionStatus::kOk;
  /// q lies in the half-open ranges (lower, upper] of the JointLimits given to
  /// InverseKinematics (half-open as docs/method.md's d2 > 0 and (-pi, pi]).
  bool within_limits = false;
};

/// Every closed-form solution, before any joint-range filtering: solutions[0,
/// count) are filled, the rest hold defaults. count = 4 in general; a branch
/// pair collapses to one solution when |k| or |u| clamps to exactly 1 or the
/// branch is singular, and a theta4 branch with |u| > 1 adds none, so count is
/// 1..4 when status is kOk and 0 otherwise. Order: theta4 with +sqrt(1 - k^2)
/// first; within it theta1+theta3 with +sqrt(1 - u^2) first.
struct IkSolutions {
  IkStatus status = IkStatus::kInvalidInput;
  int count = 0;
  std::array<IkSolution, 4> solutions{};

  int NumWithinLimits() const;
};

/// Tolerances of InverseKinematics. |k| and |u| up to 1 + tolerance are clamped
/// to 1 (a pose that is reachable but rounded just outside); beyond, the pose is
/// unreachable. k is a height over R0 = 29.2 cm, so 1e-9 is ~3e-8 cm.
struct IkTolerances {
  double clamp = 1e-9;
  /// Below this, s4, sqrt(ox^2 + oy^2) or sqrt(X^2 + Y^2) (cm) count as zero
  /// and the free-angle rule of IkSolutionStatus applies.
  double singular = 1e-12;
};

/// All closed-form solutions for base_T_ee = 0T_E (rotation block must be a
/// rotation; translation in cm). q_ref supplies the free angle at singular
/// poses (pass the current joint vector). Never throws, never returns a NaN.
IkSolutions InverseKinematics(const Transform& base_T_ee, const JointLimits& limits = {},
                              const JointVector& q_ref = JointVector::Zero(),
                              const IkTolerances& tolerances = {});

/// Per-joint weights of the shortest-path selector. The cost of moving from
/// q_from to q is sum_i (w_i * delta_i)^2, with delta_i = WrapAngle(q_i - from_i)
/// for the revolute joints (rad) and delta_2 = d2 - from_d2 (cm). The d2 weight
/// converts cm into the radian scale of the others: one radian at an arm joint
/// sweeps the end-effector by about one link (28.5 cm), so by default a
/// centimetre of driving counts as 1/28.5 rad. Raise a weight to penalize a
/// slow or costly joint (for example the base turns theta1, theta3).
struct SelectionWeights {
  JointVector w = (JointVector() << 1.0, 1.0 / 28.5, 1.0, 1.0, 1.0, 1.0).finished();
};

/// Cost used by SelectSolution (see SelectionWeights).
double WeightedJointDistance(const JointVector& q_from, const JointVector& q,
                             const SelectionWeights& weights = {});

/// Index into ik.solutions of the within-limits solution with the least
/// WeightedJointDistance from q_from, or -1 if none is within limits. Ties go to
/// the lower index.
int SelectSolution(const IkSolutions& ik, const JointVector& q_from,
                   const SelectionWeights& weights = {});

// ---------------------------------------------------------------------------
// Numeric inverse kinematics, two kinds. Each finds one solution near q_seed and
// knows nothing of the other three closed-form ones; neither respects joint
// limits (a converged q may have d2 < 0, the mirror (theta1 + pi, -d2,
// theta3 - pi) of a docs/method.md solution). Both drive the same pose error to zero:
//   e(q) = [R^T (p* - p) (cm); log(R^T R*) (rad)],
// the twist of the goal seen in {E}, the frame of E_J, so J dq = e is the
// linearization (exact at e = 0, hence quadratic convergence for Newton).
//
// - NumericInverseKinematics: damped least squares with Levenberg-Marquardt
//   damping and a step cap. The robust fallback: it converges from far seeds
//   and through near-singular Jacobians, at the price of more iterations.
// - NewtonRaphsonInverseKinematics: the textbook baseline the closed form is
//   benchmarked against, full Newton steps dq = J^-1 e by a partial-pivot LU.
//   Fast from a warm start, but it diverges or stalls from far seeds and stops
//   at a singular J.
// Used by the tests (completeness of the closed form) and by the benchmark that
// measures what the closed form saves.
// ---------------------------------------------------------------------------

/// How a numeric IK call ended. Whatever the status, NumericIkResult::q is
/// finite (the last iterate, or the seed) and error is its pose error.
enum class NumericIkStatus : std::uint8_t {
  kConverged,         ///< |e| < tolerance.
  kMaxIterations,     ///< the iteration cap came first (diverging, or unreachable).
  kSingularJacobian,  ///< Newton-Raphson only: J has no usable inverse at q.
  kInvalidInput,      ///< a non-finite entry in the pose or the seed.
};

const char* ToString(NumericIkStatus status);

struct NumericIkResult {
  JointVector q = JointVector::Zero();
  NumericIkStatus status = NumericIkStatus::kInvalidInput;
  /// Levenberg-Marquardt: damped steps tried (accepted or not). Newton-Raphson:
  /// Newton steps taken (one Jacobian and one LU each).
  int iterations = 0;
  double error = 0.0;  ///< |e(q)| (mixed cm, rad); infinity for kInvalidInput

  bool converged() const { return status == NumericIkStatus::kConverged; }
};

struct NumericIkOptions {
  int max_iterations = 100;
  /// Stop when |e| is below this.
  double tolerance = 1e-11;
  /// Initial damping lambda of dq = J^T (J J^T + lambda^2 I)^-1 e; adapted as
  /// in Levenberg-Marquardt (/10 after a step that lowers the error, x10 and
  /// retry after one that does not).
  double damping = 1e-3;
  /// Largest revolute-joint step per iteration (rad); the whole step is scaled
  /// down to respect it, which keeps far seeds from overshooting.
  double max_angle_step = 0.5;
};

/// Damped least squares (Levenberg-Marquardt); statuses kConverged,
/// kMaxIterations, kInvalidInput.
NumericIkResult NumericInverseKinematics(const Transform& base_T_ee, const JointVector& q_seed,
                                         const NumericIkOptions& options = {});

struct NewtonRaphsonOptions {
  /// Newton converges in a handful of steps or not at all; the cap bounds the
  /// cost of the second case.
  int max_iterations = 30;
  /// Stop when |e| is below this: 1e-10, below the 1e-9 to which every
  /// closed-form solution reproduces its pose in the tests.
  double tolerance = 1e-10;
  /// J counts as singular when its smallest LU pivot is below this times its
  /// largest (relative, as J mixes cm and rad columns). Measured: over 100,000
  /// uniformly random q the ratio is above 9e-8 (median 5e-3); at the singular
  /// q (s4 = 0, c5 = 0, d2 = 0) it is 0 to 2e-18, rounding.
  double singular_pivot = 1e-12;
};

/// Plain Newton-Raphson: q <- q + J(q)^-1 e(q) until |e| < tolerance, revolute
/// angles wrapped to (-pi, pi] after each step. Statuses kConverged,
/// kMaxIterations, kSingularJacobian (q is then where J became singular),
/// kInvalidInput. Allocation-free, never throws, never returns a NaN.
NumericIkResult NewtonRaphsonInverseKinematics(const Transform& base_T_ee,
                                               const JointVector& q_seed,
                                               const NewtonRaphsonOptions& options = {});

namespace internal {
/// atan2(y, x) to within 1e-15 rad of std::atan2 (same conventions at zeros,
/// infinities and NaN), several times faster; used by InverseKinematics.
double FastAtan2(double y, double x);
/// The same for finite arguments only (no fallback test), and two of those at
/// once in the lanes of a 2-wide vector; both equal FastAtan2 bit for bit.
double FastAtan2Finite(double y, double x);
void FastAtan2FinitePair(double y0, double x0, double y1, double x1, double* a0, double* a1);
}  // namespace internal

}  // namespace vsgrasp
