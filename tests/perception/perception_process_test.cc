// vsgrasp-perception end to end over LCM: a frame with a mark gives its
// detection with the decoded payload and identified points; malformed images
// and camera infos are logged, counted in the heartbeat and survived; stale
// frames are dropped rather than queued.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>

#include "common/io/camera_file.h"
#include "common/io/image_message.h"
#include "perception/detection_message.h"
#include "tests/perception/scene_with_mark.h"
#include "tests/tools/private_lcm_url.h"
#include "tests/tools/run_command.h"
#include "vsgrasp_lcm/camera_info_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"

namespace vsgrasp {
namespace {

using test::kScenePayload;
using test::SceneWithMark;

class Listener {
 public:
  void OnDetections(const lcm::ReceiveBuffer*, const std::string&,
                    const vsgrasp_lcm::mark_detections_t* m) {
    detections.push_back(*m);
  }
  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::heartbeat_t* m) {
    last_heartbeat = *m;
    ++heartbeats;
  }
  std::vector<vsgrasp_lcm::mark_detections_t> detections;
  vsgrasp_lcm::heartbeat_t last_heartbeat{};
  int heartbeats = 0;
};

class PerceptionProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // A bus of its own: ctest -j runs this fixture's tests side by side.
    url_ = test::PrivateUdpmUrl(42000, "ttl=0&recv_buf_size=4194304");
    lcm_ = std::make_unique<lcm::LCM>(url_);
    ASSERT_TRUE(lcm_->good());
    lcm_->subscribe("MARK_DETECTIONS", &Listener::OnDetections, &listener_);
    lcm_->subscribe("HEARTBEAT_PERCEPTION", &Listener::OnHeartbeat, &listener_);
    const std::string cmd = "LCM_DEFAULT_URL='" + url_ + "' " + VSGRASP_BIN_DIR +
                            "/vsgrasp-perception 2>/tmp/vsgrasp_perception_test.err & echo $!";
    FILE* p = popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    ASSERT_EQ(fscanf(p, "%d", &pid_), 1);
    pclose(p);
    WaitFor([&] { return listener_.heartbeats > 0; }, 10);
    ASSERT_GT(listener_.heartbeats, 0) << "vsgrasp-perception sent no heartbeat";
  }
  void TearDown() override {
    if (pid_ > 0) kill(pid_, SIGTERM);
  }

  template <typename F>
  void WaitFor(F done, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (!done() && std::chrono::steady_clock::now() < end) lcm_->handleTimeout(50);
  }

  void PublishInfo(int width = 640, double fx = 816.09924) {
    const CameraModel ref = ReferenceCamera();
    vsgrasp_lcm::camera_info_t info{};
    info.width = width;
    info.height = 480;
    for (int i = 0; i < 9; ++i) info.K[i] = ref.K(i / 3, i % 3);
    info.K[0] = fx;
    lcm_->publish("CAMERA_INFO", &info);
  }

  void PublishImage(const cv::Mat& img, int64_t seq) {
    vsgrasp_lcm::image_t msg{};
    std::string error;
    ASSERT_TRUE(ToImageMessage(img, 1000 + seq, seq, "test", &msg, &error));
    lcm_->publish("CAMERA_IMAGE", &msg);
  }

  std::string url_;
  std::unique_ptr<lcm::LCM> lcm_;
  Listener listener_;
  int pid_ = -1;
};

TEST_F(PerceptionProcessTest, DetectsTheMarkAndSurvivesMalformedInput) {
  // Before any intrinsics: the frame is skipped, not normalized with a guess.
  PublishImage(SceneWithMark(), 1);
  WaitFor([&] { return listener_.last_heartbeat.errors >= 1; }, 5);
  EXPECT_GE(listener_.last_heartbeat.errors, 1);
  EXPECT_TRUE(listener_.detections.empty());

  {
    const int64_t before = listener_.last_heartbeat.errors;
    PublishInfo(640, std::nan(""));  // malformed: ignored and counted
    WaitFor([&] { return listener_.last_heartbeat.errors > before; }, 5);
    EXPECT_GT(listener_.last_heartbeat.errors, before);
  }
  PublishInfo();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  // Malformed images, one at a time (a burst would be dropped as stale before
  // it is looked at): wrong size field, unknown format, a size other than the
  // intrinsics'. Each is counted and the process goes on.
  auto expect_error_counted = [&](auto publish) {
    const int64_t before = listener_.last_heartbeat.errors;
    publish();
    WaitFor([&] { return listener_.last_heartbeat.errors > before; }, 5);
    EXPECT_GT(listener_.last_heartbeat.errors, before);
  };
  vsgrasp_lcm::image_t bad{};
  std::string error;
  ASSERT_TRUE(ToImageMessage(SceneWithMark(), 5, 2, "test", &bad, &error));
  // (The wire format ties `size` to the data length, so a short image is a
  // height the data cannot fill.)
  expect_error_counted([&] {
    auto msg = bad;
    msg.height = 600;
    lcm_->publish("CAMERA_IMAGE", &msg);
  });
  expect_error_counted([&] {
    auto msg = bad;
    msg.stride = 100;
    lcm_->publish("CAMERA_IMAGE", &msg);
  });
  expect_error_counted([&] {
    auto msg = bad;
    msg.pixel_format = 99;
    lcm_->publish("CAMERA_IMAGE", &msg);
  });
  expect_error_counted([&] { PublishImage(cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 0, 0)), 3); });
  EXPECT_TRUE(listener_.detections.empty());

  PublishImage(SceneWithMark(), 4);
  WaitFor([&] { return !listener_.detections.empty(); }, 10);
  ASSERT_EQ(listener_.detections.size(), 1u);
  const auto& d = listener_.detections[0];
  EXPECT_EQ(d.image_seq, 4);
  EXPECT_EQ(d.image_utime, 1004);
  EXPECT_GT(d.process_ms, 0.0);
  ASSERT_EQ(d.num_marks, 1);
  const auto& m = d.marks[0];
  EXPECT_TRUE(m.payload.valid) << m.payload.raw << " " << m.payload.error;
  EXPECT_EQ(m.payload.raw, kScenePayload);
  EXPECT_EQ(m.payload.name, "Wb");
  EXPECT_EQ(m.payload.serial, '1');
  EXPECT_DOUBLE_EQ(m.payload.diameter_mm, 60.0);
  EXPECT_EQ(m.code_type, vsgrasp_lcm::mark_detection_t::CODE_QR);
  // The label is 200 px across the ring and centred at (200 + side/2, 120 + side/2).
  const double side = 68 * 200.0 / 60.0;
  EXPECT_NEAR(m.center_px[0], 200 + side / 2 - 0.5, 1.5);
  EXPECT_NEAR(m.center_px[1], 120 + side / 2 - 0.5, 1.5);
  EXPECT_GE(m.num_points, 4);

  EXPECT_EQ(kill(pid_, 0), 0) << "the process died";
}

TEST_F(PerceptionProcessTest, WorksOnTheNewestFrameAndCountsTheSkipped) {
  // Small frames (160x120, 57 KB), so a burst of 30 fits in the socket's
  // receive buffer and none is lost in transport: every frame must then be
  // either processed or counted as skipped.
  vsgrasp_lcm::camera_info_t info{};
  info.width = 160;
  info.height = 120;
  const double K[9] = {204, 0, 80, 0, 200, 60, 0, 0, 1};
  for (int i = 0; i < 9; ++i) info.K[i] = K[i];
  lcm_->publish("CAMERA_INFO", &info);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const cv::Mat frame(120, 160, CV_8UC3, cv::Scalar(90, 100, 110));
  // The process is stopped while the burst arrives, so all 30 frames wait in its
  // socket when it resumes, however fast it processes one (a burst published
  // while it runs may be processed frame by frame, which would make the test
  // flaky).
  ASSERT_EQ(kill(pid_, SIGSTOP), 0);
  for (int i = 1; i <= 30; ++i) PublishImage(frame, i);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(kill(pid_, SIGCONT), 0);
  WaitFor(
      [&] { return !listener_.detections.empty() && listener_.detections.back().image_seq == 30; },
      10);
  ASSERT_FALSE(listener_.detections.empty());
  EXPECT_EQ(listener_.detections.back().image_seq, 30);  // the newest is never dropped
  int processed = static_cast<int>(listener_.detections.size());
  int skipped = 0;
  for (const auto& d : listener_.detections) skipped += d.frames_skipped;
  EXPECT_EQ(processed + skipped, 30);  // every frame either processed or counted
  // Stale frames are dropped: the process drains what has arrived and works on
  // the newest (LCM's receive thread hands the queued frames over as they are
  // reassembled, so a drain may end early and a few more get processed).
  EXPECT_GT(skipped, 0) << processed << " processed";
}

// Frames are read in place from LCM's buffer (perception_process.cc, OnImage): an
// RGB8 frame with padded rows gives exactly the detection of the same scene
// sent as BGR8, and bytes that are no image_t are counted, not read.
TEST_F(PerceptionProcessTest, ReadsRgbAndPaddedRowsInPlace) {
  PublishInfo();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const cv::Mat bgr = SceneWithMark();
  PublishImage(bgr, 10);
  WaitFor([&] { return !listener_.detections.empty(); }, 10);
  ASSERT_EQ(listener_.detections.size(), 1u);

  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  vsgrasp_lcm::image_t msg{};
  msg.utime = 1011;
  msg.seq = 11;
  msg.camera_id = "test";
  msg.width = rgb.cols;
  msg.height = rgb.rows;
  msg.stride = rgb.cols * 3 + 7;  // padded rows
  msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
  msg.data.assign(static_cast<size_t>(msg.stride) * msg.height, 0xee);
  for (int r = 0; r < rgb.rows; ++r)
    std::memcpy(&msg.data[static_cast<size_t>(r) * msg.stride], rgb.ptr(r), rgb.cols * 3);
  msg.size = static_cast<int32_t>(msg.data.size());
  lcm_->publish("CAMERA_IMAGE", &msg);
  WaitFor([&] { return listener_.detections.size() >= 2; }, 10);
  ASSERT_EQ(listener_.detections.size(), 2u);
  const auto& a = listener_.detections[0];
  const auto& b = listener_.detections[1];
  EXPECT_EQ(b.image_seq, 11);
  EXPECT_EQ(b.image_utime, 1011);
  ASSERT_EQ(a.num_marks, 1);
  ASSERT_EQ(b.num_marks, 1);
  EXPECT_EQ(b.marks[0].payload.raw, kScenePayload);
  EXPECT_EQ(a.marks[0].center_px[0], b.marks[0].center_px[0]);
  EXPECT_EQ(a.marks[0].center_px[1], b.marks[0].center_px[1]);
  EXPECT_EQ(a.marks[0].m00_px, b.marks[0].m00_px);
  EXPECT_EQ(a.marks[0].num_points, b.marks[0].num_points);

  // An image_t whose camera_id length runs past the end: neither read in
  // place nor decodable; counted, and the process goes on.
  std::vector<uint8_t> bytes(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  bytes[24] = 0x7f;  // after the fingerprint, utime and seq: the string's length
  const int64_t before = listener_.last_heartbeat.errors;
  lcm_->publish("CAMERA_IMAGE", bytes.data(), static_cast<unsigned int>(bytes.size()));
  WaitFor([&] { return listener_.last_heartbeat.errors > before; }, 5);
  EXPECT_GT(listener_.last_heartbeat.errors, before);
  EXPECT_EQ(listener_.detections.size(), 2u);
  EXPECT_EQ(kill(pid_, 0), 0) << "the process died";
}

// --rt-priority: a whole number in [0, 99], and only on the wall clock (on
// SIM_CLOCK the simulator's --fast sets the pace, flat out).
TEST(PerceptionCli, RealTimePriorityArgumentsAreChecked) {
  const test::CommandResult sim_clock =
      test::RunTool("vsgrasp-perception", "--sim-clock --rt-priority 10");
  EXPECT_EQ(sim_clock.exit_code, 2);
  EXPECT_NE(sim_clock.err.find("--rt-priority needs the wall clock"), std::string::npos)
      << sim_clock.err;
  EXPECT_EQ(test::RunTool("vsgrasp-perception", "--rt-priority 100").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-perception", "--rt-priority 2.5").exit_code, 2);
}

}  // namespace
}  // namespace vsgrasp
