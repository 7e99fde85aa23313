// vsgrasp-camera: publishes frames from a V4L2 device, a video file or an image
// folder on CAMERA_IMAGE (the channel and type the simulator's camera uses),
// with the intrinsics of --camera on CAMERA_INFO, so the pipeline runs on a real
// camera unchanged.
//
// --rt-priority P raises every thread (the capture backend's included) to
// SCHED_FIFO P with memory locked as touched, as the other processes do. The
// default is 0, normal scheduling: a device delivers at its own pace and a
// frame's conversion and publishing are short, so nothing measured asks for
// more; on a loaded robot computer, where the frames leave late, place it
// among the pipeline's priorities (tools/latency/README.md, "Real-time
// scheduling").

#include <time.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/io/camera_file.h"
#include "common/io/cli.h"
#include "common/io/image_message.h"
#include "common/runtime/realtime.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "tools/camera/frame_source.h"
#include "vsgrasp_lcm/camera_info_t.hpp"

namespace {

constexpr char kUsage[] =
    "usage: vsgrasp-camera (--device DEV | --video FILE | --folder DIR) [options]\n"
    "  --camera FILE   intrinsics to publish on CAMERA_INFO (OpenCV YAML); without it\n"
    "                  no CAMERA_INFO is published and consumers use their own file\n"
    "  --rate HZ       publishing rate for a folder (default 30) or a file (default:\n"
    "                  the file's own); a device delivers at its own rate\n"
    "  --size WxH      size requested from a device (default 640x480)\n"
    "  --loop          start a folder or file over at its end\n"
    "  --count N       stop after N published frames\n"
    "  --rt-priority P SCHED_FIFO P for every thread, memory locked (default 0: normal\n"
    "                  scheduling)\n";

using vsgrasp::cli::CliError;

void SleepUntil(const timespec& t) {
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR &&
         !vsgrasp::runtime::StopRequested()) {
  }
}

timespec AddSeconds(timespec t, double s) {
  const long long ns = t.tv_nsec + static_cast<long long>(s * 1e9);
  t.tv_sec += static_cast<time_t>(ns / 1000000000);
  t.tv_nsec = static_cast<long>(ns % 1000000000);
  return t;
}

vsgrasp_lcm::camera_info_t InfoMessage(const vsgrasp::CameraModel& camera, const std::string& id) {
  vsgrasp_lcm::camera_info_t info{};
  info.camera_id = id;
  info.width = camera.width;
  info.height = camera.height;
  for (int i = 0; i < 9; ++i) info.K[i] = camera.K(i / 3, i % 3);
  info.num_distortion = static_cast<int8_t>(camera.distortion.total());
  for (int i = 0; i < info.num_distortion; ++i) {
    info.distortion.push_back(camera.distortion.at<double>(i));
  }
  return info;
}

int Run(int argc, char** argv) {
  std::string device, video, folder, camera_file;
  double rate_hz = 0;
  int width = 640, height = 480;
  long long count = -1;
  bool loop = false;
  int rt_priority = 0;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--device") {
      device = args.Value();
    } else if (a == "--video") {
      video = args.Value();
    } else if (a == "--folder") {
      folder = args.Value();
    } else if (a == "--camera") {
      camera_file = args.Value();
    } else if (a == "--rate") {
      rate_hz = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--rate");
      if (rate_hz <= 0 || rate_hz > 1000) throw CliError("--rate must be in (0, 1000]");
    } else if (a == "--size") {
      const std::string v = args.Value();
      if (std::sscanf(v.c_str(), "%dx%d", &width, &height) != 2 || width <= 0 || height <= 0) {
        throw CliError("--size: expected WxH, e.g. 640x480");
      }
    } else if (a == "--loop") {
      loop = true;
    } else if (a == "--rt-priority") {
      rt_priority = vsgrasp::cli::ParseRtPriority(args.Value());
    } else if (a == "--count") {
      count = static_cast<long long>(vsgrasp::cli::ParseFiniteDouble(args.Value(), "--count"));
    } else {
      throw CliError("unknown argument '" + a + "' (see --help)");
    }
  }
  if ((!device.empty()) + (!video.empty()) + (!folder.empty()) != 1) {
    throw CliError("give exactly one of --device, --video, --folder (see --help)");
  }

  vsgrasp::CameraModel camera;
  const bool have_camera = !camera_file.empty();
  try {
    if (have_camera) camera = vsgrasp::LoadCameraFile(camera_file);
  } catch (const std::runtime_error& e) {
    throw CliError(e.what());
  }

  std::unique_ptr<vsgrasp::FrameSource> source;
  try {
    if (!device.empty())
      source = vsgrasp::OpenDeviceSource(device, width, height, rate_hz > 0 ? rate_hz : 30);
    if (!video.empty()) source = vsgrasp::OpenVideoFileSource(video, loop);
    if (!folder.empty()) source = vsgrasp::OpenFolderSource(folder, loop);
  } catch (const std::runtime_error& e) {
    throw CliError(e.what());
  }
  if (rate_hz <= 0) rate_hz = source->SuggestedRateHz() > 0 ? source->SuggestedRateHz() : 30.0;
  if (!have_camera) {
    std::fprintf(stderr,
                 "vsgrasp-camera: warning: no --camera file; CAMERA_INFO is not published\n");
  }

  vsgrasp::runtime::InstallStopHandlers();
  auto lcm = vsgrasp::runtime::OpenLcm();
  // After the source is open, so that the threads its backend started are raised too.
  vsgrasp::runtime::RealtimeRequest realtime;
  realtime.priority = rt_priority;
  realtime.threads = vsgrasp::runtime::ThreadScope::kProcess;
  realtime.memory = vsgrasp::runtime::MemoryLock::kOnFault;
  vsgrasp::runtime::EnterRealtimeOrWarn(realtime, "vsgrasp-camera");
  vsgrasp::runtime::HeartbeatPublisher heartbeat(lcm.get(), "CAMERA");
  heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
  const auto info = InfoMessage(camera, source->Id());
  int64_t next_info_utime = 0;

  vsgrasp_lcm::image_t msg{};
  cv::Mat frame;
  std::string error;
  long long published = 0, seq = 0;
  timespec deadline;
  clock_gettime(CLOCK_MONOTONIC, &deadline);
  int exit_code = 0;
  while (!vsgrasp::runtime::StopRequested() && (count < 0 || published < count)) {
    if (!source->SelfPaced()) {
      SleepUntil(deadline);
      deadline = AddSeconds(deadline, 1.0 / rate_hz);
    }
    error.clear();
    const auto result = source->Next(&frame, &error);
    const int64_t capture_utime = vsgrasp::runtime::WallUtime();
    if (result == vsgrasp::FrameSource::Result::kEnd) {
      if (!error.empty()) {
        std::fprintf(stderr, "vsgrasp-camera: error: %s\n", error.c_str());
        exit_code = 1;
      }
      break;
    }
    ++seq;  // a skipped frame leaves a gap in seq, as a dropped frame does
    if (result == vsgrasp::FrameSource::Result::kSkipped) {
      std::fprintf(stderr, "vsgrasp-camera: error: %s; skipped\n", error.c_str());
      heartbeat.CountError();
      continue;
    }
    if (have_camera && (frame.cols != camera.width || frame.rows != camera.height)) {
      std::fprintf(stderr, "vsgrasp-camera: error: frame is %dx%d but %s is for %dx%d; skipped\n",
                   frame.cols, frame.rows, camera_file.c_str(), camera.width, camera.height);
      heartbeat.CountError();
      continue;
    }
    if (!vsgrasp::ToImageMessage(frame, capture_utime, seq, source->Id(), &msg, &error)) {
      std::fprintf(stderr, "vsgrasp-camera: error: %s; skipped\n", error.c_str());
      heartbeat.CountError();
      continue;
    }
    lcm->publish(vsgrasp::channels::kCameraImage, &msg);
    ++published;
    if (have_camera && capture_utime >= next_info_utime) {
      auto stamped = info;
      stamped.utime = capture_utime;
      lcm->publish(vsgrasp::channels::kCameraInfo, &stamped);
      next_info_utime = capture_utime + 1000000;
    }
    heartbeat.SetLoopStats(rate_hz, 0);
    heartbeat.Tick(capture_utime);
  }
  heartbeat.SetState(vsgrasp_lcm::heartbeat_t::STATE_STOPPING);
  heartbeat.Tick(vsgrasp::runtime::WallUtime(), true);
  std::fprintf(stderr, "vsgrasp-camera: published %lld frame(s)\n", published);
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) { return vsgrasp::cli::RunCli("vsgrasp-camera", Run, argc, argv); }
