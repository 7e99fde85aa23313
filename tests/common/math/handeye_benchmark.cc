// Time of each hand-eye method on 6 and 30 synthetic poses (0.002 rad / 0.5 cm
// camera noise). Validation is included in every figure, as a caller pays it.
//
// Run: build/benchmarks/handeye_benchmark

#include <benchmark/benchmark.h>

#include <random>

#include "common/handeye_opencv/handeye_opencv.h"
#include "tests/common/math/handeye_synthetic.h"

namespace vsgrasp {
namespace {

std::vector<HandEyePose> Poses(int n) {
  std::mt19937 rng(1234);
  return test::MakeSyntheticHandEye(n, 0.002, 0.5, rng).noisy;
}

void BM_Kronecker(benchmark::State& state) {
  const std::vector<HandEyePose> poses = Poses(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(SolveHandEyeKronecker(poses));
}

void BM_OpenCv(benchmark::State& state, HandEyeMethod method) {
  const std::vector<HandEyePose> poses = Poses(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(SolveHandEyeOpenCv(poses, method));
}

void BM_Refined(benchmark::State& state) {
  // The refinement alone, started from the Kronecker answer.
  const std::vector<HandEyePose> poses = Poses(static_cast<int>(state.range(0)));
  const Transform start = SolveHandEyeKronecker(poses);
  for (auto _ : state) benchmark::DoNotOptimize(RefineHandEye(poses, start));
}

void BM_CalibrateAll(benchmark::State& state) {
  // Everything vsgrasp-handeye computes: six linear methods, residuals, refinement.
  const std::vector<HandEyePose> poses = Poses(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(CalibrateHandEye(poses));
}

BENCHMARK(BM_Kronecker)->Arg(6)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_OpenCv, tsai, HandEyeMethod::kTsai)
    ->Arg(6)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_OpenCv, park, HandEyeMethod::kPark)
    ->Arg(6)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_OpenCv, horaud, HandEyeMethod::kHoraud)
    ->Arg(6)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_OpenCv, andreff, HandEyeMethod::kAndreff)
    ->Arg(6)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_OpenCv, daniilidis, HandEyeMethod::kDaniilidis)
    ->Arg(6)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Refined)->Arg(6)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CalibrateAll)->Arg(6)->Arg(30)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vsgrasp

BENCHMARK_MAIN();
