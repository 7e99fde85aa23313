// Per-cycle cost of ServoController::Step over a whole closed-loop task on the
// kinematic plant (tests/controller/plant.h), per phase: median, p99, p99.9
// and max in microseconds. Table-printing harness (run by hand):
//
//   build/bin/servo_controller_benchmark [trials]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <vector>

#include "tests/controller/plant.h"

int main(int argc, char** argv) {
  using namespace vsgrasp;
  const int trials = argc > 1 ? std::atoi(argv[1]) : 5;
  std::map<int, std::vector<double>> us_by_phase;
  std::vector<double> all;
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
      const auto t0 = std::chrono::steady_clock::now();
      loop.out = loop.controller.Step(loop.in);
      const double us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      us_by_phase[phase].push_back(us);
      all.push_back(us);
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
  return 0;
}
