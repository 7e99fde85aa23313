// Camera support: the --camera file, image_t conversion (every malformed case
// rejected with a reason), the folder source, and vsgrasp-camera end to end
// over LCM.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/image_message.h"
#include "tests/tools/private_lcm_url.h"
#include "tools/camera/frame_source.h"
#include "vsgrasp_lcm/camera_info_t.hpp"

namespace vsgrasp {
namespace {

class TempDir {
 public:
  TempDir() {
    char dir[] = "/tmp/vsgrasp_camera_test_XXXXXX";
    path_ = mkdtemp(dir);
  }
  ~TempDir() { std::system(("rm -rf " + path_).c_str()); }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

cv::Mat TestImage(int w = 64, int h = 48) {
  cv::Mat img(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) img.at<cv::Vec3b>(r, c) = cv::Vec3b(c * 3, r * 5, (r + c) & 255);
  }
  return img;
}

TEST(CameraFileTest, RoundTripsAndKeepsTheReferenceCamera) {
  TempDir dir;
  const CameraModel ref = ReferenceCamera();
  EXPECT_DOUBLE_EQ(ref.K(0, 2), 391.05409);
  EXPECT_DOUBLE_EQ(ref.K(1, 1), 800.56461);
  SaveCameraFile(dir / "cam.yaml", ref);
  const CameraModel back = LoadCameraFile(dir / "cam.yaml");
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_EQ(cv::norm(cv::Mat(back.K), cv::Mat(ref.K)), 0.0);
  EXPECT_EQ(back.distortion.total(), 5u);
}

TEST(CameraFileTest, RejectsBadFilesNamingTheProblem) {
  TempDir dir;
  auto error_of = [&](const std::string& text) -> std::string {
    std::ofstream(dir / "bad.yaml") << text;
    try {
      LoadCameraFile(dir / "bad.yaml");
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  const std::string K_ok =
      "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [800, 0, 320, 0, "
      "800, 240, 0, 0, 1]\n";
  EXPECT_NE(error_of("%YAML:1.0\n" + K_ok).find("missing image_width"), std::string::npos);
  EXPECT_NE(
      error_of("%YAML:1.0\nimage_width: 640\nimage_height: 480\n").find("missing camera_matrix"),
      std::string::npos);
  EXPECT_NE(error_of("%YAML:1.0\nimage_width: 0\nimage_height: 480\n" + K_ok).find("must be > 0"),
            std::string::npos);
  EXPECT_NE(
      error_of("%YAML:1.0\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
               "  rows: 3\n  cols: 3\n  dt: d\n  data: [-800, 0, 320, 0, 800, 240, 0, 0, 1]\n")
          .find("fx, fy > 0"),
      std::string::npos);
  EXPECT_NE(error_of("%YAML:1.0\nimage_width: 640\nimage_height: 480\n" + K_ok +
                     "distortion_coefficients: !!opencv-matrix\n  rows: 1\n  cols: 3\n  dt: d\n  "
                     "data: [0, 0, 0]\n")
                .find("4, 5, 8, 12 or 14"),
            std::string::npos);
  EXPECT_NE(error_of("not: [yaml").find("camera file"), std::string::npos);
  EXPECT_THROW(LoadCameraFile(dir / "absent.yaml"), std::runtime_error);
}

TEST(ImageMessageTest, RoundTripsBgrAndGrey) {
  const cv::Mat bgr = TestImage();
  vsgrasp_lcm::image_t msg;
  std::string error;
  ASSERT_TRUE(ToImageMessage(bgr, 123, 7, "cam", &msg, &error)) << error;
  EXPECT_EQ(msg.stride, 64 * 3);
  EXPECT_EQ(msg.size, 64 * 48 * 3);
  cv::Mat back;
  ASSERT_TRUE(FromImageMessage(msg, &back, &error)) << error;
  EXPECT_EQ(cv::norm(back, bgr, cv::NORM_INF), 0.0);

  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  ASSERT_TRUE(ToImageMessage(grey, 1, 1, "cam", &msg, &error));
  ASSERT_TRUE(FromImageMessage(msg, &back, &error));
  EXPECT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(back.at<cv::Vec3b>(10, 10)[1], grey.at<uint8_t>(10, 10));

  cv::Mat floats(4, 4, CV_32FC1);
  EXPECT_FALSE(ToImageMessage(floats, 1, 1, "cam", &msg, &error));
}

TEST(ImageMessageTest, DecodesRgbPaddedStrideYuyvAndMjpeg) {
  const cv::Mat bgr = TestImage();
  std::string error;
  cv::Mat back;
  // RGB with 16 bytes of padding per row.
  vsgrasp_lcm::image_t msg{};
  msg.width = 64;
  msg.height = 48;
  msg.stride = 64 * 3 + 16;
  msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
  msg.data.assign(static_cast<size_t>(msg.stride) * 48, 0);
  msg.size = static_cast<int32_t>(msg.data.size());
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  for (int r = 0; r < 48; ++r) std::memcpy(&msg.data[r * msg.stride], rgb.ptr(r), 64 * 3);
  ASSERT_TRUE(FromImageMessage(msg, &back, &error)) << error;
  EXPECT_EQ(cv::norm(back, bgr, cv::NORM_INF), 0.0);

  // YUYV: a flat grey converts to (close to) grey.
  msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_YUYV;
  msg.stride = 64 * 2;
  msg.data.assign(64 * 2 * 48, 128);
  msg.size = static_cast<int32_t>(msg.data.size());
  ASSERT_TRUE(FromImageMessage(msg, &back, &error)) << error;
  EXPECT_NEAR(back.at<cv::Vec3b>(5, 5)[0], 128, 20);

  // MJPEG.
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", bgr, jpeg);
  msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_MJPEG;
  msg.stride = 0;
  msg.data = jpeg;
  msg.size = static_cast<int32_t>(jpeg.size());
  ASSERT_TRUE(FromImageMessage(msg, &back, &error)) << error;
  EXPECT_LT(cv::norm(back, bgr, cv::NORM_L1) / bgr.total(), 30.0);
}

TEST(ImageMessageTest, RejectsEveryMalformedMessageWithAReason) {
  vsgrasp_lcm::image_t good;
  std::string error;
  ASSERT_TRUE(ToImageMessage(TestImage(), 1, 1, "cam", &good, &error));
  struct Case {
    const char* expect;
    std::function<void(vsgrasp_lcm::image_t&)> spoil;
  };
  const std::vector<Case> cases = {
      {"out of range", [](auto& m) { m.width = 0; }},
      {"out of range", [](auto& m) { m.height = -3; }},
      {"out of range", [](auto& m) { m.width = 100000; }},
      {"does not match", [](auto& m) { m.size += 1; }},
      {"does not match", [](auto& m) { m.data.pop_back(); }},
      {"less than a row", [](auto& m) { m.stride = 10; }},
      {"needs", [](auto& m) { m.height = 200; }},
      {"needs", [](auto& m) { m.stride = m.stride * 2; }},
      {"unknown pixel format", [](auto& m) { m.pixel_format = 42; }},
      {"even width",
       [](auto& m) {
         m.pixel_format = vsgrasp_lcm::image_t::FORMAT_YUYV;
         m.width = 63;
       }},
      {"does not decode", [](auto& m) { m.pixel_format = vsgrasp_lcm::image_t::FORMAT_MJPEG; }},
  };
  for (const auto& c : cases) {
    auto msg = good;
    c.spoil(msg);
    cv::Mat out;
    error.clear();
    EXPECT_FALSE(FromImageMessage(msg, &out, &error)) << c.expect;
    EXPECT_NE(error.find(c.expect), std::string::npos)
        << "expected '" << c.expect << "', got '" << error << "'";
  }
  // MJPEG whose picture is not the stated size.
  std::vector<uint8_t> jpeg;
  cv::imencode(".jpg", TestImage(32, 16), jpeg);
  auto msg = good;
  msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_MJPEG;
  msg.data = jpeg;
  msg.size = static_cast<int32_t>(jpeg.size());
  cv::Mat out;
  EXPECT_FALSE(FromImageMessage(msg, &out, &error));
  EXPECT_NE(error.find("decodes to 32x16"), std::string::npos) << error;
}

TEST(FolderSourceTest, ReadsSortedSkipsUnreadableAndLoops) {
  TempDir dir;
  cv::imwrite(dir / "b.png", TestImage(10, 10));
  cv::imwrite(dir / "a.png", TestImage(20, 10));
  std::ofstream(dir / "c.jpg") << "not a jpeg";
  std::ofstream(dir / "notes.txt") << "ignored";
  auto source = OpenFolderSource(dir.path(), /*loop=*/true);
  cv::Mat frame;
  std::string error;
  ASSERT_EQ(source->Next(&frame, &error), FrameSource::Result::kFrame);
  EXPECT_EQ(frame.cols, 20);  // a.png first
  ASSERT_EQ(source->Next(&frame, &error), FrameSource::Result::kFrame);
  EXPECT_EQ(frame.cols, 10);
  EXPECT_EQ(source->Next(&frame, &error), FrameSource::Result::kSkipped);
  EXPECT_NE(error.find("c.jpg"), std::string::npos);
  ASSERT_EQ(source->Next(&frame, &error), FrameSource::Result::kFrame);  // looped
  EXPECT_EQ(frame.cols, 20);
  EXPECT_FALSE(source->SelfPaced());

  auto once = OpenFolderSource(dir.path(), /*loop=*/false);
  for (int i = 0; i < 3; ++i) once->Next(&frame, &error);
  EXPECT_EQ(once->Next(&frame, &error), FrameSource::Result::kEnd);

  TempDir empty;
  EXPECT_THROW(OpenFolderSource(empty.path(), false), std::runtime_error);
  EXPECT_THROW(OpenFolderSource(empty / "absent", false), std::runtime_error);
  EXPECT_THROW(OpenVideoFileSource(empty / "absent.mp4", false), std::runtime_error);
}

struct Received {
  void OnImage(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::image_t* m) {
    images.push_back(*m);
  }
  void OnInfo(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::camera_info_t* m) {
    infos.push_back(*m);
  }
  std::vector<vsgrasp_lcm::image_t> images;
  std::vector<vsgrasp_lcm::camera_info_t> infos;
};

TEST(CameraProcessTest, PublishesAFolderWithIntrinsicsAndSkipsBadFiles) {
  TempDir dir;
  const std::string frames = dir / "frames";
  ASSERT_EQ(system(("mkdir " + frames).c_str()), 0);
  cv::Mat img = TestImage(640, 480);
  cv::imwrite(frames + "/0.png", img);
  std::ofstream(frames + "/1.png") << "broken";
  cv::imwrite(frames + "/2.png", img);
  cv::imwrite(frames + "/3.png", TestImage(320, 240));  // wrong size for the camera file
  cv::imwrite(frames + "/4.png", img);
  SaveCameraFile(dir / "cam.yaml", ReferenceCamera());

  // A port of its own, so no other test's traffic mixes in.
  const std::string url = test::PrivateUdpmUrl(43000, "ttl=0&recv_buf_size=4194304");
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good());
  Received got;
  lcm.subscribe("CAMERA_IMAGE", &Received::OnImage, &got);
  lcm.subscribe("CAMERA_INFO", &Received::OnInfo, &got);
  const std::string cmd = "LCM_DEFAULT_URL='" + url + "' " + VSGRASP_BIN_DIR +
                          "/vsgrasp-camera --folder " + frames + " --camera " + (dir / "cam.yaml") +
                          " --rate 20 2>" + (dir / "err.txt");
  FILE* proc = popen(cmd.c_str(), "r");
  ASSERT_NE(proc, nullptr);
  const auto start = std::chrono::steady_clock::now();
  while (got.images.size() < 3 &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(10)) {
    lcm.handleTimeout(100);
  }
  const int status = pclose(proc);
  EXPECT_EQ(WEXITSTATUS(status), 0);
  ASSERT_EQ(got.images.size(), 3u);
  EXPECT_EQ(got.images[0].seq, 1);
  EXPECT_EQ(got.images[1].seq, 3);  // the broken file left a gap
  EXPECT_EQ(got.images[2].seq, 5);  // and so did the wrong-size one
  EXPECT_EQ(got.images[0].width, 640);
  EXPECT_EQ(got.images[0].pixel_format, vsgrasp_lcm::image_t::FORMAT_BGR8);
  EXPECT_GT(got.images[1].utime, got.images[0].utime);
  ASSERT_FALSE(got.infos.empty());
  EXPECT_DOUBLE_EQ(got.infos[0].K[2], 391.05409);
  std::ifstream err_in(dir / "err.txt");
  const std::string err((std::istreambuf_iterator<char>(err_in)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find("cannot read image"), std::string::npos) << err;
  EXPECT_NE(err.find("frame is 320x240"), std::string::npos) << err;
}

TEST(CameraProcessTest, BadArgumentsExitTwo) {
  const std::string bin = std::string(VSGRASP_BIN_DIR) + "/vsgrasp-camera";
  EXPECT_EQ(WEXITSTATUS(system((bin + " 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(system((bin + " --folder /nonexistent 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(system((bin + " --folder /tmp --rate nan 2>/dev/null").c_str())), 2);
  EXPECT_EQ(
      WEXITSTATUS(system((bin + " --folder /tmp --camera /nonexistent.yaml 2>/dev/null").c_str())),
      2);
  // --rt-priority: a whole number in [0, 99].
  EXPECT_EQ(WEXITSTATUS(system((bin + " --folder /tmp --rt-priority 100 2>/dev/null").c_str())), 2);
  EXPECT_EQ(WEXITSTATUS(system((bin + " --folder /tmp --rt-priority 2.5 2>/dev/null").c_str())), 2);
}

}  // namespace
}  // namespace vsgrasp
