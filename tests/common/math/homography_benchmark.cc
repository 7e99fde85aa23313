// Timing of the homography math of docs/method.md §4.2 against OpenCV on the same points.
// Run: homography_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// The scene: 50 corners of a mark 30 cm away, docs/method.md §5's K, pixels with 0.5 px
// noise; the RANSAC cases replace 30% of the matches by random points.

#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "common/math/homography.h"
#include "common/math/rotation.h"

namespace vsgrasp {
namespace {

const Eigen::Matrix3d kK =
    (Eigen::Matrix3d() << 816.09924, 0, 391.05409, 0, 800.56461, 221.07601, 0, 0, 1).finished();

struct Data {
  Eigen::Matrix2Xd p1, p2;          // pixels, inliers only
  Eigen::Matrix2Xd p1_out, p2_out;  // pixels, 30% outliers
  std::vector<cv::Point2d> cv1, cv2, cv1_out, cv2_out;
  Eigen::Matrix3d H_euclidean;  // c'H_c between normalized coordinates
  Transform cam_prime_T_cam;
  Plane plane_in_cam_prime;
};

const Data& GetData() {
  static const Data data = [] {
    Data d;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.25, 0.25);
    std::normal_distribution<double> noise(0.0, 0.5);
    Plane plane;
    plane.normal = -(RotX(0.3) * RotY(-0.2) * Eigen::Vector3d::UnitZ());
    plane.distance_cm = 30;
    d.cam_prime_T_cam =
        TransformFromRpyP(Eigen::Vector3d(0.05, -0.1, 0.2), Eigen::Vector3d(6, -3, 2));
    const int n = 50;
    d.p1.resize(2, n);
    d.p2.resize(2, n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d ray(u(rng), u(rng), 1);
      const Eigen::Vector3d X = -plane.distance_cm / plane.normal.dot(ray) * ray;
      const Eigen::Vector3d X2 = d.cam_prime_T_cam * X;
      d.p1.col(i) = (kK * ray).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
      d.p2.col(i) = (kK * X2).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
    }
    d.p1_out = d.p1;
    d.p2_out = d.p2;
    std::uniform_real_distribution<double> ux(0, 640), uy(0, 480);
    for (int i = 0; i < n; i += 10) {
      for (int k = 0; k < 3; ++k) d.p2_out.col(i + k) = Eigen::Vector2d(ux(rng), uy(rng));
    }
    for (int i = 0; i < n; ++i) {
      d.cv1.emplace_back(d.p1(0, i), d.p1(1, i));
      d.cv2.emplace_back(d.p2(0, i), d.p2(1, i));
      d.cv1_out.emplace_back(d.p1_out(0, i), d.p1_out(1, i));
      d.cv2_out.emplace_back(d.p2_out(0, i), d.p2_out(1, i));
    }
    d.H_euclidean = EuclideanHomographyFromPixelHomography(HomographyDlt(d.p1, d.p2).H, kK);
    d.plane_in_cam_prime =
        PlaneFromKnownMotion(d.H_euclidean, d.cam_prime_T_cam).plane_in_cam_prime;
    return d;
  }();
  return data;
}

void BM_HomographyDlt50(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state) {
    HomographyEstimate est = HomographyDlt(d.p1, d.p2);
    benchmark::DoNotOptimize(est);
  }
}
BENCHMARK(BM_HomographyDlt50);

void BM_OpenCvFindHomographyPlain50(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state) {
    cv::Mat H = cv::findHomography(d.cv1, d.cv2, 0);
    benchmark::DoNotOptimize(H.data);
  }
}
BENCHMARK(BM_OpenCvFindHomographyPlain50);

void BM_HomographyRansac50Outliers30(benchmark::State& state) {
  const Data& d = GetData();
  RansacOptions options;
  options.inlier_threshold = 3.0;
  InlierMask mask(d.p1_out.cols());
  int inliers = 0;
  for (auto _ : state) {
    RansacHomographyEstimate est = HomographyRansac(d.p1_out, d.p2_out, options, mask);
    benchmark::DoNotOptimize(est);
    inliers = est.inlier_count;
  }
  state.counters["inliers"] = inliers;
}
BENCHMARK(BM_HomographyRansac50Outliers30);

void BM_OpenCvFindHomographyRansac50Outliers30(benchmark::State& state) {
  const Data& d = GetData();
  cv::Mat mask;
  for (auto _ : state) {
    cv::Mat H = cv::findHomography(d.cv1_out, d.cv2_out, cv::RANSAC, 3.0, mask);
    benchmark::DoNotOptimize(H.data);
  }
  state.counters["inliers"] = cv::countNonZero(mask);
}
BENCHMARK(BM_OpenCvFindHomographyRansac50Outliers30);

void BM_PlaneFromKnownMotion(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state) {
    PlaneFromMotionEstimate est = PlaneFromKnownMotion(d.H_euclidean, d.cam_prime_T_cam);
    benchmark::DoNotOptimize(est);
  }
}
BENCHMARK(BM_PlaneFromKnownMotion);

void BM_PoseFromHomographyAndPlane(benchmark::State& state) {
  const Data& d = GetData();
  for (auto _ : state) {
    PoseFromHomographyEstimate est =
        PoseFromHomographyAndPlane(d.H_euclidean, d.plane_in_cam_prime);
    benchmark::DoNotOptimize(est);
  }
}
BENCHMARK(BM_PoseFromHomographyAndPlane);

void BM_OpenCvDecomposeHomographyMat(benchmark::State& state) {
  const Data& d = GetData();
  cv::Mat H(3, 3, CV_64F), K = cv::Mat::eye(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) H.at<double>(r, c) = d.H_euclidean(r, c);
  }
  std::vector<cv::Mat> rotations, translations, normals;
  for (auto _ : state) {
    const int n = cv::decomposeHomographyMat(H, K, rotations, translations, normals);
    benchmark::DoNotOptimize(n);
  }
}
BENCHMARK(BM_OpenCvDecomposeHomographyMat);

}  // namespace
}  // namespace vsgrasp

BENCHMARK_MAIN();
