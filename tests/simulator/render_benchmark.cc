// Render benchmark (issue 4). Prints three tables; run by hand on a quiet machine:
//   build/bin/sim_render_benchmark [seconds_simulated=10] [realtime_seconds=20] [offsamples]
// 1. The library loop alone: ms per rendered 640x480 frame, World::Step cost, and the
//    real-time factor of the home scene stepped at its timestep with the camera at
//    30 Hz (no LCM).
// 2. The whole vsgrasp-sim loop (SimProcess) in --fast alone: real-time factor with
//    every message built and published, the share of wall time spent rendering and
//    outside it (the issue's targets: >= 1.5x; outside rendering < 1/4).
// 3. SimProcess in --realtime: late frames (published more than 5 ms after their
//    33.3 ms slot) and the publication delay after capture.
// LCM: $LCM_DEFAULT_URL when set (e.g. the project's udpm URL, to include the
// multicast send of each 921,600-byte image), else memq:// (in process).
// Shadows and reflections are off (CameraRenderer), per shared/PLATFORM.md.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "lcmtypes/runtime/runtime.h"
#include "simulator/camera_renderer.h"
#include "simulator/gl_context.h"
#include "simulator/sim_process.h"
#include "simulator/world.h"

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * (v.size() - 1))];
}

}  // namespace

// The SimProcess runs: the benchmark's scene (robot at 0.5 m, arm looking ahead).
void RunProcess(bool fast, double seconds) {
  using namespace vsgrasp::sim;
  const char* url = std::getenv("LCM_DEFAULT_URL");
  auto lcm = std::make_unique<lcm::LCM>(url != nullptr ? url : "memq://");
  SimOptions o;
  o.fast = fast;
  o.duration_s = seconds;
  o.seed = 1;
  const nlohmann::json scenario = nlohmann::json::parse(
      R"({"robot_start": {"x_m": 0.5, "y_m": 0.15}, "arm_start": [0, 0.25, 0, -1.75]})");
  SimProcess process(o, scenario, lcm.get());
  const SimSummary s = process.Run();
  const double rtf = s.sim_s / s.wall_s;
  if (fast) {
    std::printf("\n| vsgrasp-sim --fast alone (%s), %.0f s simulated | value |\n| --- | --- |\n",
                url != nullptr ? url : "memq://", s.sim_s);
    std::printf("| real-time factor | %.2f |\n", rtf);
    std::printf("| ms per frame, whole loop (wall / frames) | %.2f |\n", 1000.0 * s.wall_s / s.frames);
    std::printf("| ms per frame, rendering only | %.2f |\n", 1000.0 * s.render_s / s.frames);
    std::printf("| share of wall time rendering | %.1f %% |\n", 100.0 * s.render_s / s.wall_s);
    std::printf("| share of wall time outside rendering | %.1f %% |\n", 100.0 * (1.0 - s.render_s / s.wall_s));
  } else {
    std::printf("\n| vsgrasp-sim --realtime (%s), %.0f s | value |\n| --- | --- |\n",
                url != nullptr ? url : "memq://", s.sim_s);
    std::printf("| frames published | %lld |\n", static_cast<long long>(s.frames_published));
    std::printf("| late frames (> 33.3 + 5 ms after due) | %lld |\n", static_cast<long long>(s.late_frames));
    std::printf("| frames skipped (loop > 33.3 ms behind) | %lld |\n", static_cast<long long>(s.frames_skipped));
    std::printf("| publication delay after capture, ms p50 / p99 / max | %.1f / %.1f / %.1f |\n",
                s.frame_delay_ms_p50, s.frame_delay_ms_p99, s.frame_delay_ms_max);
    std::printf("| real-time factor | %.3f |\n", rtf);
    std::printf("| share of wall time rendering | %.1f %% |\n", 100.0 * s.render_s / s.wall_s);
  }
}

// Table 1: the library loop, no LCM.
// `offsamples` >= 0 overrides the model's multisampling (home.xml: 0), to show what
// anti-aliasing costs on llvmpipe.
void LibraryLoop(double sim_seconds, int offsamples) {
  using namespace vsgrasp::sim;
  World world(World::DefaultSceneFile());
  if (offsamples >= 0) world.mutable_model()->vis.quality.offsamples = offsamples;
  HeadlessGlContext gl;
  CameraRenderer renderer(world.model(), world.CameraId(), PinholeIntrinsics::Reference());
  world.SetBasePose({0.5, 0.15, 0.0});
  world.SetArmPositions({0, 0.25, 0, -1.75});
  // Keep the robot moving slowly so contacts and the scene change.
  world.SetBaseTrackSpeeds(0.05, 0.05);
  cv::Mat rgb;

  const int frame_every = static_cast<int>(std::lround(1.0 / 30.0 / world.timestep_s()));
  std::vector<double> frame_ms, step_us;
  double render_total_ms = 0, step_total_ms = 0;
  const auto start = Clock::now();
  long steps = 0;
  while (world.time_s() < sim_seconds) {
    const auto t0 = Clock::now();
    world.Step();
    const auto t1 = Clock::now();
    step_us.push_back(1000.0 * Ms(t1 - t0));
    step_total_ms += Ms(t1 - t0);
    if (++steps % frame_every == 0) {
      renderer.Render(world.model(), world.data(), &rgb);
      const double ms = Ms(Clock::now() - t1);
      frame_ms.push_back(ms);
      render_total_ms += ms;
    }
  }
  const double wall_ms = Ms(Clock::now() - start);
  const double rtf = 1000.0 * world.time_s() / wall_ms;
  std::printf("sim_render_benchmark: home scene, %.1f s simulated, timestep %.1f ms, camera 30 Hz, offsamples %d\n",
              world.time_s(), 1000 * world.timestep_s(), world.model()->vis.quality.offsamples);
  std::printf("| what | median | p90 | max |\n| --- | --- | --- | --- |\n");
  std::printf("| frame (updateScene+render+readPixels+warp), ms | %.2f | %.2f | %.2f |\n",
              Percentile(frame_ms, 0.5), Percentile(frame_ms, 0.9), Percentile(frame_ms, 1.0));
  std::printf("| World::Step (mj_step1 + drivers + mj_step2), us | %.1f | %.1f | %.1f |\n",
              Percentile(step_us, 0.5), Percentile(step_us, 0.9), Percentile(step_us, 1.0));
  std::printf("| frames | %zu | | |\n", frame_ms.size());
  std::printf("| rendering share of wall time | %.1f %% | | |\n", 100.0 * render_total_ms / wall_ms);
  std::printf("| physics share of wall time | %.1f %% | | |\n", 100.0 * step_total_ms / wall_ms);
  std::printf("| real-time factor (physics + camera 30 Hz) | %.2f | | |\n", rtf);
}

int main(int argc, char** argv) {
  const double sim_seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  const double realtime_seconds = argc > 2 ? std::atof(argv[2]) : 20.0;
  LibraryLoop(sim_seconds, -1);
  if (argc > 3) LibraryLoop(sim_seconds, std::atoi(argv[3]));
  RunProcess(/*fast=*/true, sim_seconds);
  if (realtime_seconds > 0) RunProcess(/*fast=*/false, realtime_seconds);
  return 0;
}
