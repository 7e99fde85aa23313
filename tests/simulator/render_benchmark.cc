// Render benchmark. Prints four tables (the third only when realtime_seconds > 0);
// run by hand on a quiet machine:
//   build/benchmarks/sim_render_benchmark [seconds_simulated=10] [realtime_seconds=20] [offsamples]
// 1. The library loop alone: ms per rendered 640x480 frame, World::Step cost, and the
//    real-time factor of the home scene stepped at its timestep with the camera at
//    30 Hz (no LCM).
// 2. The whole vsgrasp-sim loop (SimProcess) in --fast alone: real-time factor with
//    every message built and published, the share of wall time spent rendering and
//    outside it (targets: >= 1.5x; outside rendering < 1/4).
// 3. SimProcess in --realtime: late frames (published more than 5 ms after their
//    33.3 ms slot) and the publication delay after capture.
// 4. A frame's steps timed apart (CameraRenderer::Render's: scene update, MuJoCo's
//    own render calls, llvmpipe's rasterization waited for with glFinish, the
//    read-back in RGB and in RGBA, the K warp); set LP_NUM_THREADS to compare
//    llvmpipe's thread counts (tools/latency/README.md, "The image's path").
// LCM: $LCM_DEFAULT_URL when set (e.g. the project's udpm URL, to include the
// multicast send of each 921,600-byte image), else memq:// (in process).
// Shadows and reflections are off (CameraRenderer), per docs/platform.md.

#include <EGL/egl.h>
#include <GL/gl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/runtime/runtime.h"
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
    std::printf("| ms per frame, whole loop (wall / frames) | %.2f |\n",
                1000.0 * s.wall_s / s.frames);
    std::printf("| ms per frame, rendering only | %.2f |\n", 1000.0 * s.render_s / s.frames);
    std::printf("| share of wall time rendering | %.1f %% |\n", 100.0 * s.render_s / s.wall_s);
    std::printf("| share of wall time outside rendering | %.1f %% |\n",
                100.0 * (1.0 - s.render_s / s.wall_s));
  } else {
    std::printf("\n| vsgrasp-sim --realtime (%s), %.0f s | value |\n| --- | --- |\n",
                url != nullptr ? url : "memq://", s.sim_s);
    std::printf("| frames published | %lld |\n", static_cast<long long>(s.frames_published));
    std::printf("| late frames (> 33.3 + 5 ms after due) | %lld |\n",
                static_cast<long long>(s.late_frames));
    std::printf("| frames skipped (loop > 33.3 ms behind) | %lld |\n",
                static_cast<long long>(s.frames_skipped));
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
  std::printf(
      "sim_render_benchmark: home scene, %.1f s simulated, timestep %.1f ms, camera 30 Hz, "
      "offsamples %d\n",
      world.time_s(), 1000 * world.timestep_s(), world.model()->vis.quality.offsamples);
  std::printf("| what | median | p90 | max |\n| --- | --- | --- | --- |\n");
  std::printf("| frame (updateScene+render+readPixels+warp), ms | %.2f | %.2f | %.2f |\n",
              Percentile(frame_ms, 0.5), Percentile(frame_ms, 0.9), Percentile(frame_ms, 1.0));
  std::printf("| World::Step (mj_step1 + drivers + mj_step2), us | %.1f | %.1f | %.1f |\n",
              Percentile(step_us, 0.5), Percentile(step_us, 0.9), Percentile(step_us, 1.0));
  std::printf("| frames | %zu | | |\n", frame_ms.size());
  std::printf("| rendering share of wall time | %.1f %% | | |\n",
              100.0 * render_total_ms / wall_ms);
  std::printf("| physics share of wall time | %.1f %% | | |\n", 100.0 * step_total_ms / wall_ms);
  std::printf("| real-time factor (physics + camera 30 Hz) | %.2f | | |\n", rtf);
}

// Table 4: the steps of a frame, apart. GL entry points through EGL (the
// project links no GL library; libmujoco resolves its own the same way).
void FrameSteps(int frames) {
  using namespace vsgrasp::sim;
  World world(World::DefaultSceneFile());
  HeadlessGlContext gl;
  const PinholeIntrinsics k = PinholeIntrinsics::Reference();
  CameraRenderer renderer(world.model(), world.CameraId(), k);  // for its render width
  const int width = renderer.render_width_px(), height = k.height_px;
  mjvScene scene;
  mjrContext context;
  MakeOffscreenScene(world.model(), 2000, "sim_render_benchmark", &scene, &context);
  scene.flags[mjRND_SKYBOX] = 0;
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FIXED;
  camera.fixedcamid = world.CameraId();
  mjvOption option;
  mjv_defaultOption(&option);
  for (int i = 0; i < mjNGROUP; ++i) option.sitegroup[i] = 0;
  world.SetBasePose({0.5, 0.15, 0.0});
  world.SetArmPositions({0, 0.25, 0, -1.75});
  world.SetBaseTrackSpeeds(0.05, 0.05);
  auto gl_finish = reinterpret_cast<void (*)()>(eglGetProcAddress("glFinish"));
  auto gl_read = reinterpret_cast<void (*)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*)>(
      eglGetProcAddress("glReadPixels"));
  if (gl_finish == nullptr || gl_read == nullptr) {
    std::printf("sim_render_benchmark: no glFinish/glReadPixels through EGL; table 4 skipped\n");
    return;
  }
  cv::Mat rgb(height, width, CV_8UC3), rgba(height, width, CV_8UC4),
      out(k.height_px, k.width_px, CV_8UC3);
  const double s = k.fx_px / k.fy_px;
  const cv::Matx23d dst_to_raw(1.0 / s, 0.0, 2.0, 0.0, -1.0, height - 1.0);
  const mjrRect viewport = {0, 0, width, height};
  std::vector<double> update_ms, render_ms, finish_ms, read_rgb_ms, read_rgba_ms, warp_ms;
  for (int i = 0; i < frames + 10; ++i) {
    for (int j = 0; j < 33; ++j) world.Step();
    const auto t0 = Clock::now();
    mjv_updateScene(world.model(), world.data(), &option, nullptr, &camera, mjCAT_ALL, &scene);
    const auto t1 = Clock::now();
    mjr_render(viewport, &scene, &context);
    const auto t2 = Clock::now();
    gl_finish();
    const auto t3 = Clock::now();
    gl_read(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
    const auto t4 = Clock::now();
    gl_read(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    const auto t5 = Clock::now();
    cv::warpAffine(rgb, out, dst_to_raw, out.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REPLICATE);
    const auto t6 = Clock::now();
    if (i < 10) continue;  // llvmpipe compiles its shaders on the first frames
    update_ms.push_back(Ms(t1 - t0));
    render_ms.push_back(Ms(t2 - t1));
    finish_ms.push_back(Ms(t3 - t2));
    read_rgb_ms.push_back(Ms(t4 - t3));
    read_rgba_ms.push_back(Ms(t5 - t4));
    warp_ms.push_back(Ms(t6 - t5));
  }
  mjr_freeContext(&context);
  mjv_freeScene(&scene);
  const char* lp = std::getenv("LP_NUM_THREADS");
  std::printf(
      "\n| a frame's steps, %d frames, %d x %d rendered, LP_NUM_THREADS %s, OpenCV threads %d | "
      "median ms | p90 | max |\n"
      "| --- | --- | --- | --- |\n",
      frames, width, height, lp != nullptr ? lp : "(default)", cv::getNumThreads());
  auto row = [](const char* what, const std::vector<double>& v) {
    std::printf("| %s | %.3f | %.3f | %.3f |\n", what, Percentile(v, 0.5), Percentile(v, 0.9),
                Percentile(v, 1.0));
  };
  row("mjv_updateScene", update_ms);
  row("mjr_render (its own calls)", render_ms);
  row("rasterization (glFinish)", finish_ms);
  row("glReadPixels RGB (the message's format)", read_rgb_ms);
  row("glReadPixels RGBA (the framebuffer's)", read_rgba_ms);
  row("cv::warpAffine, RGB, flip and K stretch", warp_ms);
}

int main(int argc, char** argv) {
  const double sim_seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  const double realtime_seconds = argc > 2 ? std::atof(argv[2]) : 20.0;
  LibraryLoop(sim_seconds, -1);
  if (argc > 3) LibraryLoop(sim_seconds, std::atoi(argv[3]));
  RunProcess(/*fast=*/true, sim_seconds);
  if (realtime_seconds > 0) RunProcess(/*fast=*/false, realtime_seconds);
  FrameSteps(200);
  return 0;
}
