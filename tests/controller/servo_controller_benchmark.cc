// Per-cycle cost of ServoController::Step over a whole closed-loop task on the
// kinematic plant (tests/controller/plant.h), per phase: median, p99, p99.9
// and max in microseconds of the thread's CPU time (CLOCK_THREAD_CPUTIME_ID:
// what the cycle computes, without the preemptions a shared machine adds,
// which the latency harness measures on the real process), then the slowest
// cycles with their phase. Table-printing harness (run by hand):
//
//   build/benchmarks/servo_controller_benchmark [trials]

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <vector>

#include "tests/controller/plant.h"

namespace {
double ThreadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace vsgrasp;
  const int trials = argc > 1 ? std::atoi(argv[1]) : 5;
  std::map<int, std::vector<double>> us_by_phase;
  std::vector<double> all;
  struct Cycle {
    double us;
    int phase, trial, cycle;
  };
  std::vector<Cycle> slowest;
  int done = 0;
  for (int t = 0; t < trials; ++t) {
    test::Loop loop{ServoConfig{}};
    loop.plant.objects.push_back(test::MakeObject("Bx", '1', 150.0, 20.0 - 5.0 * t, 10.0));
    loop.plant.Start();
    loop.plant.rng.seed(100 + t);
    loop.Send(test::FetchTask("Bx", '1', -50, 0, M_PI));
    for (int i = 0; i < 30000; ++i) {
      loop.plant.Integrate(loop.out, loop.dt);
      loop.plant.FillInputs(&loop.in);
      if (loop.have_task) {
        loop.in.task = loop.task;
        loop.have_task = false;
      }
      const int phase = static_cast<int>(loop.controller.phase());
      const double t0 = ThreadCpuUs();
      loop.out = loop.controller.Step(loop.in);
      const double us = ThreadCpuUs() - t0;
      us_by_phase[phase].push_back(us);
      all.push_back(us);
      slowest.push_back({us, phase, t, i});
      const Phase p = loop.controller.phase();
      if (p == Phase::kDone || p == Phase::kFailed) {
        done += p == Phase::kDone;
        break;
      }
    }
  }
  auto row = [](const char* name, std::vector<double> v) {
    std::sort(v.begin(), v.end());
    auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))]; };
    std::printf("%-9s %8zu %8.2f %8.2f %8.2f %8.2f\n", name, v.size(), q(0.5), q(0.99), q(0.999),
                v.back());
  };
  std::printf("%d of %d tasks DONE\n%-9s %8s %8s %8s %8s %8s   (us per Step)\n", done, trials,
              "phase", "cycles", "p50", "p99", "p99.9", "max");
  for (auto& [phase, v] : us_by_phase) row(PhaseName(static_cast<Phase>(phase)), v);
  row("all", all);
  std::sort(slowest.begin(), slowest.end(),
            [](const Cycle& a, const Cycle& b) { return a.us > b.us; });
  std::printf("\nslowest cycles (us, phase it began in, trial, cycle):\n");
  for (size_t k = 0; k < std::min<size_t>(12, slowest.size()); ++k)
    std::printf("  %8.2f  %-9s trial %d cycle %d\n", slowest[k].us,
                PhaseName(static_cast<Phase>(slowest[k].phase)), slowest[k].trial,
                slowest[k].cycle);
  return 0;
}
