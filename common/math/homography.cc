#include "common/math/homography.h"

#include <Eigen/Jacobi>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/base/assert.h"

// Derivation of docs/method.md §4.2's equations (checked here once, relied on below).
//
// Plane convention. Let a plane be {X : n^T X + d = 0}, n unit and pointing from
// the plane toward the camera (the camera centre X = 0 gives n^T X + d = d > 0),
// d > 0 its distance. For a point X_a on it, n^T X_a / d = -1, so with
// b_T_a = [R t]:
//     X_b = R X_a + t = R X_a - t (n^T X_a) / d = (R - t n^T / d) X_a,
// and dividing by depths, [x_b; 1] ~ (R - t n^T / d) [x_a; 1]. This is docs/method.md's
// form. (Had we written the plane n^T X = d, as Hartley-Zisserman and OpenCV do,
// the same homography would read R + t n^T / d with the opposite n.)
//
// Step 1. With lambda H = R - t n^T / d (lambda absorbs the unknown scale and sign
// of the DLT's H), R = lambda H + t n^T / d and R^T R = I give
//     lambda R^T H + (R^T t) (n / d)^T = I,
// whose (j, k) entry is r_j^T (lambda h_k) + (n_k / d) r_j^T t = delta_jk: exactly
// docs/method.md's nine equations, linear in (lambda, n/d). The plane moves with the
// camera: X_a = R^T (X_b - t), so n^T R^T X_b - n^T R^T t + d = 0, i.e.
// n' = R n and d' = d - n'^T t, as docs/method.md says.
//
// Step 2. With alpha H = R - t n'^T / d' and R_k1 n' = e3, multiplying on the right
// by R_k1^T gives alpha H R_k1^T = R R_k1^T - t e3^T / d': the first two columns of
// alpha H R_k1^T are those of the rotation R R_k1^T. Transposed, the first two rows
// of alpha R_k1 H^T = [alpha r1^T; alpha r2^T; ...] are the first two rows of
// Q = R_k1 R^T. Rows of a rotation are orthonormal and row3 = row1 x row2, so
// alpha = 1/|r1| = 1/|r2| (docs/method.md averages: 2 / (|r1| + |r2|)) and
// Q = [alpha r1^T; alpha r2^T; alpha^2 (r1 x r2)^T]. Hence
//     R = Q^T R_k1 = [alpha r1, alpha r2, alpha^2 (r1 x r2)] R_k1   (as columns),
// docs/method.md's formula. Finally (R - alpha H) n' = t n'^T n' / d' = t / d', so
// t = d' (R - alpha H) n'. det(R - t n'^T/d') = 1 - n'^T R^T t / d', which is
// positive exactly when both camera centres are on the same side of the plane,
// so flipping H to det(H) > 0 makes alpha > 0. Only R_k1 n' = e3 is used: any
// such rotation works, which is what makes n' = -e3 (camera facing the mark
// squarely, where k1 = n' x e3 is undefined) easy to handle.
//
// The tests check every one of these statements on synthetic scenes.

namespace vsgrasp {
namespace {

// Relative size below which a singular value counts as zero. Exactly degenerate
// input gives ratios of about 1e-16; a valid, well-spread configuration after
// Hartley normalization gives ratios above 1e-3.
constexpr double kRankTolerance = 1e-9;
// A minimal RANSAC sample whose Hartley-normalized points (spread ~ sqrt(2)) span a
// triangle with twice-area below this has three (nearly) collinear points.
constexpr double kMinSampleDoubleArea = 1e-6;
// Translations below this count as no translation in step 1: the arm cannot
// resolve 10 nm, and the plane would be pure noise.
constexpr double kMinTranslationCm = 1e-6;

// Hartley normalization x_n = scale (x - centroid): zero centroid, mean distance
// sqrt(2) from the origin.
struct Normalizer {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  double scale = 1.0;

  Eigen::Vector2d Apply(const Eigen::Vector2d& p) const { return scale * (p - centroid); }
  Eigen::Matrix3d Matrix() const {
    Eigen::Matrix3d T;
    T << scale, 0, -scale * centroid.x(), 0, scale, -scale * centroid.y(), 0, 0, 1;
    return T;
  }
  Eigen::Matrix3d Inverse() const {
    Eigen::Matrix3d T;
    T << 1 / scale, 0, centroid.x(), 0, 1 / scale, centroid.y(), 0, 0, 1;
    return T;
  }
};

// Returns false when the used points coincide (no spread to normalize).
template <typename Use>
bool ComputeNormalizer(const ImagePoints& points, Use use, Normalizer* out) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!use(i)) continue;
    sum += points.col(i);
    ++count;
  }
  if (count == 0) return false;
  out->centroid = sum / count;
  double distance_sum = 0.0;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (use(i)) distance_sum += (points.col(i) - out->centroid).norm();
  }
  const double mean_distance = distance_sum / count;
  const double extent = std::max(1.0, out->centroid.lpNorm<Eigen::Infinity>());
  if (!(mean_distance > 1e-12 * extent)) return false;
  out->scale = std::sqrt(2.0) / mean_distance;
  return true;
}

// Reduces the 2N x 9 DLT matrix A to a 9x9 upper-triangular R with A = Q R, one
// row at a time by Givens rotations, so that A's right singular vectors are R's.
//
// Why not the 9x9 normal matrix A^T A (what OpenCV's DLT uses)? Its eigenvectors
// carry the square of A's condition number. Hartley's isotropic scaling keeps
// that harmless for round point sets, not for elongated ones (corners along an
// edge, a mark at a grazing angle): on noiseless 100:1 sets the tests measure
// 1.9e-12 relative error in H from A^T A against 1.2e-14 from the SVD of A, and
// 1.7e-10 against 1.1e-13 at 1000:1. Why not a 2N x 9 matrix and its SVD? It needs
// either the heap or a compile-time cap on N. The streaming QR keeps SVD(A)'s
// accuracy with fixed 10x9 storage, any N, and about 250 flops per row.
class DltAccumulator {
 public:
  void AddRow(const Eigen::Matrix<double, 1, 9>& row) {
    m_.row(9) = row;
    for (int k = 0; k < 9; ++k) {
      if (m_(9, k) == 0.0) continue;
      Eigen::JacobiRotation<double> rotation;
      rotation.makeGivens(m_(k, k), m_(9, k));
      auto block = m_.rightCols(9 - k);
      block.applyOnTheLeft(k, 9, rotation.adjoint());
      m_(9, k) = 0.0;  // exactly, rather than a rounding residue
    }
  }
  Eigen::Matrix<double, 9, 9> R() const { return m_.topRows<9>(); }

 private:
  Eigen::Matrix<double, 10, 9> m_ = Eigen::Matrix<double, 10, 9>::Zero();
};

// Scales to ||H||_F = 1 with det(H) > 0.
Eigen::Matrix3d Canonical(const Eigen::Matrix3d& H) {
  const Eigen::Matrix3d unit = H / H.norm();
  return unit.determinant() < 0 ? Eigen::Matrix3d(-unit) : unit;
}

double SingularValueRatio(const Eigen::Matrix3d& M) {
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(M).singularValues();
  return sv(0) > 0 ? sv(2) / sv(0) : 0.0;
}

template <typename Use>
HomographyEstimate DltImpl(const ImagePoints& points1, const ImagePoints& points2, Use use) {
  VSGRASP_DEMAND(points1.cols() == points2.cols());
  HomographyEstimate out;
  int count = 0;
  for (Eigen::Index i = 0; i < points1.cols(); ++i) {
    if (!use(i)) continue;
    ++count;
    if (!points1.col(i).allFinite() || !points2.col(i).allFinite()) {
      out.status = HomographyStatus::kNonFiniteInput;
      return out;
    }
  }
  if (count < 4) {
    out.status = HomographyStatus::kTooFewPoints;
    return out;
  }
  Normalizer n1, n2;
  if (!ComputeNormalizer(points1, use, &n1) || !ComputeNormalizer(points2, use, &n2)) {
    out.status = HomographyStatus::kDegenerateConfiguration;
    return out;
  }

  // x2 x (H x1) = 0 gives two independent rows per correspondence, h = H row-major.
  DltAccumulator accumulator;
  Eigen::Matrix<double, 1, 9> row;
  for (Eigen::Index i = 0; i < points1.cols(); ++i) {
    if (!use(i)) continue;
    const Eigen::Vector2d p = n1.Apply(points1.col(i));
    const Eigen::Vector2d q = n2.Apply(points2.col(i));
    const double x = p.x(), y = p.y(), u = q.x(), v = q.y();
    row << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
    accumulator.AddRow(row);
    row << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
    accumulator.AddRow(row);
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> svd(accumulator.R(), Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  // A second (near) null vector: a family of homographies fits, e.g. collinear
  // points, or 3 of 4 collinear in both images.
  if (!(sv(7) > kRankTolerance * sv(0))) {
    out.status = HomographyStatus::kDegenerateConfiguration;
    return out;
  }
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d H_normalized;
  H_normalized << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  // A unique but singular H: the points are collinear in one image only.
  if (!(SingularValueRatio(H_normalized) > kRankTolerance)) {
    out.status = HomographyStatus::kDegenerateConfiguration;
    return out;
  }
  const Eigen::Matrix3d H = Canonical(n2.Inverse() * H_normalized * n1.Matrix());
  if (!H.allFinite()) {
    out.status = HomographyStatus::kDegenerateConfiguration;
    return out;
  }
  out.H = H;
  out.status = HomographyStatus::kOk;
  return out;
}

// Uniform index in [0, n) from the raw 64-bit stream, by rejection. Written out
// because std::uniform_int_distribution's algorithm is implementation-defined:
// this keeps a seed's results equal across standard libraries.
Eigen::Index UniformIndex(std::mt19937_64& rng, Eigen::Index n) {
  const std::uint64_t range = static_cast<std::uint64_t>(n);
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % range;
  std::uint64_t r;
  do {
    r = rng();
  } while (r >= limit);
  return static_cast<Eigen::Index>(r % range);
}

double DoubleArea(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return u.x() * v.y() - u.y() * v.x();
}

bool HasCollinearTriple(const Eigen::Vector2d p[4]) {
  static constexpr int kTriples[4][3] = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  for (const auto& t : kTriples) {
    if (std::abs(DoubleArea(p[t[0]], p[t[1]], p[t[2]])) < kMinSampleDoubleArea) return true;
  }
  return false;
}

// Exact homography through 4 Hartley-normalized correspondences with h33 = 1.
// h33 = 0 would mean the normalized origin (the points' centroid, inside their
// convex hull on the plane's image) maps to infinity, which a plane seen by a
// camera cannot do; such samples come out singular and are skipped. An 8x8 LU is
// several times cheaper than the SVD of the 9x9 system.
bool MinimalHomography(const Eigen::Vector2d p[4], const Eigen::Vector2d q[4], Eigen::Matrix3d* H) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int i = 0; i < 4; ++i) {
    const double x = p[i].x(), y = p[i].y(), u = q[i].x(), v = q[i].y();
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b(2 * i) = u;
    b(2 * i + 1) = v;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  if (!h.allFinite()) return false;
  *H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return true;
}

// Squared symmetric transfer error (mean of the two squared one-way errors).
double SquaredTransferError(const Eigen::Matrix3d& H, const Eigen::Matrix3d& H_inverse,
                            const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  const Eigen::Vector3d forward = H * p.homogeneous();
  const Eigen::Vector3d backward = H_inverse * q.homogeneous();
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  if (!(std::abs(forward.z()) > 0) || !(std::abs(backward.z()) > 0)) return kInfinity;
  const double e = 0.5 * ((q - forward.hnormalized()).squaredNorm() +
                          (p - backward.hnormalized()).squaredNorm());
  return std::isfinite(e) ? e : kInfinity;
}

struct Score {
  double cost = std::numeric_limits<double>::infinity();  // MSAC: sum min(e^2, t^2)
  int inliers = 0;
};

Score ScoreHomography(const Eigen::Matrix3d& H, const ImagePoints& points1,
                      const ImagePoints& points2, double threshold_squared) {
  Score score;
  const double det = H.determinant();
  if (!(std::abs(det) > 0) || !std::isfinite(det)) return score;
  const Eigen::Matrix3d H_inverse = H.inverse();
  score.cost = 0.0;
  for (Eigen::Index i = 0; i < points1.cols(); ++i) {
    const double e = SquaredTransferError(H, H_inverse, points1.col(i), points2.col(i));
    if (e <= threshold_squared) {
      score.cost += e;
      ++score.inliers;
    } else {
      score.cost += threshold_squared;
    }
  }
  return score;
}

int Classify(const Eigen::Matrix3d& H, const ImagePoints& points1, const ImagePoints& points2,
             double threshold_squared, Eigen::Ref<InlierMask> mask) {
  const Eigen::Matrix3d H_inverse = H.inverse();
  int count = 0;
  for (Eigen::Index i = 0; i < points1.cols(); ++i) {
    mask(i) =
        SquaredTransferError(H, H_inverse, points1.col(i), points2.col(i)) <= threshold_squared;
    count += mask(i) ? 1 : 0;
  }
  return count;
}

int RequiredIterations(double inlier_ratio, double confidence, int max_iterations) {
  const double all_inlier = std::pow(inlier_ratio, 4);
  if (all_inlier >= 1.0) return 1;
  if (all_inlier <= 0.0) return max_iterations;
  const double n = std::log(1.0 - confidence) / std::log(1.0 - all_inlier);
  if (!(n < max_iterations)) return max_iterations;
  return std::max(1, static_cast<int>(std::ceil(n)));
}

}  // namespace

const char* ToString(HomographyStatus status) {
  switch (status) {
    case HomographyStatus::kOk:
      return "ok";
    case HomographyStatus::kTooFewPoints:
      return "too few points";
    case HomographyStatus::kNonFiniteInput:
      return "non-finite input";
    case HomographyStatus::kDegenerateConfiguration:
      return "degenerate configuration";
    case HomographyStatus::kNoConsensus:
      return "no consensus";
    case HomographyStatus::kInvalidHomography:
      return "invalid homography";
    case HomographyStatus::kUnobservablePlane:
      return "unobservable plane";
    case HomographyStatus::kInvalidPlane:
      return "invalid plane";
  }
  return "unknown";
}

HomographyEstimate HomographyDlt(const ImagePoints& points1, const ImagePoints& points2) {
  return DltImpl(points1, points2, [](Eigen::Index) { return true; });
}

HomographyEstimate HomographyDlt(const ImagePoints& points1, const ImagePoints& points2,
                                 const Eigen::Ref<const InlierMask>& mask) {
  VSGRASP_DEMAND(mask.size() == points1.cols());
  return DltImpl(points1, points2, [&mask](Eigen::Index i) { return mask(i); });
}

double SymmetricTransferError(const Eigen::Matrix3d& H, const Eigen::Vector2d& point1,
                              const Eigen::Vector2d& point2) {
  const double det = H.determinant();
  if (!(std::abs(det) > 0) || !std::isfinite(det)) {
    return std::numeric_limits<double>::infinity();
  }
  return std::sqrt(SquaredTransferError(H, H.inverse(), point1, point2));
}

RansacHomographyEstimate HomographyRansac(const ImagePoints& points1, const ImagePoints& points2,
                                          const RansacOptions& options,
                                          Eigen::Ref<InlierMask> inliers) {
  VSGRASP_DEMAND(points1.cols() == points2.cols());
  VSGRASP_DEMAND(inliers.size() == points1.cols());
  VSGRASP_DEMAND(options.inlier_threshold > 0 && std::isfinite(options.inlier_threshold));
  VSGRASP_DEMAND(options.confidence > 0 && options.confidence < 1);
  VSGRASP_DEMAND(options.max_iterations > 0 && options.refit_rounds >= 0);
  RansacHomographyEstimate out;
  inliers.setConstant(false);
  const Eigen::Index n = points1.cols();
  if (n < 4 || n < options.min_inliers) {
    out.status = HomographyStatus::kTooFewPoints;
    return out;
  }
  if (!points1.allFinite() || !points2.allFinite()) {
    out.status = HomographyStatus::kNonFiniteInput;
    return out;
  }
  const auto all = [](Eigen::Index) { return true; };
  Normalizer n1, n2;
  if (!ComputeNormalizer(points1, all, &n1) || !ComputeNormalizer(points2, all, &n2)) {
    out.status = HomographyStatus::kDegenerateConfiguration;
    return out;
  }
  const Eigen::Matrix3d T1 = n1.Matrix(), T2_inverse = n2.Inverse();
  const double threshold_squared = options.inlier_threshold * options.inlier_threshold;

  std::mt19937_64 rng(options.seed);
  Score best;
  Eigen::Matrix3d best_H = Eigen::Matrix3d::Zero();
  int required = options.max_iterations;
  // Degenerate samples do not count as iterations; this bounds the draws when
  // (nearly) all of them are degenerate.
  const long max_draws = 20L * options.max_iterations;
  for (long draw = 0; out.iterations < required && draw < max_draws; ++draw) {
    Eigen::Index sample[4];
    for (int k = 0; k < 4; ++k) {
      bool repeated;
      do {
        sample[k] = UniformIndex(rng, n);
        repeated = false;
        for (int j = 0; j < k; ++j) repeated = repeated || sample[j] == sample[k];
      } while (repeated);
    }
    Eigen::Vector2d p[4], q[4];
    for (int k = 0; k < 4; ++k) {
      p[k] = n1.Apply(points1.col(sample[k]));
      q[k] = n2.Apply(points2.col(sample[k]));
    }
    if (HasCollinearTriple(p) || HasCollinearTriple(q)) continue;
    Eigen::Matrix3d H_normalized;
    if (!MinimalHomography(p, q, &H_normalized)) continue;
    ++out.iterations;
    const Eigen::Matrix3d H = T2_inverse * H_normalized * T1;
    const Score score = ScoreHomography(H, points1, points2, threshold_squared);
    if (score.cost < best.cost) {
      best = score;
      best_H = H;
      required = RequiredIterations(static_cast<double>(score.inliers) / n, options.confidence,
                                    options.max_iterations);
    }
  }
  if (best.inliers == 0) {  // no hypothesis at all: every sample was degenerate
    out.status = HomographyStatus::kDegenerateConfiguration;
    return out;
  }

  // Refit on the inliers and re-classify, while the inlier set grows. The
  // returned mask is exactly the points within the threshold of the returned H.
  Eigen::Matrix3d H = Canonical(best_H);
  int count = Classify(H, points1, points2, threshold_squared, inliers);
  for (int round = 0; round < options.refit_rounds && count >= 4; ++round) {
    const HomographyEstimate refit = HomographyDlt(points1, points2, inliers);
    if (refit.status != HomographyStatus::kOk) break;
    H = refit.H;
    const int previous = count;
    count = Classify(H, points1, points2, threshold_squared, inliers);
    if (count <= previous) break;
  }
  if (count < std::max(4, options.min_inliers)) {
    inliers.setConstant(false);
    out.status = HomographyStatus::kNoConsensus;
    return out;
  }
  const Eigen::Matrix3d H_inverse = H.inverse();
  double sum_squared = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (inliers(i)) {
      sum_squared += SquaredTransferError(H, H_inverse, points1.col(i), points2.col(i));
    }
  }
  out.H = H;
  out.inlier_count = count;
  out.inlier_rms_error = std::sqrt(sum_squared / count);
  out.status = HomographyStatus::kOk;
  return out;
}

Eigen::Matrix3d EuclideanHomographyFromPixelHomography(const Eigen::Matrix3d& H_px,
                                                       const Eigen::Matrix3d& K) {
  const Eigen::Matrix3d H = K.inverse() * H_px * K;
  return H / H.norm();
}

PlaneFromMotionEstimate PlaneFromKnownMotion(const Eigen::Matrix3d& cam_prime_H_cam,
                                             const Transform& cam_prime_T_cam) {
  PlaneFromMotionEstimate out;
  if (!cam_prime_H_cam.allFinite() || !cam_prime_T_cam.matrix().allFinite()) {
    out.status = HomographyStatus::kNonFiniteInput;
    return out;
  }
  const double h_norm = cam_prime_H_cam.norm();
  if (!(h_norm > 0) || !(SingularValueRatio(cam_prime_H_cam / h_norm) > kRankTolerance)) {
    out.status = HomographyStatus::kInvalidHomography;
    return out;
  }
  const Eigen::Matrix3d H = cam_prime_H_cam / h_norm;  // docs/method.md: ||H||_F = 1
  const Eigen::Matrix3d R = cam_prime_T_cam.linear();
  const Eigen::Vector3d t = cam_prime_T_cam.translation();
  const double t_norm = t.norm();
  if (!(t_norm > kMinTranslationCm)) {
    out.status = HomographyStatus::kUnobservablePlane;  // pure rotation: H = R
    return out;
  }

  // Unknowns x = (lambda, |t| n/d): the n/d columns are scaled by |t| so that all
  // four columns have unit norm and the singular values measure observability.
  const Eigen::Matrix3d Rt_H = R.transpose() * H;
  const Eigen::Vector3d Rt_t_unit = R.transpose() * t / t_norm;
  Eigen::Matrix<double, 9, 4> A = Eigen::Matrix<double, 9, 4>::Zero();
  Eigen::Matrix<double, 9, 1> b = Eigen::Matrix<double, 9, 1>::Zero();
  for (int j = 0; j < 3; ++j) {
    for (int k = 0; k < 3; ++k) {
      const int row = 3 * j + k;
      A(row, 0) = Rt_H(j, k);
      A(row, 1 + k) = Rt_t_unit(j);
      b(row) = j == k ? 1.0 : 0.0;
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 4>> svd(
      A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv(3) > kRankTolerance * sv(0))) {
    out.status = HomographyStatus::kUnobservablePlane;
    return out;
  }
  const Eigen::Matrix<double, 4, 1> x = svd.solve(b);
  const Eigen::Vector3d n_over_d = x.tail<3>() / t_norm;
  const double inverse_distance = n_over_d.norm();
  // n/d = 0 means H = lambda^-1 R: the plane at infinity, no depth information.
  // |t| / d below kRankTolerance is that up to rounding.
  if (!(inverse_distance * t_norm > kRankTolerance) || !std::isfinite(inverse_distance)) {
    out.status = HomographyStatus::kUnobservablePlane;
    return out;
  }
  out.lambda = x(0) / h_norm;  // for the H as given, not the normalized one
  out.residual_rms = (A * x - b).norm() / 3.0;
  out.plane_in_cam.distance_cm = 1.0 / inverse_distance;
  out.plane_in_cam.normal = n_over_d / inverse_distance;
  out.plane_in_cam_prime.normal = R * out.plane_in_cam.normal;
  out.plane_in_cam_prime.distance_cm =
      out.plane_in_cam.distance_cm - out.plane_in_cam_prime.normal.dot(t);
  out.baseline_ratio = t_norm / out.plane_in_cam.distance_cm;
  // d' <= 0 puts {c'} on or behind the plane it is supposed to see: H and the
  // motion do not belong together.
  if (!(out.plane_in_cam_prime.distance_cm > 0)) {
    out.status = HomographyStatus::kInvalidHomography;
    return out;
  }
  out.status = HomographyStatus::kOk;
  return out;
}

Eigen::Matrix3d RotationTakingNormalToZ(const Eigen::Vector3d& normal) {
  const Eigen::Vector3d n = normal.normalized();
  // n x e3 = (n_y, -n_x, 0) is computed exactly, so k1 stays accurate however
  // close n is to +-e3; hand-written Rodrigues (docs/method.md's form) rather than
  // Eigen::Quaternion::FromTwoVectors, whose 1 + cos(theta) loses digits there.
  const Eigen::Vector3d axis(n.y(), -n.x(), 0.0);
  const double sin_theta = axis.norm();
  if (sin_theta == 0.0) {
    if (n.z() > 0) return Eigen::Matrix3d::Identity();
    return RotX(M_PI);  // n = -e3: any half-turn about an axis in the x-y plane
  }
  const Eigen::Vector3d k = axis / sin_theta;
  const double theta = std::atan2(sin_theta, n.z());  // acos(n^T e3), accurate at 0, pi
  const double c = std::cos(theta), s = std::sin(theta);
  return c * Eigen::Matrix3d::Identity() + s * Skew(k) + (1.0 - c) * k * k.transpose();
}

PlaneFromViewEstimate PlaneFromMetricHomography(const Eigen::Matrix3d& cam_H_mark) {
  PlaneFromViewEstimate out;
  if (!cam_H_mark.allFinite()) {
    out.status = HomographyStatus::kNonFiniteInput;
    return out;
  }
  const double h_norm = cam_H_mark.norm();
  if (!(h_norm > 0) || !(SingularValueRatio(cam_H_mark / h_norm) > kRankTolerance)) return out;
  const Eigen::Matrix3d H = cam_H_mark / h_norm;
  const double n1 = H.col(0).norm(), n2 = H.col(1).norm();
  // lambda [h1 h2 h3] = [r1 r2 t]: |r1| = |r2| = 1 fixes |lambda|, the mark in
  // front of the camera (t_z > 0) its sign.
  double lambda = 2.0 / (n1 + n2);
  if (H(2, 2) < 0.0) lambda = -lambda;
  const Eigen::Vector3d r1 = lambda * H.col(0);
  const Eigen::Vector3d r2 = lambda * H.col(1);
  const Eigen::Vector3d t_cm = lambda * H.col(2);
  if (!(t_cm.z() > 0.0)) return out;
  Eigen::Vector3d n = r1.cross(r2);
  if (!(n.norm() > 0.0)) return out;
  n.normalize();
  // Toward the camera: the camera (the origin) on the side n points to.
  if (n.dot(t_cm) > 0.0) n = -n;
  out.plane_in_cam.normal = n;
  out.plane_in_cam.distance_cm = -n.dot(t_cm);
  if (!(out.plane_in_cam.distance_cm > 0.0)) return out;
  out.column_norm_mismatch = std::abs(n1 - n2) / (n1 + n2);
  out.status = HomographyStatus::kOk;
  return out;
}

PoseFromHomographyEstimate PoseFromHomographyAndPlane(const Eigen::Matrix3d& cam_star_H_cam_prime,
                                                      const Plane& plane_in_cam_prime) {
  PoseFromHomographyEstimate out;
  if (!cam_star_H_cam_prime.allFinite() || !plane_in_cam_prime.normal.allFinite() ||
      !std::isfinite(plane_in_cam_prime.distance_cm)) {
    out.status = HomographyStatus::kNonFiniteInput;
    return out;
  }
  const double normal_norm = plane_in_cam_prime.normal.norm();
  const double d = plane_in_cam_prime.distance_cm;
  if (!(normal_norm > 0) || !(d > 0)) {
    out.status = HomographyStatus::kInvalidPlane;
    return out;
  }
  const double h_norm = cam_star_H_cam_prime.norm();
  if (!(h_norm > 0) || !(SingularValueRatio(cam_star_H_cam_prime / h_norm) > kRankTolerance)) {
    out.status = HomographyStatus::kInvalidHomography;
    return out;
  }
  const Eigen::Vector3d n = plane_in_cam_prime.normal / normal_norm;
  const Eigen::Matrix3d H = Canonical(cam_star_H_cam_prime);  // det(H) > 0

  const Eigen::Matrix3d R_k1 = RotationTakingNormalToZ(n);
  const Eigen::Matrix3d M = R_k1 * H.transpose();  // [r1^T; r2^T; c^T]
  const Eigen::Vector3d r1 = M.row(0).transpose();
  const Eigen::Vector3d r2 = M.row(1).transpose();
  const double alpha = 2.0 / (r1.norm() + r2.norm());
  Eigen::Matrix3d Q_transpose;  // columns alpha r1, alpha r2, alpha^2 r1 x r2
  Q_transpose.col(0) = alpha * r1;
  Q_transpose.col(1) = alpha * r2;
  Q_transpose.col(2) = alpha * alpha * r1.cross(r2);
  const Eigen::Matrix3d R = ProjectToRotation(Q_transpose * R_k1);
  const Eigen::Vector3d t = d * (R - alpha * H) * n;

  out.cam_star_T_cam_prime = Transform::Identity();
  out.cam_star_T_cam_prime.linear() = R;
  out.cam_star_T_cam_prime.translation() = t;
  out.alpha = alpha;
  out.row_norm_mismatch = std::abs(r1.norm() - r2.norm()) / (r1.norm() + r2.norm());
  out.status = HomographyStatus::kOk;
  return out;
}

Transform CamPrimeTCamFromArmMotion(const Transform& base_T_ee, const Transform& base_T_ee_prime,
                                    const Transform& ee_T_cam) {
  return ee_T_cam.inverse() * base_T_ee_prime.inverse() * base_T_ee * ee_T_cam;
}

Transform BaseTEeStarFromCameraPose(const Transform& base_T_ee_prime, const Transform& ee_T_cam,
                                    const Transform& cam_star_T_cam_prime) {
  return base_T_ee_prime * ee_T_cam * cam_star_T_cam_prime.inverse() * ee_T_cam.inverse();
}

}  // namespace vsgrasp
