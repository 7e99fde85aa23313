// The vsgrasp-perception loop run in process on LCM memq:// (perception_process.h).
//
// On the simulated clock the test plays vsgrasp-sim --fast --sync PERCEPTION
// from its SIM_CLOCK_ACK handler: each acknowledgement of tick N publishes
// what the simulator would before SIM_CLOCK N + 1 (a frame every 33 ticks,
// the test's camera infos and malformed inputs), then the tick. Everything
// then runs on the loop's thread in a fixed order, so the checks are exact: a
// frame's detections are out before the acknowledgement of the tick after
// it, stamped with the simulated time; malformed images and camera infos are
// counted one by one; the newest frame wins and the skipped one is counted.
// On the wall clock: a frame gives its detection, and Stop() from another
// thread ends the loop.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/image_message.h"
#include "lcmtypes/channels.h"
#include "perception/perception_process.h"
#include "tests/common/runtime/run_with_watchdog.h"
#include "tests/perception/scene_with_mark.h"
#include "vsgrasp_lcm/camera_info_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/image_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"
#include "vsgrasp_lcm/sim_clock_t.hpp"

namespace vsgrasp {
namespace {

namespace ch = channels;
using vsgrasp_lcm::heartbeat_t;
using vsgrasp_lcm::mark_detections_t;

using test::kScenePayload;
using test::SceneWithMark;

vsgrasp_lcm::camera_info_t Info(double fx = 816.09924) {
  const CameraModel ref = ReferenceCamera();
  vsgrasp_lcm::camera_info_t info{};
  info.width = ref.width;
  info.height = ref.height;
  for (int i = 0; i < 9; ++i) info.K[i] = ref.K(i / 3, i % 3);
  info.K[0] = fx;
  return info;
}

vsgrasp_lcm::image_t Image(const cv::Mat& bgr, int64_t utime, int64_t seq) {
  vsgrasp_lcm::image_t msg{};
  std::string error;
  EXPECT_TRUE(ToImageMessage(bgr, utime, seq, "test", &msg, &error)) << error;
  return msg;
}

// What the process publishes, in order; read from other threads under the mutex.
struct Listener {
  explicit Listener(lcm::LCM* lcm) {
    lcm->subscribe(ch::kMarkDetections, &Listener::OnDetections, this);
    lcm->subscribe("HEARTBEAT_PERCEPTION", &Listener::OnHeartbeat, this);
    lcm->subscribe(ch::kSimClockAck, &Listener::OnAck, this);
  }
  void OnDetections(const lcm::ReceiveBuffer*, const std::string& c, const mark_detections_t* m) {
    std::lock_guard<std::mutex> lock(mutex);
    detections.push_back(*m);
    order.push_back(c + " " + std::to_string(m->image_seq));
  }
  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&, const heartbeat_t* m) {
    std::lock_guard<std::mutex> lock(mutex);
    heartbeats.push_back(*m);
  }
  void OnAck(const lcm::ReceiveBuffer*, const std::string& c,
             const vsgrasp_lcm::sim_clock_ack_t* m) {
    if (m->process != "PERCEPTION") return;
    std::lock_guard<std::mutex> lock(mutex);
    acks.push_back(m->tick);
    order.push_back(c + " " + std::to_string(m->tick));
  }
  size_t detection_count() {
    std::lock_guard<std::mutex> lock(mutex);
    return detections.size();
  }
  std::mutex mutex;
  std::vector<mark_detections_t> detections;
  std::vector<heartbeat_t> heartbeats;
  std::vector<int64_t> acks;
  std::vector<std::string> order;
};

// Plays vsgrasp-sim --fast --sync PERCEPTION with 1 ms ticks up to last_tick
// (see the file's comment); done() after the last tick's acknowledgement.
// When before_tick(N) returns true, SIM_CLOCK N follows 50 ms later, from
// another thread, as a tick may come well after its frame on a real bus: the
// frame must wait for it.
class SimDriver {
 public:
  SimDriver(lcm::LCM* lcm, int64_t last_tick, std::function<bool(int64_t)> before_tick,
            std::function<void()> done)
      : lcm_(lcm),
        last_tick_(last_tick),
        before_tick_(std::move(before_tick)),
        done_(std::move(done)) {
    lcm_->subscribe(ch::kSimClockAck, &SimDriver::OnAck, this);
  }
  ~SimDriver() {
    for (std::thread& t : late_ticks_) t.join();
  }
  void Start() { Tick(0); }

 private:
  void Tick(int64_t n) {
    const bool late = before_tick_(n);
    vsgrasp_lcm::sim_clock_t c{};
    c.utime = n * 1000;
    c.tick = n;
    if (!late) {
      lcm_->publish(ch::kSimClock, &c);
      return;
    }
    late_ticks_.emplace_back([this, c] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      lcm_->publish(ch::kSimClock, &c);
    });
  }
  void OnAck(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::sim_clock_ack_t* m) {
    if (m->process != "PERCEPTION" || m->tick != next_ack_) return;
    ++next_ack_;
    if (m->tick >= last_tick_) {
      done_();
      return;
    }
    Tick(m->tick + 1);
  }
  lcm::LCM* lcm_;
  int64_t last_tick_;
  std::function<bool(int64_t)> before_tick_;
  std::function<void()> done_;
  int64_t next_ack_ = 0;
  std::vector<std::thread> late_ticks_;
};

struct SimRun {
  std::unique_ptr<lcm::LCM> lcm = std::make_unique<lcm::LCM>("memq://");
  Listener listener{lcm.get()};
  PerceptionRunSummary summary;
};

void RunLockstep(SimRun* run, PerceptionProcessOptions options, int64_t last_tick,
                 std::function<bool(int64_t)> before_tick) {
  options.sim_clock = true;
  PerceptionProcess process(options, run->lcm.get());
  SimDriver driver(run->lcm.get(), last_tick, std::move(before_tick),
                   [&process] { process.Stop(); });
  driver.Start();
  const auto watched = test::RunWithWatchdog(&process, run->lcm.get(), std::chrono::seconds(120));
  run->summary = watched.summary;
  EXPECT_FALSE(watched.timed_out) << "the lockstep stalled";
}

// Every tick acknowledged once; a frame published before tick N is processed
// before tick N's acknowledgement, its detections stamped with simulated time
// (receive at the tick before, publication at tick N); heartbeats at 5 Hz of
// simulated time.
TEST(PerceptionProcessSimClock, AFrameIsProcessedBeforeTheNextTickIsAcknowledged) {
  SimRun run;
  lcm::LCM* lcm = run.lcm.get();
  const cv::Mat scene = SceneWithMark();
  PerceptionProcessOptions o;
  o.camera = ReferenceCamera();
  RunLockstep(&run, o, 400, [&](int64_t tick) {
    if (tick % 100 != 50) return false;
    // Captured at tick - 1, as the simulator stamps a frame of the previous tick.
    const vsgrasp_lcm::image_t img = Image(scene, (tick - 1) * 1000, tick / 100);
    lcm->publish(ch::kCameraImage, &img);
    return true;  // the tick comes late: the frame waits for it
  });
  const Listener& l = run.listener;
  ASSERT_EQ(l.acks.size(), 401u);
  for (size_t i = 0; i < l.acks.size(); ++i) EXPECT_EQ(l.acks[i], static_cast<int64_t>(i));
  ASSERT_EQ(l.detections.size(), 4u);
  for (size_t k = 0; k < l.detections.size(); ++k) {
    const mark_detections_t& d = l.detections[k];
    const int64_t tick = 100 * static_cast<int64_t>(k) + 50;
    EXPECT_EQ(d.image_seq, static_cast<int64_t>(k));
    EXPECT_EQ(d.image_utime, (tick - 1) * 1000);
    EXPECT_EQ(d.receive_utime, (tick - 1) * 1000) << "received before SIM_CLOCK " << tick;
    EXPECT_EQ(d.utime, tick * 1000) << "published once SIM_CLOCK " << tick << " was handled";
    EXPECT_EQ(d.frames_skipped, 0);
    EXPECT_EQ(d.width, 640);
    EXPECT_EQ(d.height, 480);
    ASSERT_EQ(d.num_marks, 1);
    EXPECT_TRUE(d.marks[0].payload.valid);
    EXPECT_EQ(d.marks[0].payload.raw, kScenePayload);
  }
  // The detections of the frame before tick 50 come just before ack 50.
  for (size_t i = 0; i + 1 < l.order.size(); ++i) {
    if (l.order[i] == std::string(ch::kMarkDetections) + " 0") {
      EXPECT_EQ(l.order[i + 1], std::string(ch::kSimClockAck) + " 50");
      EXPECT_EQ(l.order[i - 1], std::string(ch::kSimClockAck) + " 49");
    }
  }
  EXPECT_EQ(run.summary.exit_code, 0);
  EXPECT_EQ(run.summary.frames_published, 4);
  EXPECT_EQ(run.summary.frames_skipped, 0);
  EXPECT_EQ(run.summary.errors, 0);
  ASSERT_EQ(l.heartbeats.size(), 4u);  // 0, 200 and 400 ms, then STOPPING
  EXPECT_EQ(l.heartbeats[0].utime, 0);
  EXPECT_EQ(l.heartbeats[1].utime, 200000);
  EXPECT_EQ(l.heartbeats[2].utime, 400000);
  EXPECT_EQ(l.heartbeats[2].state, heartbeat_t::STATE_RUNNING);
  EXPECT_EQ(l.heartbeats[3].state, heartbeat_t::STATE_STOPPING);
  EXPECT_EQ(l.heartbeats[3].process, "PERCEPTION");
}

// Without intrinsics a frame is skipped with an error (DEGRADED); malformed
// camera infos and images are counted one by one and change nothing; the
// process goes on and detects the next good frame.
TEST(PerceptionProcessSimClock, MalformedInputsAreCountedAndSkipped) {
  SimRun run;
  lcm::LCM* lcm = run.lcm.get();
  const cv::Mat scene = SceneWithMark();
  vsgrasp_lcm::image_t bad = Image(scene, 5, 2);
  RunLockstep(&run, PerceptionProcessOptions{}, 1000, [&](int64_t tick) {
    const int64_t utime = (tick - 1) * 1000;
    switch (tick) {
      case 10: {  // no intrinsics yet: counted, DEGRADED
        const vsgrasp_lcm::image_t img = Image(scene, utime, 1);
        lcm->publish(ch::kCameraImage, &img);
        break;
      }
      case 100: {  // NaN focal length: ignored, counted
        const vsgrasp_lcm::camera_info_t info = Info(std::nan(""));
        lcm->publish(ch::kCameraInfo, &info);
        break;
      }
      case 150: {
        const vsgrasp_lcm::camera_info_t info = Info();
        lcm->publish(ch::kCameraInfo, &info);
        break;
      }
      case 210: {  // a height the data cannot fill
        auto msg = bad;
        msg.height = 600;
        lcm->publish(ch::kCameraImage, &msg);
        break;
      }
      case 310: {  // a stride shorter than a row
        auto msg = bad;
        msg.stride = 100;
        lcm->publish(ch::kCameraImage, &msg);
        break;
      }
      case 410: {  // an unknown pixel format
        auto msg = bad;
        msg.pixel_format = 99;
        lcm->publish(ch::kCameraImage, &msg);
        break;
      }
      case 510: {  // not the intrinsics' size
        const vsgrasp_lcm::image_t img =
            Image(cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 0, 0)), utime, 3);
        lcm->publish(ch::kCameraImage, &img);
        break;
      }
      case 610: {  // bytes that are no image_t: the camera_id length runs past the end
        std::vector<uint8_t> bytes(static_cast<size_t>(bad.getEncodedSize()));
        bad.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
        bytes[24] = 0x7f;
        lcm->publish(ch::kCameraImage, bytes.data(), static_cast<unsigned>(bytes.size()));
        break;
      }
      case 710: {
        const vsgrasp_lcm::image_t img = Image(scene, utime, 4);
        lcm->publish(ch::kCameraImage, &img);
        break;
      }
      default:
        break;
    }
    return false;
  });
  const Listener& l = run.listener;
  EXPECT_EQ(run.summary.errors, 7);
  EXPECT_EQ(l.acks.size(), 1001u);
  ASSERT_EQ(l.detections.size(), 1u);
  EXPECT_EQ(l.detections[0].image_seq, 4);
  EXPECT_EQ(l.detections[0].utime, 710000);
  ASSERT_EQ(l.detections[0].num_marks, 1);
  EXPECT_EQ(l.detections[0].marks[0].payload.raw, kScenePayload);
  // The heartbeats say DEGRADED while there were no intrinsics, and count the
  // errors as they came: the frame and the camera info by 200 ms, two images
  // by 400 ms, ...
  ASSERT_EQ(l.heartbeats.size(), 7u);
  EXPECT_EQ(l.heartbeats[1].state, heartbeat_t::STATE_DEGRADED);
  EXPECT_EQ(l.heartbeats[1].message, "waiting for intrinsics");
  const int64_t errors_at[6] = {0, 2, 4, 6, 7, 7};  // at 0, 200, ..., 1000 ms
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(l.heartbeats[i].errors, errors_at[i]) << "heartbeat at " << l.heartbeats[i].utime;
  EXPECT_EQ(l.heartbeats[5].state, heartbeat_t::STATE_RUNNING)
      << "a good frame was processed since";
  EXPECT_EQ(l.heartbeats.back().errors, 7);
  EXPECT_EQ(l.heartbeats.back().state, heartbeat_t::STATE_STOPPING);
}

// Two frames before one tick: the older is dropped unprocessed and counted in
// the next detections' frames_skipped; an RGB8 frame with padded rows, read in
// place, gives exactly the detection of the same scene sent as BGR8.
TEST(PerceptionProcessSimClock, TheNewestFrameWinsAndRgbIsReadInPlace) {
  SimRun run;
  lcm::LCM* lcm = run.lcm.get();
  const cv::Mat bgr = SceneWithMark();
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  vsgrasp_lcm::image_t padded{};
  padded.utime = 149000;
  padded.seq = 3;
  padded.camera_id = "test";
  padded.width = rgb.cols;
  padded.height = rgb.rows;
  padded.stride = rgb.cols * 3 + 7;
  padded.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
  padded.data.assign(static_cast<size_t>(padded.stride) * padded.height, 0xee);
  for (int r = 0; r < rgb.rows; ++r) {
    std::memcpy(&padded.data[static_cast<size_t>(r) * padded.stride], rgb.ptr(r),
                static_cast<size_t>(rgb.cols) * 3);
  }
  padded.size = static_cast<int32_t>(padded.data.size());
  PerceptionProcessOptions o;
  o.camera = ReferenceCamera();
  RunLockstep(&run, o, 200, [&](int64_t tick) {
    if (tick == 50) {
      const vsgrasp_lcm::image_t a =
          Image(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0)), 48000, 1);
      const vsgrasp_lcm::image_t b = Image(bgr, 49000, 2);
      lcm->publish(ch::kCameraImage, &a);
      lcm->publish(ch::kCameraImage, &b);
    }
    if (tick == 150) lcm->publish(ch::kCameraImage, &padded);
    return false;
  });
  const Listener& l = run.listener;
  ASSERT_EQ(l.detections.size(), 2u);
  EXPECT_EQ(l.detections[0].image_seq, 2);
  EXPECT_EQ(l.detections[0].frames_skipped, 1);
  EXPECT_EQ(l.detections[1].image_seq, 3);
  EXPECT_EQ(l.detections[1].frames_skipped, 0);
  EXPECT_EQ(run.summary.frames_skipped, 1);
  EXPECT_EQ(run.summary.frames_published, 2);
  ASSERT_EQ(l.detections[0].num_marks, 1);
  ASSERT_EQ(l.detections[1].num_marks, 1);
  const auto& a = l.detections[0].marks[0];
  const auto& b = l.detections[1].marks[0];
  EXPECT_EQ(b.payload.raw, kScenePayload);
  EXPECT_EQ(a.center_px[0], b.center_px[0]);
  EXPECT_EQ(a.center_px[1], b.center_px[1]);
  EXPECT_EQ(a.m00_px, b.m00_px);
  EXPECT_EQ(a.num_points, b.num_points);
}

// The wall clock: frames are processed as they come (no tick to wait for,
// nothing acknowledged), and Stop() from another thread ends the loop.
TEST(PerceptionProcessWallClock, DetectsAFrameAndStopsWhenAsked) {
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  Listener listener(lcm.get());
  PerceptionProcessOptions o;  // no --camera: CAMERA_INFO brings the intrinsics
  PerceptionProcess process(o, lcm.get());
  PerceptionRunSummary summary;
  std::atomic<bool> done{false};
  std::thread loop([&] {
    summary = process.Run();
    done = true;
  });
  const vsgrasp_lcm::camera_info_t info = Info();
  lcm->publish(ch::kCameraInfo, &info);
  const vsgrasp_lcm::image_t img = Image(SceneWithMark(), 1004, 4);
  lcm->publish(ch::kCameraImage, &img);
  for (int i = 0; i < 400 && listener.detection_count() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  process.Stop();
  for (int i = 0; i < 200 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(done) << "Stop() did not end the loop within 10 s";
  loop.join();
  while (lcm->handleTimeout(0) > 0) {
  }
  ASSERT_EQ(listener.detections.size(), 1u);
  const mark_detections_t& d = listener.detections[0];
  EXPECT_EQ(d.image_seq, 4);
  EXPECT_EQ(d.image_utime, 1004);
  EXPECT_GE(d.utime, d.receive_utime);
  EXPECT_GT(d.process_ms, 0.0);
  ASSERT_EQ(d.num_marks, 1);
  EXPECT_EQ(d.marks[0].payload.raw, kScenePayload);
  EXPECT_TRUE(listener.acks.empty());
  EXPECT_EQ(summary.exit_code, 0);
  EXPECT_EQ(summary.frames_published, 1);
  EXPECT_EQ(summary.errors, 0);
  ASSERT_FALSE(listener.heartbeats.empty());
  EXPECT_EQ(listener.heartbeats.front().state, heartbeat_t::STATE_RUNNING);
  EXPECT_EQ(listener.heartbeats.back().state, heartbeat_t::STATE_STOPPING);
}

}  // namespace
}  // namespace vsgrasp
