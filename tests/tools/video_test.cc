// vsgrasp-video: replay of a log written here with lcm::LogFile from a World whose
// robot and objects move (as vsgrasp-sim would log them), the video read back with
// cv::VideoCapture, and the CLI's errors on logs it cannot replay.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "common/runtime/pose.h"
#include "lcmtypes/channels.h"
#include "simulator/world.h"
#include "tests/tools/run_command.h"
#include "tools/video/episode_renderer.h"
#include "tools/video/replay.h"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp::video {
namespace {

namespace fs = std::filesystem;
using vsgrasp::test::RunTool;

class LogWriter {
 public:
  explicit LogWriter(const std::string& path) : file_(path, "w") { EXPECT_TRUE(file_.good()); }
  template <class Msg>
  void Write(const std::string& channel, const Msg& msg, int64_t utime) {
    std::vector<uint8_t> buf(msg.getEncodedSize());
    msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    WriteBytes(channel, buf, utime);
  }
  void WriteBytes(const std::string& channel, std::vector<uint8_t> bytes, int64_t utime) {
    lcm::LogEvent e;
    e.eventnum = n_++;
    e.timestamp = utime;
    e.channel = channel;
    e.datalen = static_cast<int32_t>(bytes.size());
    e.data = bytes.data();
    file_.writeEvent(&e);
  }

 private:
  lcm::LogFile file_;
  int64_t n_ = 0;
};

struct SyntheticOptions {
  double seconds = 2.0;
  bool ground_truth = true;
  bool arm = true;
  std::string rename_object;  // if set, the first object gets this id
};

constexpr int64_t kStartUtime = 1'700'000'000'000'000;

// The robot's state at t: the base drives and turns, the arm and gripper move, the
// bottle rises (as if carried). Logged at vsgrasp-sim's rates: ARM_STATUS 100 Hz,
// SIM_GROUND_TRUTH 50 Hz at the same ticks, SERVO_STATUS 100 Hz.
void Pose(sim::World* w, double t) {
  w->SetBasePose({0.25 * t, -0.1 * t, 0.4 * t});
  w->SetArmPositions({0.3 * std::sin(t), 0.5 + 0.2 * t, -0.4 + 0.1 * t, 0.2 * t});
  w->SetGripperWidth(0.02 + 0.02 * t);
  const Transform bottle = w->world_T_body_cm("bottle");
  w->SetBodyPose("bottle", bottle.translation() / 100.0 + Eigen::Vector3d(0, 0, 0.05 * t),
                 Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ())));
}

void WriteSyntheticLog(const std::string& path, const SyntheticOptions& o = {}) {
  // One world for every log (loading it renders the mark textures, about a second);
  // each tick sets all the state Pose() moves, so earlier logs leave nothing behind.
  static sim::World w(sim::World::DefaultSceneFile());
  static const Transform bottle0 = w.world_T_body_cm("bottle");
  std::map<std::string, std::string> ids;
  for (const sim::MarkInfo& m : w.marks()) ids[m.object_body] = m.payload_text.substr(0, 3);
  LogWriter log(path);
  const int ticks = static_cast<int>(std::lround(o.seconds * 100));
  for (int k = 0; k <= ticks; ++k) {
    const double t = k / 100.0;
    const int64_t utime = kStartUtime + k * 10'000;
    // Pose() moves the bottle relative to its start.
    w.SetBodyPose("bottle", bottle0.translation() / 100.0, Eigen::Quaterniond::Identity());
    Pose(&w, t);
    vsgrasp_lcm::arm_status_t arm{};
    arm.utime = utime;
    arm.seq = k;
    for (int i = 0; i < 4; ++i) {
      vsgrasp_lcm::arm_module_status_t m{};
      m.module_id = static_cast<int8_t>(i + 1);
      m.position_rad = w.ArmPosition(i);
      arm.modules.push_back(m);
    }
    arm.num_modules = 4;
    if (o.arm) log.Write(channels::kArmStatus, arm, utime);
    if (k % 2 == 0 && o.ground_truth) {
      vsgrasp_lcm::ground_truth_t gt{};
      gt.utime = utime;
      gt.world_T_base = runtime::PoseFromTransform(w.world_T_base_cm(), 100.0);
      gt.world_T_ee = runtime::PoseFromTransform(w.world_T_ee_cm(), 100.0);
      gt.world_T_camera = runtime::PoseFromTransform(w.world_T_cam_cm(), 100.0);
      gt.gripper_width_m = w.GripperWidth();
      for (const std::string& body : w.FreeBodies()) {
        vsgrasp_lcm::object_state_t obj{};
        obj.id = ids.count(body) ? ids[body] : body;
        if (gt.objects.empty() && !o.rename_object.empty()) obj.id = o.rename_object;
        obj.world_T_object = runtime::PoseFromTransform(w.world_T_object_bottom_cm(body), 100.0);
        obj.world_T_mark = obj.world_T_object;
        obj.held = body == "bottle";
        gt.objects.push_back(obj);
      }
      gt.num_objects = static_cast<int32_t>(gt.objects.size());
      log.Write(channels::kSimGroundTruth, gt, utime);
    }
    vsgrasp_lcm::servo_status_t s{};
    s.utime = utime;
    s.phase_name = t < 1.0 ? "SEARCH" : "APPROACH";
    s.phase = t < 1.0 ? 1 : 2;
    log.Write(channels::kServoStatus, s, utime);
  }
}

class VideoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vsgrasp_video_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(VideoTest, ReplaySetsTheLoggedState) {
  const std::string path = Path("episode.log");
  WriteSyntheticLog(path);
  const EpisodeLog log = ReadEpisodeLog(path);
  EXPECT_EQ(log.ground_truth.size(), 101u);
  EXPECT_EQ(log.arm.size(), 201u);
  EXPECT_EQ(log.servo.size(), 201u);
  EXPECT_NEAR(log.duration_s(), 2.0, 1e-9);

  sim::World world(sim::World::DefaultSceneFile());
  sim::World truth(sim::World::DefaultSceneFile());
  const Transform bottle0 = truth.world_T_body_cm("bottle");
  SceneReplayer replayer(&world);
  // Mid-way between two ground truths (t = 1.25 s is logged; 1.27 s holds 1.26 s).
  for (double t : {0.0, 0.5, 1.27, 2.0}) {
    const ReplayState s = StateAt(log, kStartUtime + static_cast<int64_t>(std::llround(t * 1e6)));
    const double t_held = std::floor(t * 50 + 1e-9) / 50;
    EXPECT_EQ(s.ground_truth->utime, kStartUtime + std::llround(t_held * 1e6)) << t;
    EXPECT_EQ(s.arm->utime, s.ground_truth->utime) << "the arm of the same tick";
    EXPECT_EQ(s.servo->phase_name, t < 1.0 ? "SEARCH" : "APPROACH");
    replayer.Apply(s);
    truth.SetBodyPose("bottle", bottle0.translation() / 100.0, Eigen::Quaterniond::Identity());
    Pose(&truth, t_held);
    EXPECT_LT(replayer.camera_mismatch_m(), 1e-9) << t;
    EXPECT_LT(replayer.camera_mismatch_rad(), 1e-9) << t;
    EXPECT_NEAR(world.BasePose().x_m, truth.BasePose().x_m, 1e-9);
    EXPECT_NEAR(world.BasePose().y_m, truth.BasePose().y_m, 1e-9);
    EXPECT_NEAR(world.BasePose().yaw_rad, truth.BasePose().yaw_rad, 1e-9);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(world.ArmPosition(i), truth.ArmPosition(i), 1e-12);
    EXPECT_NEAR(world.GripperWidth(), truth.GripperWidth(), 1e-9);
    for (const std::string& body : truth.FreeBodies()) {
      const Transform a = world.world_T_body_cm(body), b = truth.world_T_body_cm(body);
      EXPECT_LT((a.translation() - b.translation()).norm(), 1e-7) << body << " at " << t;
      EXPECT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(), 1e-7) << body;
    }
  }
}

TEST_F(VideoTest, FollowCameraKeepsOffTheWallsAndTurnsTheShortWay) {
  sim::World world(sim::World::DefaultSceneFile());
  FollowCameraConfig config;
  FollowCamera cam(config);
  // The robot backed against the rear wall (x = -1.5 m), facing +x: the camera,
  // behind it, is pulled in front of the wall.
  world.SetBasePose({-1.0, 0.0, 0.0});
  cam.Update(world.BasePose(), 0);
  mjvCamera c;
  cam.Fill(world.model(), world.data(), &c);
  EXPECT_LT(c.distance, config.distance_m);
  const double az = c.azimuth * M_PI / 180, el = c.elevation * M_PI / 180;
  const double cam_x = c.lookat[0] - c.distance * std::cos(el) * std::cos(az);
  EXPECT_GT(cam_x, -1.45);
  // In the open, the full distance.
  world.SetBasePose({1.0, 0.0, M_PI});
  cam.Update(world.BasePose(), 0);
  cam.Fill(world.model(), world.data(), &c);
  EXPECT_DOUBLE_EQ(c.distance, config.distance_m);
  // Heading from +179 deg to -179 deg: the azimuth moves 2 deg, not 358.
  FollowCamera turn(config);
  turn.Update({0, 0, 179 * M_PI / 180}, 0);
  const double before = turn.azimuth_deg();
  for (int i = 0; i < 100; ++i) turn.Update({0, 0, -179 * M_PI / 180}, 0.1);
  EXPECT_NEAR(turn.azimuth_deg() - before, 2.0, 0.01);  // 10 s = 6.7 time constants
}

void CheckVideo(const std::string& video, int frames, int width, int height) {
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened()) << video;
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)), width);
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT)), height);
  int n = 0;
  cv::Mat frame, first, last;
  while (cap.read(frame)) {
    EXPECT_EQ(frame.cols, width);
    EXPECT_EQ(frame.rows, height);
    if (n == 0) first = frame.clone();
    last = frame;
    ++n;
  }
  EXPECT_EQ(n, frames) << video;
  ASSERT_FALSE(first.empty());
  // The robot moved: both views changed (not a still picture repeated).
  const int w = width / 2, h = height - EpisodeRenderer::kCaptionHeight;
  for (int view = 0; view < 2; ++view) {
    const cv::Rect r(view * w, 40, w, h - 40);
    EXPECT_GT(cv::norm(first(r), last(r), cv::NORM_L1) / r.area(), 5.0) << "view " << view;
  }
}

TEST_F(VideoTest, CliWritesTheExpectedFramesInBothContainers) {
  const std::string log = Path("episode.log");
  WriteSyntheticLog(log);
  for (const std::string name : {"episode.avi", "episode.mp4"}) {
    const std::string video = Path(name), still = Path(name + ".png");
    const auto r = RunTool(
        "vsgrasp-video", log + " --out " + video + " --fps 5 --still " + still + " --still-at 1.5");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    // 2 s at 5 frames a second: frames at 0, 0.2, ..., 2.0.
    EXPECT_EQ(j["frames"], 11);
    EXPECT_EQ(j["width"], 1280);
    EXPECT_EQ(j["height"], 480 + EpisodeRenderer::kCaptionHeight);
    EXPECT_LT(j["camera_mismatch_mm_max"].get<double>(), 1e-3);
    EXPECT_TRUE(r.err.empty()) << r.err;
    CheckVideo(video, 11, 1280, 520);
    const cv::Mat png = cv::imread(still);
    EXPECT_EQ(png.cols, 1280);
    EXPECT_EQ(png.rows, 520);
  }
  // --speed 2 and a window of the log: 1 s of it at 5 fps and double speed, a frame
  // every 0.4 s of the log: 0.5, 0.9, 1.3.
  const auto r = RunTool("vsgrasp-video", log + " --out " + Path("part.avi") +
                                              " --fps 5 --speed 2 --start 0.5 --duration 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames"], 3);
  CheckVideo(Path("part.avi"), 3, 1280, 520);
}

TEST_F(VideoTest, ALogCutShortReplaysItsCompleteEvents) {
  // A recording killed mid-write ends inside an event; what came before is kept.
  const std::string path = Path("cut.log");
  SyntheticOptions half_second;
  half_second.seconds = 0.5;
  WriteSyntheticLog(path, half_second);
  const auto size = fs::file_size(path);
  fs::resize_file(path, size - 100);
  const EpisodeLog log = ReadEpisodeLog(path);
  EXPECT_GE(log.ground_truth.size(), 25u);
  EXPECT_LE(log.ground_truth.size(), 26u);
  const auto r = RunTool("vsgrasp-video", path + " --still " + Path("cut.png"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

void ExpectExit2(const std::string& args, const std::string& says) {
  const auto r = RunTool("vsgrasp-video", args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
}

TEST_F(VideoTest, LogsItCannotReplayAreRefusedWithExit2) {
  const std::string out = " --out " + Path("x.avi");
  ExpectExit2(Path("missing.log") + out, "cannot open");
  std::ofstream(Path("text.log")) << "not a log at all\n";
  ExpectExit2(Path("text.log") + out, "not an LCM log");

  SyntheticOptions no_gt;
  no_gt.seconds = 0.2;
  no_gt.ground_truth = false;
  WriteSyntheticLog(Path("no_gt.log"), no_gt);
  ExpectExit2(Path("no_gt.log") + out, "no SIM_GROUND_TRUTH");

  SyntheticOptions no_arm;
  no_arm.seconds = 0.2;
  no_arm.arm = false;
  WriteSyntheticLog(Path("no_arm.log"), no_arm);
  ExpectExit2(Path("no_arm.log") + out, "no ARM_STATUS");

  {  // Another layout on a known channel.
    LogWriter w(Path("layout.log"));
    vsgrasp_lcm::arm_status_t arm{};
    w.Write(channels::kSimGroundTruth, arm, kStartUtime);
  }
  ExpectExit2(Path("layout.log") + out, "does not decode as");

  {  // A ground truth with a NaN in it.
    LogWriter w(Path("nan.log"));
    vsgrasp_lcm::ground_truth_t gt{};
    gt.utime = kStartUtime;
    gt.world_T_base.orientation_wxyz[0] = 1;
    gt.world_T_camera.orientation_wxyz[0] = 1;
    gt.world_T_base.position_m[1] = std::nan("");
    w.Write(channels::kSimGroundTruth, gt, kStartUtime);
    vsgrasp_lcm::arm_status_t arm{};
    w.Write(channels::kArmStatus, arm, kStartUtime);
  }
  ExpectExit2(Path("nan.log") + out, "world_T_base is not a finite pose");

  SyntheticOptions renamed;
  renamed.seconds = 0.2;
  renamed.rename_object = "Zz9";
  WriteSyntheticLog(Path("renamed.log"), renamed);
  ExpectExit2(Path("renamed.log") + out, "'Zz9'");

  const std::string log = Path("ok.log");
  SyntheticOptions short_log;
  short_log.seconds = 0.2;
  WriteSyntheticLog(log, short_log);
  ExpectExit2(log + " --out " + Path("x.mkv"), ".avi");
  ExpectExit2(log, "nothing to write");
  ExpectExit2(log + out + " --fps 0", "--fps");
  ExpectExit2(log + out + " --fps nan", "--fps");
  ExpectExit2(log + out + " --start 5", "past the log's end");
  ExpectExit2(log + out + " --bogus", "unknown option");
  ExpectExit2(log + out + " --scene " + Path("missing.xml"), "--scene");
  ExpectExit2(log + " --out " + Path("no/such/dir/x.avi"), "cannot open");
}

}  // namespace
}  // namespace vsgrasp::video
