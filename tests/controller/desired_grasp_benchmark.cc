// Cost of the once-per-plan computations of controller/desired_grasp.h, which
// run inside a control cycle (IdentifyTarget, PlanFromView): SelectGraspStyle
// over the default 74 styles with its pitch refinement, one MakeDesiredGrasp,
// one ProjectedRingArea. A whole control cycle may take 0.5 ms at p99.9
// (tools/latency/README.md), so these set the worst cycle. Google Benchmark:
//
//   build/benchmarks/desired_grasp_benchmark

#include <benchmark/benchmark.h>

#include "controller/desired_grasp.h"
#include "controller/servo_controller.h"
#include "tests/controller/plant.h"

namespace vsgrasp {
namespace {

// The bottle of the home scene (Wb1: 6 x 6 x 24 cm, 36 mm ring) on the coffee
// table, its mark 45 cm high and 82 cm ahead of the base.
test::PlantObject Bottle() {
  test::PlantObject o = test::MakeObject("Wb", '1', 82.0, 20.0, 0.0, 6, 6, 24, 36.0);
  o.world_T_mark.translation().z() = 45.0;
  return o;
}

JointLimits ArmLimits() { return IkLimitsFromArm({-1.95, -2.85, -1.95}, {1.95, 2.85, 1.95}); }

void BM_SelectGraspStyle(benchmark::State& state) {
  const ServoConfig c;
  const test::PlantObject o = Bottle();
  const JointLimits limits = ArmLimits();
  const JointVector q_ref = ApproachJointVector(c.search_arm_rad);
  for (auto _ : state) {
    DesiredGrasp g;
    const DesiredGraspStatus s = SelectGraspStyle(o.payload, o.world_T_mark, c.ee_T_cam, c.camera,
                                                  c.grasp, limits, q_ref, &g);
    if (s != DesiredGraspStatus::kOk) state.SkipWithError("no style");
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(BM_SelectGraspStyle)->Unit(benchmark::kMicrosecond);

void BM_MakeDesiredGrasp(benchmark::State& state) {
  const ServoConfig c;
  const test::PlantObject o = Bottle();
  for (auto _ : state) {
    DesiredGrasp g;
    MakeDesiredGrasp(o.payload, GraspStyle{}, c.ee_T_cam, c.camera, c.grasp, &g);
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(BM_MakeDesiredGrasp)->Unit(benchmark::kMicrosecond);

void BM_ProjectedRingArea(benchmark::State& state) {
  const ServoConfig c;
  DesiredGrasp g;
  MakeDesiredGrasp(Bottle().payload, GraspStyle{}, c.ee_T_cam, c.camera, c.grasp, &g);
  for (auto _ : state) {
    bool in_view = false;
    benchmark::DoNotOptimize(ProjectedRingArea(g.cam_star_T_mark, g.diameter_mm, c.camera,
                                               c.grasp.image_margin_px, &in_view));
  }
}
BENCHMARK(BM_ProjectedRingArea);

void BM_InverseKinematics(benchmark::State& state) {
  const ServoConfig c;
  const JointLimits limits = ArmLimits();
  const JointVector q_ref = ApproachJointVector(c.search_arm_rad);
  const Transform base_T_ee = ForwardKinematics(q_ref);
  for (auto _ : state) benchmark::DoNotOptimize(InverseKinematics(base_T_ee, limits, q_ref));
}
BENCHMARK(BM_InverseKinematics);

}  // namespace
}  // namespace vsgrasp

BENCHMARK_MAIN();
