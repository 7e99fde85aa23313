// Timing of the per-cycle kinematics (METHOD §2). Targets: all closed-form IK
// solutions <= 1 us and >= 20x faster than the numeric IK; FK + Jacobian <= 1 us.
//
// Run: kinematics_benchmark --benchmark_repetitions=5
//                           --benchmark_report_aggregates_only=true
//
// Every benchmark walks the same pre-generated pool of random joint vectors and
// their poses, so the branch pattern is realistic and nothing is constant-folded.

#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "controller/math/kinematics.h"

namespace vsgrasp {
namespace {

constexpr int kPoolSize = 1024;  // a power of two: the index wraps with a mask

struct Pool {
  std::vector<JointVector> q;
  std::vector<Transform> pose;
  std::vector<JointVector> near_seed;  // q + noise(0.1 rad, 1 cm): a warm start
  std::vector<JointVector> far_seed;   // q + noise(0.5 rad, 10 cm)

  Pool() {
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> angle(-M_PI, M_PI);
    std::uniform_real_distribution<double> drive(1.0, 150.0);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (int i = 0; i < kPoolSize; ++i) {
      JointVector qi;
      qi << angle(rng), drive(rng), angle(rng), angle(rng), angle(rng), angle(rng);
      q.push_back(qi);
      pose.push_back(ForwardKinematics(qi));
      JointVector near = qi, far = qi;
      for (int j = 0; j < 6; ++j) {
        const double n = noise(rng);
        near[j] += (j == 1 ? 1.0 : 0.1) * n;
        far[j] += (j == 1 ? 10.0 : 0.5) * n;
      }
      near_seed.push_back(near);
      far_seed.push_back(far);
    }
  }
};

const Pool& GetPool() {
  static const Pool pool;
  return pool;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ForwardKinematics(pool.q[i]));
    i = (i + 1) & (kPoolSize - 1);
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_LinkToEndEffectorTransforms(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(LinkToEndEffectorTransforms(pool.q[i]));
    i = (i + 1) & (kPoolSize - 1);
  }
}
BENCHMARK(BM_LinkToEndEffectorTransforms);

void BM_EndEffectorJacobian(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(EndEffectorJacobian(pool.q[i]));
    i = (i + 1) & (kPoolSize - 1);
  }
}
BENCHMARK(BM_EndEffectorJacobian);

void BM_FkPlusJacobian(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ForwardKinematics(pool.q[i]));
    benchmark::DoNotOptimize(EndEffectorJacobian(pool.q[i]));
    i = (i + 1) & (kPoolSize - 1);
  }
}
BENCHMARK(BM_FkPlusJacobian);

void BM_InverseKinematicsAllSolutions(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  long solutions = 0;
  for (auto _ : state) {
    const IkSolutions ik = InverseKinematics(pool.pose[i]);
    benchmark::DoNotOptimize(ik);
    solutions += ik.count;
    i = (i + 1) & (kPoolSize - 1);
  }
  state.counters["solutions_per_call"] =
      benchmark::Counter(static_cast<double>(solutions) / state.iterations());
}
BENCHMARK(BM_InverseKinematicsAllSolutions);

void BM_InverseKinematicsAndSelect(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  for (auto _ : state) {
    const IkSolutions ik = InverseKinematics(pool.pose[i], JointLimits{}, pool.near_seed[i]);
    benchmark::DoNotOptimize(SelectSolution(ik, pool.near_seed[i]));
    i = (i + 1) & (kPoolSize - 1);
  }
}
BENCHMARK(BM_InverseKinematicsAndSelect);

// Numeric IK finds one solution per call; the ratio to the closed form (which
// finds all of them) is the figure of merit. Two seeds: a warm start as in a
// tracking loop, and a cold-ish one.
void NumericIk(benchmark::State& state, const std::vector<JointVector>& seeds) {
  const Pool& pool = GetPool();
  int i = 0;
  long converged = 0, iterations = 0;
  for (auto _ : state) {
    const NumericIkResult r = NumericInverseKinematics(pool.pose[i], seeds[i]);
    benchmark::DoNotOptimize(r);
    converged += r.converged ? 1 : 0;
    iterations += r.iterations;
    i = (i + 1) & (kPoolSize - 1);
  }
  state.counters["converged_fraction"] =
      benchmark::Counter(static_cast<double>(converged) / state.iterations());
  state.counters["iterations_per_call"] =
      benchmark::Counter(static_cast<double>(iterations) / state.iterations());
}

void BM_NumericIkNearSeed(benchmark::State& state) { NumericIk(state, GetPool().near_seed); }
BENCHMARK(BM_NumericIkNearSeed);

void BM_NumericIkFarSeed(benchmark::State& state) { NumericIk(state, GetPool().far_seed); }
BENCHMARK(BM_NumericIkFarSeed);

}  // namespace
}  // namespace vsgrasp

BENCHMARK_MAIN();
