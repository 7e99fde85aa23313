#include "common/math/homography.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>
#include <vector>

#include "common/math/rotation.h"

// Heap accounting for the no-allocation test: this binary interposes malloc,
// calloc and realloc (glibc exports the real ones as __libc_*). operator new and
// Eigen's aligned_malloc both end up here.
#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* pointer, size_t size);
}
namespace {
bool g_count_allocations = false;
long g_allocations = 0;
}  // namespace
extern "C" void* malloc(size_t size) {
  if (g_count_allocations) ++g_allocations;
  return __libc_malloc(size);
}
extern "C" void* calloc(size_t count, size_t size) {
  if (g_count_allocations) ++g_allocations;
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* pointer, size_t size) {
  if (g_count_allocations) ++g_allocations;
  return __libc_realloc(pointer, size);
}
#define VSGRASP_CAN_COUNT_ALLOCATIONS 1
#endif

namespace vsgrasp {
namespace {

using Eigen::Matrix2Xd;
using Eigen::Matrix3d;
using Eigen::Matrix3Xd;
using Eigen::Vector2d;
using Eigen::Vector3d;

// docs/method.md §5's intrinsics, for tests in pixels.
const Matrix3d kK =
    (Matrix3d() << 816.09924, 0, 391.05409, 0, 800.56461, 221.07601, 0, 0, 1).finished();

Matrix3d Canon(const Matrix3d& H) {
  const Matrix3d unit = H / H.norm();
  return unit.determinant() < 0 ? Matrix3d(-unit) : unit;
}

double HomographyDistance(const Matrix3d& A, const Matrix3d& B) {
  return (Canon(A) - Canon(B)).norm();
}

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// A plane facing the camera (normal toward it, docs/method.md's convention n^T X + d = 0),
// tilted by up to max_tilt from square-on.
Plane RandomPlane(std::mt19937& rng, double max_tilt = 0.8) {
  Plane plane;
  plane.normal =
      -(RotZ(Uniform(rng, -M_PI, M_PI)) * RotX(Uniform(rng, 0, max_tilt)) * Vector3d::UnitZ());
  plane.distance_cm = Uniform(rng, 20, 45);
  return plane;
}

// Points on the plane seen at normalized image coordinates within +-half_width.
Matrix3Xd PointsOnPlane(const Plane& plane, int count, std::mt19937& rng, double half_width = 0.3,
                        double half_height = -1) {
  if (half_height < 0) half_height = half_width;
  Matrix3Xd X(3, count);
  for (int i = 0; i < count; ++i) {
    const Vector3d ray(Uniform(rng, -half_width, half_width),
                       Uniform(rng, -half_height, half_height), 1.0);
    const double depth = -plane.distance_cm / plane.normal.dot(ray);
    EXPECT_GT(depth, 0);
    X.col(i) = depth * ray;
  }
  return X;
}

Transform RandomMotion(std::mt19937& rng, double max_angle, double max_translation_cm) {
  Transform T = Transform::Identity();
  T.linear() =
      RotationFromRpy(Uniform(rng, -max_angle, max_angle), Uniform(rng, -max_angle, max_angle),
                      Uniform(rng, -max_angle, max_angle));
  T.translation() =
      Vector3d(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -1, 1)) * max_translation_cm;
  return T;
}

Matrix3Xd Apply(const Transform& T, const Matrix3Xd& X) {
  return (T.linear() * X).colwise() + T.translation();
}

bool AllInFront(const Matrix3Xd& X, double min_depth_cm = 5.0) {
  return (X.row(2).array() > min_depth_cm).all();
}

Matrix2Xd Project(const Matrix3Xd& X) { return X.colwise().hnormalized(); }

Matrix2Xd ToPixels(const Matrix2Xd& x) {
  return (kK * x.colwise().homogeneous()).colwise().hnormalized();
}

Matrix2Xd AddNoise(const Matrix2Xd& x, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  Matrix2Xd out = x;
  for (Eigen::Index i = 0; i < out.size(); ++i) out.data()[i] += noise(rng);
  return out;
}

// The homography docs/method.md §4.2 writes down: b_H_a ~ R - t n_a^T / d_a.
Matrix3d MethodHomography(const Transform& b_T_a, const Plane& plane_in_a) {
  return b_T_a.linear() -
         b_T_a.translation() * plane_in_a.normal.transpose() / plane_in_a.distance_cm;
}

Plane TransformPlane(const Transform& b_T_a, const Plane& plane_in_a) {
  Plane plane;
  plane.normal = b_T_a.linear() * plane_in_a.normal;
  plane.distance_cm = plane_in_a.distance_cm - plane.normal.dot(b_T_a.translation());
  return plane;
}

double RmsTransferError(const Matrix3d& H, const Matrix2Xd& x1, const Matrix2Xd& x2) {
  double sum = 0;
  for (Eigen::Index i = 0; i < x1.cols(); ++i) {
    const double e = SymmetricTransferError(H, x1.col(i), x2.col(i));
    sum += e * e;
  }
  return std::sqrt(sum / x1.cols());
}

std::vector<cv::Point2d> ToCv(const Matrix2Xd& x) {
  std::vector<cv::Point2d> out;
  for (Eigen::Index i = 0; i < x.cols(); ++i) out.emplace_back(x(0, i), x(1, i));
  return out;
}

Matrix3d FromCv(const cv::Mat& m) {
  Matrix3d out;
  cv::cv2eigen(m, out);
  return out;
}

// A camera pair looking at one plane: pixels in both images, and the truth.
struct ImagePair {
  Plane plane_in_cam;
  Transform cam_prime_T_cam;
  Matrix2Xd x_cam, x_cam_prime;  // normalized coordinates, noiseless
};

ImagePair RandomImagePair(std::mt19937& rng, int count, double max_angle = 0.25,
                          double max_translation_cm = 8.0) {
  for (;;) {
    ImagePair pair;
    pair.plane_in_cam = RandomPlane(rng);
    const Matrix3Xd X = PointsOnPlane(pair.plane_in_cam, count, rng);
    pair.cam_prime_T_cam = RandomMotion(rng, max_angle, max_translation_cm);
    const Matrix3Xd X_prime = Apply(pair.cam_prime_T_cam, X);
    if (!AllInFront(X_prime)) continue;
    if (!(TransformPlane(pair.cam_prime_T_cam, pair.plane_in_cam).distance_cm > 5)) continue;
    pair.x_cam = Project(X);
    pair.x_cam_prime = Project(X_prime);
    return pair;
  }
}

// ---------------------------------------------------------------- conventions

// The derivation in homography.cc: for a plane n^T X + d = 0 (normal toward the
// camera), x' ~ (R - t n^T / d) x, docs/method.md's form; with the opposite sign it fails.
TEST(HomographyConventionTest, MethodFormMatchesImagesForNormalTowardCamera) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const ImagePair pair = RandomImagePair(rng, 20);
    const Vector3d n = pair.plane_in_cam.normal;
    EXPECT_LT(n.z(), 0) << "the plane's normal points back toward the camera";
    const Matrix3d H = MethodHomography(pair.cam_prime_T_cam, pair.plane_in_cam);
    EXPECT_LT(RmsTransferError(H, pair.x_cam, pair.x_cam_prime), 1e-12);
    // R + t n^T / d is the homography only with the other plane convention.
    const Matrix3d wrong_sign = pair.cam_prime_T_cam.linear() + pair.cam_prime_T_cam.translation() *
                                                                    n.transpose() /
                                                                    pair.plane_in_cam.distance_cm;
    EXPECT_GT(RmsTransferError(wrong_sign, pair.x_cam, pair.x_cam_prime), 1e-3);
    // docs/method.md's d' = d - n'^T t is right for this convention: points seen from {c'}.
    const Plane plane_prime = TransformPlane(pair.cam_prime_T_cam, pair.plane_in_cam);
    const Matrix3Xd X_prime = Apply(pair.cam_prime_T_cam, PointsOnPlane(pair.plane_in_cam, 5, rng));
    for (Eigen::Index i = 0; i < X_prime.cols(); ++i) {
      EXPECT_NEAR(plane_prime.normal.dot(X_prime.col(i)) + plane_prime.distance_cm, 0, 1e-10);
    }
  }
}

// ---------------------------------------------------------------- DLT

TEST(HomographyDltTest, RecoversKnownHomographyFromNoiselessPoints) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const int count = 4 + trial % 60;
    const ImagePair pair = RandomImagePair(rng, count);
    const Matrix3d H_true = MethodHomography(pair.cam_prime_T_cam, pair.plane_in_cam);
    const HomographyEstimate normalized = HomographyDlt(pair.x_cam, pair.x_cam_prime);
    ASSERT_EQ(normalized.status, HomographyStatus::kOk) << ToString(normalized.status);
    EXPECT_NEAR(normalized.H.norm(), 1.0, 1e-14);
    EXPECT_GT(normalized.H.determinant(), 0);
    EXPECT_LT(HomographyDistance(normalized.H, H_true), 1e-11) << "trial " << trial;
    // Same in pixels: H_px = K H K^-1.
    const HomographyEstimate pixels =
        HomographyDlt(ToPixels(pair.x_cam), ToPixels(pair.x_cam_prime));
    ASSERT_EQ(pixels.status, HomographyStatus::kOk);
    EXPECT_LT(HomographyDistance(pixels.H, kK * H_true * kK.inverse()), 1e-11);
    EXPECT_LT(HomographyDistance(EuclideanHomographyFromPixelHomography(pixels.H, kK), H_true),
              1e-10);
  }
}

TEST(HomographyDltTest, DegradesGracefullyWithNoise) {
  std::mt19937 rng(2);
  double previous = 0.0;
  for (double sigma_px : {0.1, 0.5, 2.0}) {
    std::vector<double> errors;
    for (int trial = 0; trial < 100; ++trial) {
      const ImagePair pair = RandomImagePair(rng, 50);
      const Matrix2Xd p1 = ToPixels(pair.x_cam), p2 = ToPixels(pair.x_cam_prime);
      const HomographyEstimate est =
          HomographyDlt(AddNoise(p1, sigma_px, rng), AddNoise(p2, sigma_px, rng));
      ASSERT_EQ(est.status, HomographyStatus::kOk);
      // Error of the estimate on the noiseless points: the noise is averaged over 50
      // points, so it stays well below the per-point noise.
      errors.push_back(RmsTransferError(est.H, p1, p2));
    }
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    EXPECT_LT(median, 0.6 * sigma_px) << "sigma " << sigma_px;
    EXPECT_GT(median, 0.05 * sigma_px) << "sigma " << sigma_px;
    EXPECT_LT(errors.back(), 3.0 * sigma_px) << "sigma " << sigma_px;
    EXPECT_GT(median, previous);
    previous = median;
  }
}

// Reference: Hartley-normalized DLT with the full 2N x 9 matrix and its SVD
// (heap-allocated, test only). The streaming QR must give the same H.
Matrix3d ReferenceDlt(const Matrix2Xd& x1, const Matrix2Xd& x2, bool normal_equations) {
  auto normalizer = [](const Matrix2Xd& x) {
    const Vector2d c = x.rowwise().mean();
    const double mean = (x.colwise() - c).colwise().norm().mean();
    const double s = std::sqrt(2.0) / mean;
    Matrix3d T;
    T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
    return T;
  };
  const Matrix3d T1 = normalizer(x1), T2 = normalizer(x2);
  const Matrix2Xd p = (T1 * x1.colwise().homogeneous()).colwise().hnormalized();
  const Matrix2Xd q = (T2 * x2.colwise().homogeneous()).colwise().hnormalized();
  Eigen::MatrixXd A(2 * x1.cols(), 9);
  for (Eigen::Index i = 0; i < x1.cols(); ++i) {
    const double x = p(0, i), y = p(1, i), u = q(0, i), v = q(1, i);
    A.row(2 * i) << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
    A.row(2 * i + 1) << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
  }
  Eigen::Matrix<double, 9, 1> h;
  if (normal_equations) {  // what OpenCV does: eigenvector of A^T A
    const Eigen::Matrix<double, 9, 9> AtA = A.transpose() * A;
    h = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>>(AtA).eigenvectors().col(0);
  } else {
    h = Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV).matrixV().col(8);
  }
  Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return T2.inverse() * Hn * T1;
}

TEST(HomographyDltTest, StreamingQrEqualsFullSvdOfTheStackedSystem) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const ImagePair pair = RandomImagePair(rng, 4 + trial * 3);
    const Matrix2Xd p1 = AddNoise(ToPixels(pair.x_cam), 1.0, rng);
    const Matrix2Xd p2 = AddNoise(ToPixels(pair.x_cam_prime), 1.0, rng);
    const HomographyEstimate est = HomographyDlt(p1, p2);
    ASSERT_EQ(est.status, HomographyStatus::kOk);
    EXPECT_LT(HomographyDistance(est.H, ReferenceDlt(p1, p2, false)), 1e-10);
  }
}

// Why the DLT does not use A^T A: its eigenvectors carry the square of A's
// condition number. Isotropic point sets are fine either way (aspect 1: both
// ~7e-16); an elongated set (corners along an edge, a mark seen at a grazing
// angle) makes A ill-conditioned even after Hartley's isotropic scaling, and the
// normal equations lose digits the SVD of A keeps (measured medians: aspect 100,
// 1.2e-14 vs 1.9e-12; aspect 1000, 1.1e-13 vs 1.7e-10).
TEST(HomographyDltTest, KeepsSvdAccuracyWhereNormalEquationsLoseDigits) {
  std::mt19937 rng(4);
  for (double aspect : {100.0, 1000.0}) {
    std::vector<double> ours, normal;
    for (int trial = 0; trial < 50; ++trial) {
      const Plane plane = RandomPlane(rng, 0.8);
      const Matrix3Xd X = PointsOnPlane(plane, 30, rng, 0.3, 0.3 / aspect);
      const Transform motion = RandomMotion(rng, 0.3, 5.0);
      const Matrix2Xd p1 = ToPixels(Project(X)), p2 = ToPixels(Project(Apply(motion, X)));
      const Matrix3d H_true = kK * MethodHomography(motion, plane) * kK.inverse();
      const HomographyEstimate est = HomographyDlt(p1, p2);
      ASSERT_EQ(est.status, HomographyStatus::kOk);
      ours.push_back(HomographyDistance(est.H, H_true));
      normal.push_back(HomographyDistance(ReferenceDlt(p1, p2, true), H_true));
    }
    std::sort(ours.begin(), ours.end());
    std::sort(normal.begin(), normal.end());
    const double ours_median = ours[ours.size() / 2];
    const double normal_median = normal[normal.size() / 2];
    std::printf("aspect %g: median |H - H_true| streaming QR %.2e, normal equations %.2e\n", aspect,
                ours_median, normal_median);
    EXPECT_LT(ours_median, 1e-12);
    EXPECT_GT(normal_median, 30 * ours_median);
  }
}

TEST(HomographyDltTest, MaskSelectsTheCorrespondences) {
  std::mt19937 rng(5);
  const ImagePair pair = RandomImagePair(rng, 30);
  Matrix2Xd x2 = pair.x_cam_prime;
  InlierMask mask = InlierMask::Constant(30, true);
  for (int i = 0; i < 30; i += 4) {
    x2.col(i) += Vector2d(0.2, -0.1);  // gross outliers, masked out
    mask(i) = false;
  }
  const Matrix3d H_true = MethodHomography(pair.cam_prime_T_cam, pair.plane_in_cam);
  const HomographyEstimate masked = HomographyDlt(pair.x_cam, x2, mask);
  ASSERT_EQ(masked.status, HomographyStatus::kOk);
  EXPECT_LT(HomographyDistance(masked.H, H_true), 1e-11);
  const HomographyEstimate unmasked = HomographyDlt(pair.x_cam, x2);
  ASSERT_EQ(unmasked.status, HomographyStatus::kOk);
  EXPECT_GT(HomographyDistance(unmasked.H, H_true), 1e-3);
  // A NaN in a masked-out point does not matter; in a used one it does.
  x2(0, 0) = std::nan("");
  EXPECT_EQ(HomographyDlt(pair.x_cam, x2, mask).status, HomographyStatus::kOk);
  mask(0) = true;
  EXPECT_EQ(HomographyDlt(pair.x_cam, x2, mask).status, HomographyStatus::kNonFiniteInput);
  mask.setConstant(false);
  mask.head(3).setConstant(true);
  EXPECT_EQ(HomographyDlt(pair.x_cam, pair.x_cam_prime, mask).status,
            HomographyStatus::kTooFewPoints);
}

void ExpectFailure(const HomographyEstimate& est, HomographyStatus status) {
  EXPECT_EQ(est.status, status) << ToString(est.status);
  EXPECT_TRUE(est.H.allFinite());
  EXPECT_TRUE(est.H.isZero());
}

TEST(HomographyDltTest, DegenerateInputGivesAStatusNeverNan) {
  std::mt19937 rng(6);
  const ImagePair pair = RandomImagePair(rng, 10);
  const Matrix2Xd& x1 = pair.x_cam;
  const Matrix2Xd& x2 = pair.x_cam_prime;
  ExpectFailure(HomographyDlt(x1.leftCols(3), x2.leftCols(3)), HomographyStatus::kTooFewPoints);
  ExpectFailure(HomographyDlt(Matrix2Xd(2, 0), Matrix2Xd(2, 0)), HomographyStatus::kTooFewPoints);
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    Matrix2Xd y = x2;
    y(1, 7) = bad;
    ExpectFailure(HomographyDlt(x1, y), HomographyStatus::kNonFiniteInput);
    ExpectFailure(HomographyDlt(y, x1), HomographyStatus::kNonFiniteInput);
  }
  // All points on a line, in one image or in both.
  Matrix2Xd line(2, 10);
  for (int i = 0; i < 10; ++i) line.col(i) = Vector2d(0.1, -0.2) + i * Vector2d(0.03, 0.01);
  ExpectFailure(HomographyDlt(line, x2), HomographyStatus::kDegenerateConfiguration);
  ExpectFailure(HomographyDlt(x1, line), HomographyStatus::kDegenerateConfiguration);
  ExpectFailure(HomographyDlt(line, line), HomographyStatus::kDegenerateConfiguration);
  // Three of four collinear, in one image and in both.
  Matrix2Xd four = x1.leftCols(4);
  four.col(2) = 0.5 * (four.col(0) + four.col(1));
  ExpectFailure(HomographyDlt(four, x2.leftCols(4)), HomographyStatus::kDegenerateConfiguration);
  ExpectFailure(HomographyDlt(four, four), HomographyStatus::kDegenerateConfiguration);
  // All points the same; two clusters.
  const Matrix2Xd same = Vector2d(0.1, 0.2).replicate(1, 8);
  ExpectFailure(HomographyDlt(same, same), HomographyStatus::kDegenerateConfiguration);
  Matrix2Xd two = same;
  two.rightCols(4).colwise() += Vector2d(0.1, 0.0);
  ExpectFailure(HomographyDlt(two, two), HomographyStatus::kDegenerateConfiguration);
  // A general four-point set is fine.
  EXPECT_EQ(HomographyDlt(x1.leftCols(4), x2.leftCols(4)).status, HomographyStatus::kOk);
}

TEST(HomographyDltTest, MatchesOpenCvFindHomography) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    const ImagePair pair = RandomImagePair(rng, 50);
    const Matrix2Xd p1 = ToPixels(pair.x_cam), p2 = ToPixels(pair.x_cam_prime);
    // findHomography converts the points to float: agreement to float precision.
    const Matrix3d cv_exact = FromCv(cv::findHomography(ToCv(p1), ToCv(p2), 0));
    EXPECT_LT(HomographyDistance(HomographyDlt(p1, p2).H, cv_exact), 1e-6);
    // With noise OpenCV adds a Levenberg-Marquardt refinement of the forward
    // error; the linear DLT should be nearly as good.
    const Matrix2Xd n1 = AddNoise(p1, 0.5, rng), n2 = AddNoise(p2, 0.5, rng);
    const Matrix3d cv_noisy = FromCv(cv::findHomography(ToCv(n1), ToCv(n2), 0));
    const HomographyEstimate ours = HomographyDlt(n1, n2);
    ASSERT_EQ(ours.status, HomographyStatus::kOk);
    EXPECT_LT(RmsTransferError(ours.H, n1, n2), 1.05 * RmsTransferError(cv_noisy, n1, n2));
    EXPECT_LT(RmsTransferError(ours.H, p1, p2), 0.5);
  }
}

// ---------------------------------------------------------------- RANSAC

struct OutlierSet {
  Matrix2Xd p1, p2, p1_clean, p2_clean;
  InlierMask truth;
  Matrix3d H_px;
};

// count correspondences in pixels, a fraction of them replaced by random
// matches at least 20 px from where H puts them.
OutlierSet MakeOutlierSet(std::mt19937& rng, int count, double outlier_fraction, double sigma_px) {
  const ImagePair pair = RandomImagePair(rng, count);
  OutlierSet set;
  set.H_px = kK * MethodHomography(pair.cam_prime_T_cam, pair.plane_in_cam) * kK.inverse();
  set.p1_clean = ToPixels(pair.x_cam);
  set.p2_clean = ToPixels(pair.x_cam_prime);
  set.p1 = AddNoise(set.p1_clean, sigma_px, rng);
  set.p2 = AddNoise(set.p2_clean, sigma_px, rng);
  set.truth = InlierMask::Constant(count, true);
  const int outliers = static_cast<int>(std::lround(outlier_fraction * count));
  for (int k = 0; k < outliers; ++k) {
    const int i = k * count / outliers;
    set.truth(i) = false;
    do {
      set.p2.col(i) = Vector2d(Uniform(rng, 0, 640), Uniform(rng, 0, 480));
    } while ((set.p2.col(i) - set.p2_clean.col(i)).norm() < 20.0);
  }
  return set;
}

TEST(HomographyRansacTest, FindsInliersAndHomographyWith30PercentOutliers) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 50; ++trial) {
    const OutlierSet set = MakeOutlierSet(rng, 50, 0.3, 0.5);
    RansacOptions options;
    options.inlier_threshold = 3.0;  // 6 sigma
    options.seed = 100 + trial;
    InlierMask mask(50);
    const RansacHomographyEstimate est = HomographyRansac(set.p1, set.p2, options, mask);
    ASSERT_EQ(est.status, HomographyStatus::kOk) << ToString(est.status);
    EXPECT_EQ(mask.count(), est.inlier_count);
    // Every outlier rejected; every true inlier kept unless its own noise takes it
    // near or past the threshold (under the true H), which 0.5 px noise rarely does.
    for (int i = 0; i < 50; ++i) {
      const double true_error = SymmetricTransferError(set.H_px, set.p1.col(i), set.p2.col(i));
      if (!set.truth(i) || true_error > 1.2 * options.inlier_threshold) {
        EXPECT_FALSE(mask(i)) << "trial " << trial << " point " << i;
      } else if (true_error < 0.8 * options.inlier_threshold) {
        EXPECT_TRUE(mask(i)) << "trial " << trial << " point " << i;
      }
    }
    EXPECT_GE(est.inlier_count, 33);
    // 0.5 px noise in both images makes the symmetric transfer error of a true
    // inlier about 1 px RMS; the estimate, averaged over 35 inliers, is far better.
    EXPECT_LT(RmsTransferError(est.H, set.p1_clean, set.p2_clean), 1.0);
    EXPECT_LT(est.inlier_rms_error, 1.5);
    EXPECT_GT(est.iterations, 0);
    EXPECT_LE(est.iterations, options.max_iterations);
    // The refit is the DLT on the inliers of the returned mask... up to one last
    // re-classification that did not change it.
    EXPECT_LT(HomographyDistance(est.H, HomographyDlt(set.p1, set.p2, mask).H), 1e-12);
  }
}

TEST(HomographyRansacTest, AdaptiveIterationCountFollowsTheInlierRatio) {
  std::mt19937 rng(9);
  RansacOptions options;
  options.inlier_threshold = 3.0;
  InlierMask mask(60);
  const OutlierSet clean = MakeOutlierSet(rng, 60, 0.0, 0.3);
  const RansacHomographyEstimate all_in = HomographyRansac(clean.p1, clean.p2, options, mask);
  ASSERT_EQ(all_in.status, HomographyStatus::kOk);
  EXPECT_LE(all_in.iterations, 3);  // w = 1 stops at once
  const OutlierSet dirty = MakeOutlierSet(rng, 60, 0.5, 0.3);
  const RansacHomographyEstimate half = HomographyRansac(dirty.p1, dirty.p2, options, mask);
  ASSERT_EQ(half.status, HomographyStatus::kOk);
  EXPECT_TRUE((mask == dirty.truth).all());
  // log(0.001) / log(1 - 0.5^4) = 107 once the best hypothesis is found.
  EXPECT_GE(half.iterations, 100);
  EXPECT_LE(half.iterations, 200);
  options.max_iterations = 10;
  EXPECT_LE(HomographyRansac(dirty.p1, dirty.p2, options, mask).iterations, 10);
}

TEST(HomographyRansacTest, IsDeterministicGivenTheSeed) {
  std::mt19937 rng(10);
  const OutlierSet set = MakeOutlierSet(rng, 50, 0.3, 1.0);
  RansacOptions options;
  options.inlier_threshold = 3.0;
  options.seed = 42;
  InlierMask a(50), b(50), c(50);
  const RansacHomographyEstimate first = HomographyRansac(set.p1, set.p2, options, a);
  const RansacHomographyEstimate second = HomographyRansac(set.p1, set.p2, options, b);
  EXPECT_EQ(first.H, second.H);  // bit for bit
  EXPECT_EQ(first.iterations, second.iterations);
  EXPECT_TRUE((a == b).all());
  options.seed = 43;
  HomographyRansac(set.p1, set.p2, options, c);
  EXPECT_TRUE((a == c).all());  // another random stream, the same answer
  // Without the refit the answer is the best minimal sample's H, which depends on
  // the stream: equal for equal seeds, different for different ones.
  options.refit_rounds = 0;
  options.seed = 42;
  const Matrix3d H42 = HomographyRansac(set.p1, set.p2, options, a).H;
  EXPECT_EQ(H42, HomographyRansac(set.p1, set.p2, options, b).H);
  options.seed = 43;
  EXPECT_NE(H42, HomographyRansac(set.p1, set.p2, options, c).H);
}

TEST(HomographyRansacTest, DegenerateInputGivesAStatus) {
  std::mt19937 rng(12);
  const OutlierSet set = MakeOutlierSet(rng, 20, 0.0, 0.0);
  RansacOptions options;
  InlierMask mask3(3), mask(20);
  EXPECT_EQ(HomographyRansac(set.p1.leftCols(3), set.p2.leftCols(3), options, mask3).status,
            HomographyStatus::kTooFewPoints);
  Matrix2Xd bad = set.p2;
  bad(0, 5) = std::nan("");
  mask.setConstant(true);
  const RansacHomographyEstimate nan = HomographyRansac(set.p1, bad, options, mask);
  EXPECT_EQ(nan.status, HomographyStatus::kNonFiniteInput);
  EXPECT_TRUE(nan.H.isZero());
  EXPECT_FALSE(mask.any());
  Matrix2Xd line(2, 20);
  for (int i = 0; i < 20; ++i) line.col(i) = Vector2d(100, 50) + i * Vector2d(7, 3);
  const RansacHomographyEstimate collinear = HomographyRansac(line, set.p2, options, mask);
  EXPECT_EQ(collinear.status, HomographyStatus::kDegenerateConfiguration);
  EXPECT_TRUE(collinear.H.allFinite());
  // Unrelated random points: no hypothesis gathers support.
  Matrix2Xd r1(2, 20), r2(2, 20);
  for (int i = 0; i < 20; ++i) {
    r1.col(i) = Vector2d(Uniform(rng, 0, 640), Uniform(rng, 0, 480));
    r2.col(i) = Vector2d(Uniform(rng, 0, 640), Uniform(rng, 0, 480));
  }
  options.inlier_threshold = 0.5;
  options.min_inliers = 8;
  const RansacHomographyEstimate random = HomographyRansac(r1, r2, options, mask);
  EXPECT_EQ(random.status, HomographyStatus::kNoConsensus);
  EXPECT_FALSE(mask.any());
  EXPECT_TRUE(random.H.isZero());
}

// OpenCV's mask comes from its best minimal-sample model (before its final
// refinement) and a one-way error, ours from the refit H and the symmetric
// error: on the same data ours finds the true inliers at least as often, and
// the two homographies are about equally close to the truth.
TEST(HomographyRansacTest, AgreesWithOpenCvRansac) {
  std::mt19937 rng(13);
  int ours_wrong = 0, cv_wrong = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const OutlierSet set = MakeOutlierSet(rng, 50, 0.3, 0.5);
    RansacOptions options;
    options.inlier_threshold = 3.0;
    InlierMask mask(50);
    const RansacHomographyEstimate ours = HomographyRansac(set.p1, set.p2, options, mask);
    ASSERT_EQ(ours.status, HomographyStatus::kOk);
    cv::Mat cv_mask;
    cv::setRNGSeed(trial);
    const Matrix3d cv_H =
        FromCv(cv::findHomography(ToCv(set.p1), ToCv(set.p2), cv::RANSAC, 3.0, cv_mask));
    for (int i = 0; i < 50; ++i) {
      const bool cv_inlier = cv_mask.at<uchar>(i) != 0;
      ours_wrong += mask(i) != set.truth(i) ? 1 : 0;
      cv_wrong += cv_inlier != set.truth(i) ? 1 : 0;
    }
    EXPECT_LT(RmsTransferError(ours.H, set.p1_clean, set.p2_clean),
              1.5 * RmsTransferError(cv_H, set.p1_clean, set.p2_clean) + 0.05);
  }
  std::printf("misclassified points in 20 x 50: ours %d, OpenCV %d\n", ours_wrong, cv_wrong);
  EXPECT_LE(ours_wrong, cv_wrong);
  EXPECT_LE(ours_wrong, 5);
}

// ---------------------------------------------------------------- step 1

TEST(PlaneFromKnownMotionTest, RecoversKnownPlaneFromNoiselessImages) {
  std::mt19937 rng(20);
  for (int trial = 0; trial < 200; ++trial) {
    const ImagePair pair = RandomImagePair(rng, 20);
    const HomographyEstimate H = HomographyDlt(pair.x_cam, pair.x_cam_prime);
    ASSERT_EQ(H.status, HomographyStatus::kOk);
    const PlaneFromMotionEstimate est = PlaneFromKnownMotion(H.H, pair.cam_prime_T_cam);
    ASSERT_EQ(est.status, HomographyStatus::kOk) << ToString(est.status);
    const Plane truth_prime = TransformPlane(pair.cam_prime_T_cam, pair.plane_in_cam);
    EXPECT_LT((est.plane_in_cam.normal - pair.plane_in_cam.normal).norm(), 1e-8);
    EXPECT_NEAR(est.plane_in_cam.distance_cm, pair.plane_in_cam.distance_cm, 1e-7);
    EXPECT_LT((est.plane_in_cam_prime.normal - truth_prime.normal).norm(), 1e-8);
    EXPECT_NEAR(est.plane_in_cam_prime.distance_cm, truth_prime.distance_cm, 1e-7);
    EXPECT_LT(est.residual_rms, 1e-10);
    // lambda H = R - t n^T / d, with lambda carrying H's scale and sign.
    EXPECT_LT((est.lambda * H.H - MethodHomography(pair.cam_prime_T_cam, pair.plane_in_cam)).norm(),
              1e-8);
    EXPECT_NEAR(est.baseline_ratio,
                pair.cam_prime_T_cam.translation().norm() / pair.plane_in_cam.distance_cm, 1e-9);
    // Scale and sign of the given H do not matter.
    const PlaneFromMotionEstimate scaled = PlaneFromKnownMotion(-3.0 * H.H, pair.cam_prime_T_cam);
    ASSERT_EQ(scaled.status, HomographyStatus::kOk);
    EXPECT_LT((scaled.plane_in_cam.normal - est.plane_in_cam.normal).norm(), 1e-12);
    EXPECT_NEAR(scaled.lambda, -est.lambda / 3.0, 1e-9);
  }
}

TEST(PlaneFromKnownMotionTest, DegradesGracefullyWithNoise) {
  std::mt19937 rng(21);
  std::vector<double> angle_errors, distance_errors;
  for (int trial = 0; trial < 200; ++trial) {
    // A motion like docs/method.md's look-and-move: about 10 cm at 30 cm.
    const ImagePair pair = RandomImagePair(rng, 50, 0.2, 10.0);
    const double sigma_px = 0.5;
    const Matrix2Xd p1 = AddNoise(ToPixels(pair.x_cam), sigma_px, rng);
    const Matrix2Xd p2 = AddNoise(ToPixels(pair.x_cam_prime), sigma_px, rng);
    const HomographyEstimate H = HomographyDlt(p1, p2);
    ASSERT_EQ(H.status, HomographyStatus::kOk);
    const PlaneFromMotionEstimate est =
        PlaneFromKnownMotion(EuclideanHomographyFromPixelHomography(H.H, kK), pair.cam_prime_T_cam);
    ASSERT_EQ(est.status, HomographyStatus::kOk);
    const Plane truth_prime = TransformPlane(pair.cam_prime_T_cam, pair.plane_in_cam);
    angle_errors.push_back(
        std::acos(std::clamp(est.plane_in_cam_prime.normal.dot(truth_prime.normal), -1.0, 1.0)));
    distance_errors.push_back(
        std::abs(est.plane_in_cam_prime.distance_cm - truth_prime.distance_cm) /
        truth_prime.distance_cm);
  }
  std::sort(angle_errors.begin(), angle_errors.end());
  std::sort(distance_errors.begin(), distance_errors.end());
  std::printf("step 1, 0.5 px noise: median normal error %.3f deg, distance error %.2f %%\n",
              angle_errors[100] * 180 / M_PI, 100 * distance_errors[100]);
  EXPECT_LT(angle_errors[100], 3.0 * M_PI / 180);
  EXPECT_LT(distance_errors[100], 0.05);
  EXPECT_GT(angle_errors[100], 0.0);  // noise does reach the answer
}

TEST(PlaneFromKnownMotionTest, UnobservableAndInvalidInputGiveAStatus) {
  std::mt19937 rng(22);
  const ImagePair pair = RandomImagePair(rng, 20);
  const Matrix3d H = MethodHomography(pair.cam_prime_T_cam, pair.plane_in_cam);
  Transform pure_rotation = pair.cam_prime_T_cam;
  pure_rotation.translation().setZero();
  auto expect = [](const PlaneFromMotionEstimate& est, HomographyStatus status) {
    EXPECT_EQ(est.status, status) << ToString(est.status);
    EXPECT_TRUE(est.plane_in_cam.normal.allFinite());
    EXPECT_TRUE(std::isfinite(est.plane_in_cam.distance_cm));
    EXPECT_TRUE(std::isfinite(est.lambda));
  };
  expect(PlaneFromKnownMotion(pure_rotation.linear(), pure_rotation),
         HomographyStatus::kUnobservablePlane);
  // A translation but H = R: the plane at infinity (no parallax).
  expect(PlaneFromKnownMotion(pair.cam_prime_T_cam.linear(), pair.cam_prime_T_cam),
         HomographyStatus::kUnobservablePlane);
  expect(PlaneFromKnownMotion(Matrix3d::Zero(), pair.cam_prime_T_cam),
         HomographyStatus::kInvalidHomography);
  Matrix3d singular = H;
  singular.col(2) = singular.col(0) + singular.col(1);
  expect(PlaneFromKnownMotion(singular, pair.cam_prime_T_cam),
         HomographyStatus::kInvalidHomography);
  Matrix3d nan = H;
  nan(1, 1) = std::nan("");
  expect(PlaneFromKnownMotion(nan, pair.cam_prime_T_cam), HomographyStatus::kNonFiniteInput);
  Transform bad_motion = pair.cam_prime_T_cam;
  bad_motion.translation().x() = INFINITY;
  expect(PlaneFromKnownMotion(H, bad_motion), HomographyStatus::kNonFiniteInput);
  // H of a plane that {c'} would see from behind, with the motion given.
  Plane behind = pair.plane_in_cam;
  const Transform& T = pair.cam_prime_T_cam;
  behind.distance_cm = 0.5 * (T.linear() * behind.normal).dot(T.translation());
  if (behind.distance_cm > 0) {
    expect(PlaneFromKnownMotion(MethodHomography(T, behind), T),
           HomographyStatus::kInvalidHomography);
  }
  EXPECT_EQ(PlaneFromKnownMotion(H, pair.cam_prime_T_cam).status, HomographyStatus::kOk);
}

// ---------------------------------------------------------------- step 2

// One view of a mark of known size: points of its plane (cm, z = 0) and their
// normalized images from cam_T_mark poses 15-60 cm away, tilted up to ~50 deg.
TEST(PlaneFromMetricHomographyTest, RecoversThePlaneOfOneViewAtKnownSize) {
  std::mt19937 rng(30);
  for (int trial = 0; trial < 200; ++trial) {
    const Transform cam_T_mark = TransformFromRpyP(
        {Uniform(rng, -0.6, 0.6), Uniform(rng, -0.6, 0.6), Uniform(rng, -M_PI, M_PI)},
        {Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, 15, 60)});
    Matrix2Xd on_mark(2, 12);
    for (int i = 0; i < 12; ++i)
      on_mark.col(i) = Vector2d(Uniform(rng, -2, 2), Uniform(rng, -2, 2));
    Matrix3Xd X(3, 12);
    for (int i = 0; i < 12; ++i)
      X.col(i) = cam_T_mark * Vector3d(on_mark(0, i), on_mark(1, i), 0.0);
    const HomographyEstimate H = HomographyDlt(on_mark, Project(X));
    ASSERT_EQ(H.status, HomographyStatus::kOk);
    // The truth: through the mark's origin, normal +-z_mark toward the camera.
    Vector3d n = cam_T_mark.linear().col(2);
    if (n.dot(cam_T_mark.translation()) > 0) n = -n;
    const double d = -n.dot(cam_T_mark.translation());
    for (const double scale : {1.0, -3.0}) {  // H's scale and sign do not matter
      const PlaneFromViewEstimate est = PlaneFromMetricHomography(scale * H.H);
      ASSERT_EQ(est.status, HomographyStatus::kOk);
      EXPECT_LT((est.plane_in_cam.normal - n).norm(), 1e-8);
      EXPECT_NEAR(est.plane_in_cam.distance_cm, d, 1e-7);
      EXPECT_LT(est.column_norm_mismatch, 1e-9);
    }
  }
  // With pixel noise (0.1 px at f ~ 800 px: 0.3 px averaged over a snapshot's
  // 8 frames) on 24 points of a 5 cm mark at 25 cm: the distance within 2 %,
  // the normal within 3 deg.
  const Transform cam_T_mark = TransformFromRpyP({0.3, -0.2, 0.4}, {1.0, -2.0, 25.0});
  Matrix2Xd on_mark(2, 24);
  for (int i = 0; i < 24; ++i)
    on_mark.col(i) = Vector2d(Uniform(rng, -2.5, 2.5), Uniform(rng, -2.5, 2.5));
  Matrix3Xd X(3, 24);
  for (int i = 0; i < 24; ++i) X.col(i) = cam_T_mark * Vector3d(on_mark(0, i), on_mark(1, i), 0.0);
  const HomographyEstimate H = HomographyDlt(on_mark, AddNoise(Project(X), 0.1 / 800.0, rng));
  ASSERT_EQ(H.status, HomographyStatus::kOk);
  const PlaneFromViewEstimate est = PlaneFromMetricHomography(H.H);
  ASSERT_EQ(est.status, HomographyStatus::kOk);
  Vector3d n = -cam_T_mark.linear().col(2);
  if (n.dot(cam_T_mark.translation()) > 0) n = -n;
  EXPECT_NEAR(est.plane_in_cam.distance_cm, -n.dot(cam_T_mark.translation()),
              0.02 * cam_T_mark.translation().z());
  EXPECT_LT(std::acos(std::min(1.0, est.plane_in_cam.normal.dot(n))), 3.0 * M_PI / 180.0);
}

TEST(PlaneFromMetricHomographyTest, BadInputGivesAStatusNeverNan) {
  Matrix3d nan = Matrix3d::Identity();
  nan(0, 1) = std::nan("");
  EXPECT_EQ(PlaneFromMetricHomography(nan).status, HomographyStatus::kNonFiniteInput);
  EXPECT_EQ(PlaneFromMetricHomography(Matrix3d::Zero()).status,
            HomographyStatus::kInvalidHomography);
  Matrix3d rank2 = Matrix3d::Identity();
  rank2(2, 2) = 0.0;  // the mark's origin at infinity
  EXPECT_EQ(PlaneFromMetricHomography(rank2).status, HomographyStatus::kInvalidHomography);
  // [r1 r2 t] with t_z <= 0 whatever the sign: the mark in the camera's plane.
  Matrix3d edge = Matrix3d::Identity();
  edge(2, 2) = 0.0;
  edge(2, 0) = 1.0;
  edge(0, 2) = 5.0;
  const PlaneFromViewEstimate e = PlaneFromMetricHomography(edge);
  EXPECT_NE(e.status, HomographyStatus::kOk);
  EXPECT_TRUE(e.plane_in_cam.normal.allFinite());
  EXPECT_TRUE(std::isfinite(e.plane_in_cam.distance_cm));
}

TEST(RotationTakingNormalToZTest, FollowsMethodsDefinitionAndHandlesTheAxis) {
  std::mt19937 rng(30);
  for (int trial = 0; trial < 1000; ++trial) {
    const Vector3d n =
        Vector3d(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -1, 1)).normalized();
    const Matrix3d R = RotationTakingNormalToZ(n);
    EXPECT_LT((R * n - Vector3d::UnitZ()).norm(), 1e-14);
    // docs/method.md: about k1 = (n x e3)/|n x e3| by acos(n^T e3).
    const Vector3d k1 = n.cross(Vector3d::UnitZ()).normalized();
    const Matrix3d expected = Eigen::AngleAxisd(std::acos(n.z()), k1).toRotationMatrix();
    EXPECT_LT((R - expected).norm(), 1e-12);
  }
  // On and near the optical axis, both ways: the camera facing the mark squarely
  // is n' = -e3, where k1 is undefined.
  for (double z : {1.0, -1.0}) {
    for (double eps : {0.0, 1e-300, 1e-17, 1e-12, 1e-8, 1e-4}) {
      const Vector3d n = Vector3d(eps, -0.5 * eps, z).normalized();
      const Matrix3d R = RotationTakingNormalToZ(n);
      EXPECT_TRUE(R.allFinite());
      EXPECT_LT((R * n - Vector3d::UnitZ()).norm(), 1e-15) << z << " " << eps;
      EXPECT_LT((R.transpose() * R - Matrix3d::Identity()).norm(), 1e-15);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
    }
  }
  // An unnormalized normal is normalized.
  EXPECT_LT((RotationTakingNormalToZ(Vector3d(0, 3, 4)) * Vector3d(0, 0.6, 0.8) - Vector3d::UnitZ())
                .norm(),
            1e-15);
}

// {c'} and the desired {c*} looking at the plane (n', d') given in {c'}.
struct DesiredPair {
  Plane plane_in_cam_prime;
  Transform cam_star_T_cam_prime;
  Matrix2Xd x_cam_prime, x_cam_star;
};

DesiredPair RandomDesiredPair(std::mt19937& rng, int count, const Plane* plane = nullptr) {
  for (;;) {
    DesiredPair pair;
    pair.plane_in_cam_prime = plane ? *plane : RandomPlane(rng);
    const Matrix3Xd X = PointsOnPlane(pair.plane_in_cam_prime, count, rng);
    pair.cam_star_T_cam_prime = RandomMotion(rng, 0.35, 12.0);
    const Matrix3Xd X_star = Apply(pair.cam_star_T_cam_prime, X);
    if (!AllInFront(X_star)) continue;
    pair.x_cam_prime = Project(X);
    pair.x_cam_star = Project(X_star);
    return pair;
  }
}

TEST(PoseFromHomographyAndPlaneTest, RecoversKnownPoseFromNoiselessImages) {
  std::mt19937 rng(31);
  std::vector<Plane> planes;
  for (int i = 0; i < 200; ++i) planes.push_back(RandomPlane(rng));
  Plane square_on;  // camera facing the mark squarely: n' = -e3, k1 undefined
  square_on.normal = -Vector3d::UnitZ();
  square_on.distance_cm = 31.0;
  planes.push_back(square_on);
  square_on.normal = Vector3d(1e-13, 0, -1).normalized();
  planes.push_back(square_on);
  for (const Plane& plane : planes) {
    const DesiredPair pair = RandomDesiredPair(rng, 20, &plane);
    const HomographyEstimate H = HomographyDlt(pair.x_cam_prime, pair.x_cam_star);
    ASSERT_EQ(H.status, HomographyStatus::kOk);
    const PoseFromHomographyEstimate est = PoseFromHomographyAndPlane(H.H, plane);
    ASSERT_EQ(est.status, HomographyStatus::kOk) << ToString(est.status);
    const Transform& truth = pair.cam_star_T_cam_prime;
    EXPECT_LT(RotationAngleBetween(est.cam_star_T_cam_prime.linear(), truth.linear()), 1e-9);
    EXPECT_LT((est.cam_star_T_cam_prime.translation() - truth.translation()).norm(), 1e-8);
    EXPECT_GT(est.alpha, 0);
    EXPECT_LT(est.row_norm_mismatch, 1e-10);
    // alpha H = R - t n'^T / d' with the det(H) > 0 sign.
    EXPECT_LT((est.alpha * Canon(H.H) - MethodHomography(truth, plane)).norm(), 1e-9);
    // Sign and scale of the given H do not matter (docs/method.md flips to det(H) > 0).
    const PoseFromHomographyEstimate flipped = PoseFromHomographyAndPlane(-5.0 * H.H, plane);
    ASSERT_EQ(flipped.status, HomographyStatus::kOk);
    EXPECT_TRUE(flipped.cam_star_T_cam_prime.isApprox(est.cam_star_T_cam_prime, 1e-12));
  }
}

TEST(PoseFromHomographyAndPlaneTest, DegradesGracefullyWithNoise) {
  std::mt19937 rng(32);
  std::vector<double> rotation_errors, translation_errors;
  for (int trial = 0; trial < 200; ++trial) {
    const DesiredPair pair = RandomDesiredPair(rng, 50);
    const Matrix2Xd p1 = AddNoise(ToPixels(pair.x_cam_prime), 0.5, rng);
    const Matrix2Xd p2 = AddNoise(ToPixels(pair.x_cam_star), 0.5, rng);
    const HomographyEstimate H = HomographyDlt(p1, p2);
    ASSERT_EQ(H.status, HomographyStatus::kOk);
    const PoseFromHomographyEstimate est = PoseFromHomographyAndPlane(
        EuclideanHomographyFromPixelHomography(H.H, kK), pair.plane_in_cam_prime);
    ASSERT_EQ(est.status, HomographyStatus::kOk);
    rotation_errors.push_back(RotationAngleBetween(est.cam_star_T_cam_prime.linear(),
                                                   pair.cam_star_T_cam_prime.linear()));
    translation_errors.push_back(
        (est.cam_star_T_cam_prime.translation() - pair.cam_star_T_cam_prime.translation()).norm());
  }
  std::sort(rotation_errors.begin(), rotation_errors.end());
  std::sort(translation_errors.begin(), translation_errors.end());
  std::printf(
      "step 2, 0.5 px noise, exact plane: median rotation error %.3f deg, "
      "translation error %.3f cm\n",
      rotation_errors[100] * 180 / M_PI, translation_errors[100]);
  EXPECT_LT(rotation_errors[100], 0.5 * M_PI / 180);
  EXPECT_LT(translation_errors[100], 0.5);
  EXPECT_GT(translation_errors[100], 0.0);
}

TEST(PoseFromHomographyAndPlaneTest, OneOfOpenCvsDecompositionsEqualsOurs) {
  std::mt19937 rng(33);
  for (int trial = 0; trial < 50; ++trial) {
    const DesiredPair pair = RandomDesiredPair(rng, 20);
    const HomographyEstimate H = HomographyDlt(pair.x_cam_prime, pair.x_cam_star);
    ASSERT_EQ(H.status, HomographyStatus::kOk);
    const PoseFromHomographyEstimate ours =
        PoseFromHomographyAndPlane(H.H, pair.plane_in_cam_prime);
    ASSERT_EQ(ours.status, HomographyStatus::kOk);
    cv::Mat cv_H, cv_K;
    cv::eigen2cv(H.H, cv_H);
    cv::eigen2cv(Matrix3d::Identity().eval(), cv_K);
    std::vector<cv::Mat> rotations, translations, normals;
    const int solutions = cv::decomposeHomographyMat(cv_H, cv_K, rotations, translations, normals);
    ASSERT_GE(solutions, 1);
    // OpenCV writes H = R + t n^T / d for the plane n^T X = d: its normal is ours
    // negated, its t is ours divided by d'.
    const Vector3d t_over_d =
        ours.cam_star_T_cam_prime.translation() / pair.plane_in_cam_prime.distance_cm;
    int matches = 0;
    for (int i = 0; i < solutions; ++i) {
      Matrix3d R;
      Vector3d t, n;
      cv::cv2eigen(rotations[i], R);
      cv::cv2eigen(translations[i], t);
      cv::cv2eigen(normals[i], n);
      if (RotationAngleBetween(R, ours.cam_star_T_cam_prime.linear()) < 1e-6 &&
          (t - t_over_d).norm() < 1e-6 && (n + pair.plane_in_cam_prime.normal).norm() < 1e-6) {
        ++matches;
      }
    }
    EXPECT_GE(matches, 1) << "trial " << trial;
  }
}

TEST(PoseFromHomographyAndPlaneTest, InvalidInputGivesAStatus) {
  std::mt19937 rng(34);
  const DesiredPair pair = RandomDesiredPair(rng, 10);
  const Matrix3d H = MethodHomography(pair.cam_star_T_cam_prime, pair.plane_in_cam_prime);
  auto expect = [](const PoseFromHomographyEstimate& est, HomographyStatus status) {
    EXPECT_EQ(est.status, status) << ToString(est.status);
    EXPECT_TRUE(est.cam_star_T_cam_prime.matrix().allFinite());
  };
  Plane plane = pair.plane_in_cam_prime;
  plane.normal.setZero();
  expect(PoseFromHomographyAndPlane(H, plane), HomographyStatus::kInvalidPlane);
  plane = pair.plane_in_cam_prime;
  plane.distance_cm = 0;
  expect(PoseFromHomographyAndPlane(H, plane), HomographyStatus::kInvalidPlane);
  plane.distance_cm = -10;
  expect(PoseFromHomographyAndPlane(H, plane), HomographyStatus::kInvalidPlane);
  plane.distance_cm = std::nan("");
  expect(PoseFromHomographyAndPlane(H, plane), HomographyStatus::kNonFiniteInput);
  Matrix3d bad = H;
  bad(2, 0) = INFINITY;
  expect(PoseFromHomographyAndPlane(bad, pair.plane_in_cam_prime),
         HomographyStatus::kNonFiniteInput);
  expect(PoseFromHomographyAndPlane(Matrix3d::Zero(), pair.plane_in_cam_prime),
         HomographyStatus::kInvalidHomography);
  bad = H;
  bad.row(2) = bad.row(0);
  expect(PoseFromHomographyAndPlane(bad, pair.plane_in_cam_prime),
         HomographyStatus::kInvalidHomography);
}

// ---------------------------------------------------------------- pose chain

TEST(PoseChainTest, HelpersMatchTheCameraPosesTheyStandFor) {
  std::mt19937 rng(40);
  for (int trial = 0; trial < 100; ++trial) {
    const Transform base_T_ee = RandomMotion(rng, M_PI, 80);
    const Transform base_T_ee_prime = RandomMotion(rng, M_PI, 80);
    const Transform ee_T_cam = RandomMotion(rng, M_PI, 10);
    const Transform cam_prime_T_cam =
        CamPrimeTCamFromArmMotion(base_T_ee, base_T_ee_prime, ee_T_cam);
    // c'T_c = (0T_c')^-1 0T_c with the camera rigidly on the end-effector.
    const Transform expected = (base_T_ee_prime * ee_T_cam).inverse() * (base_T_ee * ee_T_cam);
    EXPECT_TRUE(cam_prime_T_cam.isApprox(expected, 1e-12));
    // 0T_E* puts the camera at 0T_c* = 0T_c' (c*T_c')^-1.
    const Transform cam_star_T_cam_prime = RandomMotion(rng, 0.5, 20);
    const Transform base_T_ee_star =
        BaseTEeStarFromCameraPose(base_T_ee_prime, ee_T_cam, cam_star_T_cam_prime);
    EXPECT_TRUE((base_T_ee_star * ee_T_cam)
                    .isApprox(base_T_ee_prime * ee_T_cam * cam_star_T_cam_prime.inverse(), 1e-12));
    // Not moving the arm gives no camera motion.
    EXPECT_TRUE(CamPrimeTCamFromArmMotion(base_T_ee, base_T_ee, ee_T_cam)
                    .isApprox(Transform::Identity(), 1e-12));
  }
}

// The whole of docs/method.md §4.2: the mark in the base frame, the arm stops at {E},
// moves by a known amount to {E'}, then steps 1 and 2 and the chain give 0T_E*.
struct GraspScene {
  Transform base_T_ee, base_T_ee_prime, base_T_ee_star, ee_T_cam;
  Matrix2Xd px_cam, px_cam_prime, px_cam_star;  // pixels
};

GraspScene RandomGraspScene(std::mt19937& rng, int count) {
  for (;;) {
    GraspScene scene;
    scene.ee_T_cam = Transform::Identity();
    scene.ee_T_cam.linear() = RotationFromRpy(Uniform(rng, -0.1, 0.1), Uniform(rng, -0.1, 0.1),
                                              Uniform(rng, -M_PI, M_PI));
    scene.ee_T_cam.translation() = Vector3d(Uniform(rng, -5, 5), Uniform(rng, -5, 5), 4);
    // The mark: a plane in the base frame, points on it.
    const Transform base_T_cam = RandomMotion(rng, M_PI, 60);
    const Plane plane_in_cam = RandomPlane(rng, 0.6);
    const Matrix3Xd X_cam = PointsOnPlane(plane_in_cam, count, rng, 0.2);
    const Matrix3Xd X_base = Apply(base_T_cam, X_cam);
    scene.base_T_ee = base_T_cam * scene.ee_T_cam.inverse();
    // The known arm movement (docs/method.md: q_i -> q_c), expressed at the camera.
    const Transform cam_T_cam_prime = RandomMotion(rng, 0.2, 8);
    scene.base_T_ee_prime = base_T_cam * cam_T_cam_prime * scene.ee_T_cam.inverse();
    // The desired pose: the camera 15-25 cm in front of the mark, looking at it.
    const Transform cam_T_cam_star = RandomMotion(rng, 0.3, 8);
    scene.base_T_ee_star = base_T_cam * cam_T_cam_star * scene.ee_T_cam.inverse();
    const Matrix3Xd X_prime = Apply(cam_T_cam_prime.inverse(), X_cam);
    const Matrix3Xd X_star = Apply(cam_T_cam_star.inverse(), X_cam);
    if (!AllInFront(X_prime) || !AllInFront(X_star)) continue;
    (void)X_base;
    scene.px_cam = ToPixels(Project(X_cam));
    scene.px_cam_prime = ToPixels(Project(X_prime));
    scene.px_cam_star = ToPixels(Project(X_star));
    return scene;
  }
}

// Runs the method from pixels; returns false on any failed status.
bool RunMethod(const GraspScene& scene, const Matrix2Xd& px_cam, const Matrix2Xd& px_cam_prime,
               const Matrix2Xd& px_cam_star, Transform* base_T_ee_star) {
  RansacOptions options;
  options.inlier_threshold = 3.0;
  InlierMask mask(px_cam.cols());
  const RansacHomographyEstimate H1 = HomographyRansac(px_cam, px_cam_prime, options, mask);
  if (H1.status != HomographyStatus::kOk) return false;
  const Transform cam_prime_T_cam =
      CamPrimeTCamFromArmMotion(scene.base_T_ee, scene.base_T_ee_prime, scene.ee_T_cam);
  const PlaneFromMotionEstimate plane =
      PlaneFromKnownMotion(EuclideanHomographyFromPixelHomography(H1.H, kK), cam_prime_T_cam);
  if (plane.status != HomographyStatus::kOk) return false;
  const RansacHomographyEstimate H2 = HomographyRansac(px_cam_prime, px_cam_star, options, mask);
  if (H2.status != HomographyStatus::kOk) return false;
  const PoseFromHomographyEstimate pose = PoseFromHomographyAndPlane(
      EuclideanHomographyFromPixelHomography(H2.H, kK), plane.plane_in_cam_prime);
  if (pose.status != HomographyStatus::kOk) return false;
  *base_T_ee_star =
      BaseTEeStarFromCameraPose(scene.base_T_ee_prime, scene.ee_T_cam, pose.cam_star_T_cam_prime);
  return true;
}

TEST(PoseChainTest, WholeMethodRecoversKnownDesiredEndEffectorPose) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 100; ++trial) {
    const GraspScene scene = RandomGraspScene(rng, 40);
    Transform base_T_ee_star;
    ASSERT_TRUE(
        RunMethod(scene, scene.px_cam, scene.px_cam_prime, scene.px_cam_star, &base_T_ee_star));
    EXPECT_LT(RotationAngleBetween(base_T_ee_star.linear(), scene.base_T_ee_star.linear()), 1e-8);
    EXPECT_LT((base_T_ee_star.translation() - scene.base_T_ee_star.translation()).norm(), 1e-6);
  }
}

TEST(PoseChainTest, WholeMethodWithNoiseAndOutliersStaysClose) {
  std::mt19937 rng(42);
  std::vector<double> rotation_errors, translation_errors;
  for (int trial = 0; trial < 100; ++trial) {
    const GraspScene scene = RandomGraspScene(rng, 60);
    Matrix2Xd a = AddNoise(scene.px_cam, 0.3, rng);
    Matrix2Xd b = AddNoise(scene.px_cam_prime, 0.3, rng);
    Matrix2Xd c = AddNoise(scene.px_cam_star, 0.3, rng);
    for (int i = 0; i < 60; i += 5) {  // 20% mismatched corners in each image
      b.col(i) += Vector2d(35, -25);
      c.col((i + 2) % 60) += Vector2d(-30, 40);
    }
    Transform base_T_ee_star;
    ASSERT_TRUE(RunMethod(scene, a, b, c, &base_T_ee_star));
    rotation_errors.push_back(
        RotationAngleBetween(base_T_ee_star.linear(), scene.base_T_ee_star.linear()));
    translation_errors.push_back(
        (base_T_ee_star.translation() - scene.base_T_ee_star.translation()).norm());
  }
  std::sort(rotation_errors.begin(), rotation_errors.end());
  std::sort(translation_errors.begin(), translation_errors.end());
  std::printf(
      "whole chain, 0.3 px noise + 20%% outliers: median 0T_E* error %.3f deg, "
      "%.3f cm; 90th percentile %.3f deg, %.3f cm\n",
      rotation_errors[50] * 180 / M_PI, translation_errors[50], rotation_errors[90] * 180 / M_PI,
      translation_errors[90]);
  EXPECT_LT(rotation_errors[50], 1.0 * M_PI / 180);
  EXPECT_LT(translation_errors[50], 1.0);
}

// ---------------------------------------------------------------- allocation

#if defined(VSGRASP_CAN_COUNT_ALLOCATIONS)
TEST(HomographyAllocationTest, PerCycleFunctionsDoNotTouchTheHeap) {
  std::mt19937 rng(50);
  const OutlierSet set = MakeOutlierSet(rng, 200, 0.3, 0.5);
  InlierMask mask(200);
  RansacOptions options;
  options.inlier_threshold = 3.0;
  const DesiredPair pair = RandomDesiredPair(rng, 10);
  const Matrix3d H = MethodHomography(pair.cam_star_T_cam_prime, pair.plane_in_cam_prime);
  const Transform motion = RandomMotion(rng, 0.2, 8);

  // The counter works: a heap-allocated Eigen matrix is seen.
  g_allocations = 0;
  g_count_allocations = true;
  {
    Eigen::MatrixXd heap(50, 50);
    heap.setZero();
  }
  g_count_allocations = false;
  ASSERT_GT(g_allocations, 0);

  g_allocations = 0;
  g_count_allocations = true;
  const HomographyEstimate dlt = HomographyDlt(set.p1, set.p2);
  const RansacHomographyEstimate ransac = HomographyRansac(set.p1, set.p2, options, mask);
  const HomographyEstimate refit = HomographyDlt(set.p1, set.p2, mask);
  const PlaneFromMotionEstimate plane = PlaneFromKnownMotion(H, motion);
  const PoseFromHomographyEstimate pose = PoseFromHomographyAndPlane(H, pair.plane_in_cam_prime);
  const Transform chain = BaseTEeStarFromCameraPose(
      motion, motion, CamPrimeTCamFromArmMotion(motion, motion.inverse(), motion));
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0);
  EXPECT_EQ(dlt.status, HomographyStatus::kOk);
  EXPECT_EQ(ransac.status, HomographyStatus::kOk);
  EXPECT_EQ(refit.status, HomographyStatus::kOk);
  EXPECT_EQ(pose.status, HomographyStatus::kOk);
  EXPECT_TRUE(chain.matrix().allFinite());
  (void)plane;
}
#endif

}  // namespace
}  // namespace vsgrasp
