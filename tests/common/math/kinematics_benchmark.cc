// Timing of the per-cycle kinematics (docs/method.md §2). Targets: all
// closed-form IK solutions <= 1 us and >= 20x faster than a Newton-Raphson
// numeric IK on the same poses; FK + Jacobian <= 1 us.
//
// Run: kinematics_benchmark --benchmark_repetitions=5
//                           --benchmark_report_aggregates_only=true
// Read the CPU column: on a shared machine the wall time counts other
// processes' time slices. After the table, a summary prints the ratios of the
// numeric IKs' CPU medians to the closed form's.
//
// Instruction counts, repeatable under any load (callgrind, no perf needed):
//   valgrind --tool=callgrind --toggle-collect='vsgrasp::InverseKinematics*'
//       kinematics_benchmark --benchmark_filter='AllSolutions$' --benchmark_min_time=0.05
//   (one command line)
//   callgrind_annotate --tree=caller --inclusive=yes callgrind.out.<pid>
// Instructions per call = "Collected" / the call count "(Nx)" shown on the
// caller line of InverseKinematics (toggle 'vsgrasp::NewtonRaphsonInverseKinematics*'
// and filter 'NewtonRaphsonIkWarm' for the baseline). Add --branch-sim=yes for
// mispredicted branches (Bcm).
//
// Fairness of the comparison:
// - Every benchmark walks the same pre-generated pool of random joint vectors
//   and their poses (the branch pattern is realistic, nothing constant-folds),
//   and pose i is solved by every method.
// - Both numeric IKs stop at the same tolerance, |e| < 1e-10 (mixed cm, rad),
//   which is looser than the closed form's accuracy (it reproduces every pose
//   to ~1e-13; the tests demand 1e-9). Neither is asked for more than it needs.
// - Newton-Raphson evaluates the pose and the Jacobian of one q on one set of
//   sines and cosines and solves with Eigen's fixed-size LU: a lean textbook
//   implementation, not a strawman.
// - Seeds: warm = the true q perturbed by N(0, 0.05 rad) per revolute joint and
//   N(0, 2 cm) on d2, what the previous control cycle's q would be; cold = one
//   fixed nominal posture for every pose (no knowledge of the answer).
// - A numeric IK returns one solution and may fail; the closed form returns all
//   (3.5 on average here) and fails only on unreachable poses. The ratio is per
//   call, failures included; the counters give the convergence rate and mean
//   iterations, so a reader can also judge per converged solution.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "common/math/kinematics.h"

namespace vsgrasp {
namespace {

constexpr int kPoolSize = 1024;  // a power of two: the index wraps with a mask
constexpr double kNumericTolerance = 1e-10;

// The cold start: mid-range drive, arm joints away from the s4 = 0 and s5 = 0
// singularities (at q = 0 the Jacobian is singular and Newton cannot start).
const JointVector kNominalQ =
    (JointVector() << 0.0, 75.0, 0.0, M_PI / 4, M_PI / 4, M_PI / 4).finished();

struct Pool {
  std::vector<JointVector> q;
  std::vector<Transform> pose;
  std::vector<JointVector> warm_seed;  // q + N(0.05 rad, 2 cm)
  std::vector<JointVector> cold_seed;  // kNominalQ for every pose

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
      JointVector warm = qi;
      for (int j = 0; j < 6; ++j) warm[j] += (j == 1 ? 2.0 : 0.05) * noise(rng);
      warm_seed.push_back(warm);
      cold_seed.push_back(kNominalQ);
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

// The closed form's answer to the numeric IK's question (one solution near the
// previous q): all solutions, then the shortest-path selector.
void BM_InverseKinematicsAndSelect(benchmark::State& state) {
  const Pool& pool = GetPool();
  int i = 0;
  for (auto _ : state) {
    const IkSolutions ik = InverseKinematics(pool.pose[i], JointLimits{}, pool.warm_seed[i]);
    benchmark::DoNotOptimize(SelectSolution(ik, pool.warm_seed[i]));
    i = (i + 1) & (kPoolSize - 1);
  }
}
BENCHMARK(BM_InverseKinematicsAndSelect);

template <typename Solve>
void NumericIk(benchmark::State& state, const std::vector<JointVector>& seeds, Solve solve) {
  const Pool& pool = GetPool();
  int i = 0;
  long converged = 0, iterations = 0;
  for (auto _ : state) {
    const NumericIkResult r = solve(pool.pose[i], seeds[i]);
    benchmark::DoNotOptimize(r);
    converged += r.converged() ? 1 : 0;
    iterations += r.iterations;
    i = (i + 1) & (kPoolSize - 1);
  }
  state.counters["converged_fraction"] =
      benchmark::Counter(static_cast<double>(converged) / state.iterations());
  state.counters["iterations_per_call"] =
      benchmark::Counter(static_cast<double>(iterations) / state.iterations());
}

NumericIkResult SolveNewtonRaphson(const Transform& T, const JointVector& seed) {
  NewtonRaphsonOptions options;
  options.tolerance = kNumericTolerance;
  return NewtonRaphsonInverseKinematics(T, seed, options);
}

NumericIkResult SolveLevenbergMarquardt(const Transform& T, const JointVector& seed) {
  NumericIkOptions options;
  options.tolerance = kNumericTolerance;
  return NumericInverseKinematics(T, seed, options);
}

void BM_NewtonRaphsonIkWarm(benchmark::State& state) {
  NumericIk(state, GetPool().warm_seed, SolveNewtonRaphson);
}
BENCHMARK(BM_NewtonRaphsonIkWarm);

void BM_NewtonRaphsonIkCold(benchmark::State& state) {
  NumericIk(state, GetPool().cold_seed, SolveNewtonRaphson);
}
BENCHMARK(BM_NewtonRaphsonIkCold);

void BM_LevenbergMarquardtIkWarm(benchmark::State& state) {
  NumericIk(state, GetPool().warm_seed, SolveLevenbergMarquardt);
}
BENCHMARK(BM_LevenbergMarquardtIkWarm);

void BM_LevenbergMarquardtIkCold(benchmark::State& state) {
  NumericIk(state, GetPool().cold_seed, SolveLevenbergMarquardt);
}
BENCHMARK(BM_LevenbergMarquardtIkCold);

// Console output as usual, plus the CPU time of each benchmark (the median when
// there are repetitions) for the ratio summary.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  RatioReporter() : ConsoleReporter(OO_None) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type == Run::RT_Aggregate && !median) continue;
      Entry& entry = cpu_[run.run_name.function_name];
      if (median || !entry.is_median) entry = {ToNanoseconds(run), median};
    }
  }

  void PrintRatios() const {
    const double closed = Get("BM_InverseKinematicsAllSolutions");
    const double select = Get("BM_InverseKinematicsAndSelect");
    const double fk_j = Get("BM_FkPlusJacobian");
    if (closed <= 0.0) return;  // filtered out
    std::printf("\nSummary (CPU %s, ns):\n", any_median_ ? "medians" : "times");
    std::printf("  closed-form IK, all solutions: %8.0f ns (target <= 1000)\n", closed);
    if (select > 0.0) std::printf("  closed-form IK + select:       %8.0f ns\n", select);
    if (fk_j > 0.0)
      std::printf("  FK + Jacobian:                 %8.0f ns (target <= 1000)\n", fk_j);
    std::printf("  numeric IK / closed form (target >= 20x vs all solutions):\n");
    std::printf("    %-28s %11s  %14s  %12s\n", "", "CPU", "/ all solutions", "/ IK + select");
    for (const char* name : {"BM_NewtonRaphsonIkWarm", "BM_NewtonRaphsonIkCold",
                             "BM_LevenbergMarquardtIkWarm", "BM_LevenbergMarquardtIkCold"}) {
      const double numeric = Get(name);
      if (numeric <= 0.0) continue;
      std::printf("    %-28s %8.0f ns  %13.1fx  %11.1fx\n", name + 3, numeric, numeric / closed,
                  select > 0.0 ? numeric / select : 0.0);
    }
  }

 private:
  struct Entry {
    double ns = 0.0;
    bool is_median = false;
  };

  double ToNanoseconds(const Run& run) {
    any_median_ = any_median_ || run.run_type == Run::RT_Aggregate;
    const double t = run.GetAdjustedCPUTime();
    switch (run.time_unit) {
      case benchmark::kNanosecond:
        return t;
      case benchmark::kMicrosecond:
        return t * 1e3;
      case benchmark::kMillisecond:
        return t * 1e6;
      case benchmark::kSecond:
        return t * 1e9;
    }
    return t;
  }

  double Get(const std::string& name) const {
    const auto it = cpu_.find(name);
    return it == cpu_.end() ? 0.0 : it->second.ns;
  }

  std::map<std::string, Entry> cpu_;
  bool any_median_ = false;
};

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  vsgrasp::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios();
  benchmark::Shutdown();
  return 0;
}
