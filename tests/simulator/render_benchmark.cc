// Render benchmark (issue 4): ms per rendered 640x480 frame, mj_step cost, and the
// real-time factor of the home scene stepped at its timestep with the camera
// rendered at 30 Hz. Prints a table; run by hand:
//   build/bin/sim_render_benchmark [seconds_simulated=10]
// Shadows and reflections are off (CameraRenderer), per shared/PLATFORM.md.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "simulator/camera_renderer.h"
#include "simulator/gl_context.h"
#include "simulator/world.h"

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * (v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vsgrasp::sim;
  const double sim_seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  World world(World::DefaultSceneFile());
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
  std::printf("sim_render_benchmark: home scene, %.1f s simulated, timestep %.1f ms, camera 30 Hz\n",
              world.time_s(), 1000 * world.timestep_s());
  std::printf("| what | median | p90 | max |\n| --- | --- | --- | --- |\n");
  std::printf("| frame (updateScene+render+readPixels+warp), ms | %.2f | %.2f | %.2f |\n",
              Percentile(frame_ms, 0.5), Percentile(frame_ms, 0.9), Percentile(frame_ms, 1.0));
  std::printf("| World::Step (mj_step1 + drivers + mj_step2), us | %.1f | %.1f | %.1f |\n",
              Percentile(step_us, 0.5), Percentile(step_us, 0.9), Percentile(step_us, 1.0));
  std::printf("| frames | %zu | | |\n", frame_ms.size());
  std::printf("| rendering share of wall time | %.1f %% | | |\n", 100.0 * render_total_ms / wall_ms);
  std::printf("| physics share of wall time | %.1f %% | | |\n", 100.0 * step_total_ms / wall_ms);
  std::printf("| real-time factor (physics + camera 30 Hz) | %.2f | | |\n", rtf);
  return 0;
}
