// vsgrasp-video: a video of a recorded simulated episode, replayed kinematically in
// the simulator's world (tools/video/replay.h): the eye-in-hand camera re-rendered
// from the logged state beside an outside view that follows the robot, with a
// caption (time, controller phase, gripper opening, held object).
//
//   vsgrasp-video LOG --out FILE.avi|FILE.mp4 [--fps N] [--speed X] [--start S]
//                 [--duration S] [--still PNG [--still-at S]] [--scene FILE]
//
// Prints one JSON line: {"out", "frames", "width", "height", "fps", "speed",
// "log_duration_s", "still", "camera_mismatch_mm_max", "camera_mismatch_deg_max",
// "frame_ms_p50"}. Bad arguments or a log it cannot replay: one line, exit 2.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "tools/video/episode_renderer.h"
#include "tools/video/replay.h"

namespace {

using vsgrasp::cli::CliError;
namespace video = vsgrasp::video;

constexpr char kUsage[] =
    "usage: vsgrasp-video LOG [--out FILE.avi|FILE.mp4] [options]\n"
    "  --out FILE      the video: .avi (Motion JPEG) or .mp4 (MPEG-4 part 2)\n"
    "  --fps N         video frame rate (default 15)\n"
    "  --speed X       simulated seconds per video second (default 1)\n"
    "  --start S       seconds after the log's first ground truth (default 0)\n"
    "  --duration S    seconds to show (default: to the end of the log)\n"
    "  --still PNG     also write one frame as a PNG, at --still-at S (default: --start)\n"
    "  --scene FILE    the MJCF scene the episode ran in (default: the simulator's home.xml)\n"
    "At least one of --out and --still.\n";

struct Options {
  std::string log, out, still, scene;
  double fps = 15, speed = 1, start_s = 0, duration_s = -1, still_at_s = -1;
};

double Positive(const std::string& text, const std::string& what) {
  const double v = vsgrasp::cli::ParseFiniteDouble(text, what);
  if (v <= 0) throw CliError(what + " must be > 0");
  return v;
}

Options Parse(int argc, char** argv) {
  Options o;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--out") {
      o.out = args.Value();
    } else if (a == "--fps") {
      o.fps = Positive(args.Value(), "--fps");
      if (o.fps > 120) throw CliError("--fps must be at most 120");
    } else if (a == "--speed") {
      o.speed = Positive(args.Value(), "--speed");
    } else if (a == "--start") {
      o.start_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--start");
      if (o.start_s < 0) throw CliError("--start must be >= 0");
    } else if (a == "--duration") {
      o.duration_s = Positive(args.Value(), "--duration");
    } else if (a == "--still") {
      o.still = args.Value();
    } else if (a == "--still-at") {
      o.still_at_s = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--still-at");
      if (o.still_at_s < 0) throw CliError("--still-at must be >= 0");
    } else if (a == "--scene") {
      o.scene = args.Value();
    } else if (!a.empty() && a[0] == '-') {
      throw CliError("unknown option " + a + " (see --help)");
    } else if (o.log.empty()) {
      o.log = a;
    } else {
      throw CliError("one LOG only (got " + o.log + " and " + a + ")");
    }
  }
  if (o.log.empty()) throw CliError("no LOG given (see --help)");
  if (o.out.empty() && o.still.empty())
    throw CliError("nothing to write: give --out FILE and/or --still PNG");
  if (o.scene.empty()) o.scene = vsgrasp::sim::World::DefaultSceneFile();
  return o;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Motion JPEG in AVI and MPEG-4 part 2 in MP4: both written by Debian's OpenCV 4.6
// (FFmpeg backend) and played everywhere; H.264 needs an encoder Debian's OpenCV
// does not always find.
int FourccFor(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (EndsWith(lower, ".avi")) return cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  if (EndsWith(lower, ".mp4")) return cv::VideoWriter::fourcc('m', 'p', '4', 'v');
  throw CliError("--out " + path + ": the name must end in .avi (Motion JPEG) or .mp4 (MPEG-4)");
}

std::string Caption(const video::ReplayState& s, double t_s) {
  char text[256];
  const std::string phase = s.servo != nullptr ? s.servo->phase_name : "(no SERVO_STATUS)";
  std::string held;
  for (const auto& o : s.ground_truth->objects) {
    if (o.held) held += (held.empty() ? "" : ",") + o.id;
  }
  std::snprintf(text, sizeof text, "t = %6.2f s   phase %-9s   gripper %3.0f mm   %s", t_s,
                phase.c_str(), 1000.0 * s.ground_truth->gripper_width_m,
                held.empty() ? "holding nothing" : ("holding " + held).c_str());
  return text;
}

int Main(int argc, char** argv) {
  const Options o = Parse(argc, argv);
  const int fourcc = o.out.empty() ? 0 : FourccFor(o.out);
  for (const std::string& file : {o.out, o.still}) {
    if (file.empty()) continue;
    const std::filesystem::path dir = std::filesystem::absolute(file).parent_path();
    if (!std::filesystem::is_directory(dir) || access(dir.c_str(), W_OK) != 0) {
      throw CliError("cannot open " + file + " for writing: " + dir.string() +
                     " is not a writable folder");
    }
  }
  video::EpisodeLog log;
  try {
    log = video::ReadEpisodeLog(o.log);
  } catch (const video::ReplayError& e) {
    throw CliError(e.what());
  }
  const double log_s = log.duration_s();
  if (o.start_s > log_s) {
    throw CliError("--start " + std::to_string(o.start_s) + " s is past the log's end (" +
                   std::to_string(log_s) + " s)");
  }
  const double span_s =
      o.duration_s > 0 ? std::min(o.duration_s, log_s - o.start_s) : log_s - o.start_s;
  const double still_at_s = o.still_at_s >= 0 ? o.still_at_s : o.start_s;
  if (!o.still.empty() && still_at_s > log_s) throw CliError("--still-at is past the log's end");

  std::unique_ptr<vsgrasp::sim::World> world;
  try {
    world = std::make_unique<vsgrasp::sim::World>(o.scene);
  } catch (const std::invalid_argument& e) {
    std::string message = e.what();  // MuJoCo's parser message spans lines
    std::replace(message.begin(), message.end(), '\n', ' ');
    throw CliError("--scene " + o.scene + ": " + message);
  }
  video::SceneReplayer replayer(world.get());
  video::EpisodeRenderer renderer(world.get());
  double mismatch_m = 0, mismatch_rad = 0;
  auto show = [&](double t_s, double dt_s, cv::Mat* frame) {
    const int64_t utime = log.start_utime + static_cast<int64_t>(std::llround(t_s * 1e6));
    const video::ReplayState state = video::StateAt(log, utime);
    try {
      replayer.Apply(state);
    } catch (const video::ReplayError& e) {
      throw CliError(o.log + ": " + e.what());
    }
    mismatch_m = std::max(mismatch_m, replayer.camera_mismatch_m());
    mismatch_rad = std::max(mismatch_rad, replayer.camera_mismatch_rad());
    renderer.Render(Caption(state, t_s), dt_s, frame);
  };

  cv::Mat frame;
  if (!o.still.empty()) {
    // Let the follow camera settle on the robot as it is at that moment.
    show(still_at_s, 0, &frame);
    if (!cv::imwrite(o.still, frame)) throw CliError("--still: cannot write " + o.still);
  }
  int64_t frames = 0;
  std::vector<double> frame_ms;
  if (!o.out.empty()) {
    const cv::Size size(renderer.width_px(), renderer.height_px());
    // FFmpeg first (both containers); OpenCV's own Motion JPEG writer otherwise
    // (.avi), for an OpenCV built without FFmpeg.
    cv::VideoWriter writer(o.out, cv::CAP_FFMPEG, fourcc, o.fps, size);
    if (!writer.isOpened() && fourcc == cv::VideoWriter::fourcc('M', 'J', 'P', 'G')) {
      writer.open(o.out, cv::CAP_OPENCV_MJPEG, fourcc, o.fps, size);
    }
    if (!writer.isOpened()) throw CliError("--out: OpenCV cannot open " + o.out + " for writing");
    const double step_s = o.speed / o.fps;
    const int64_t n = static_cast<int64_t>(std::floor(span_s / step_s + 1e-9)) + 1;
    for (int64_t k = 0; k < n; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      show(o.start_s + k * step_s, k == 0 ? 0 : step_s, &frame);
      writer.write(frame);
      frame_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      ++frames;
    }
    writer.release();
  }
  // vsgrasp-sim logs the poses and the joints of one instant, so the replayed
  // camera matches the logged one to rounding; a log whose poses lag its joints
  // by one 2 ms physics step is off by that step's camera motion (up to 1.7 mm /
  // 0.30 deg in the demo's episode). Beyond 1 cm or 1 deg the scene differs.
  if (mismatch_m > 0.01 || mismatch_rad > 1.0 * M_PI / 180) {
    std::fprintf(stderr,
                 "vsgrasp-video: warning: the replayed camera is up to %.1f mm / %.2f deg from the "
                 "logged one "
                 "(was the episode run in another scene than %s?)\n",
                 1000 * mismatch_m, mismatch_rad * 180 / M_PI, o.scene.c_str());
  }
  nlohmann::json j;
  j["out"] = o.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.out);
  j["frames"] = frames;
  j["width"] = renderer.width_px();
  j["height"] = renderer.height_px();
  j["fps"] = o.fps;
  j["speed"] = o.speed;
  j["log_duration_s"] = log_s;
  j["still"] = o.still.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.still);
  j["camera_mismatch_mm_max"] = 1000 * mismatch_m;
  j["camera_mismatch_deg_max"] = mismatch_rad * 180 / M_PI;
  if (!frame_ms.empty()) {
    std::nth_element(frame_ms.begin(), frame_ms.begin() + frame_ms.size() / 2, frame_ms.end());
    j["frame_ms_p50"] = frame_ms[frame_ms.size() / 2];
  } else {
    j["frame_ms_p50"] = nullptr;
  }
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-video", Main, argc, argv); }
