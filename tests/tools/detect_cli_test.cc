// vsgrasp-detect: JSON lines in order, error lines that do not stop the run,
// exit codes, the camera file, and payload/points content.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/mark/mark.h"
#include "common/math/rotation.h"
#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

using nlohmann::json;
using test::RunTool;

std::vector<json> Lines(const std::string& out) {
  std::vector<json> lines;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) lines.push_back(json::parse(line));
  return lines;
}

// One mark of `payload` seen at `distance_mm`, tilted, on a grey background;
// written as PNG to `path`. Returns the true centre.
cv::Point2d WriteMarkImage(const std::string& path, const std::string& payload, double distance_mm,
                           double tilt) {
  MarkSpec spec;
  spec.payload_text = payload;
  const CameraModel cam = ReferenceCamera();
  Eigen::Matrix3d K;
  K << cam.K(0, 0), 0, cam.K(0, 2), 0, cam.K(1, 1), cam.K(1, 2), 0, 0, 1;
  const Eigen::Matrix3d R = RotX(tilt) * RotZ(0.3);
  const Eigen::Vector3d ray = (K.inverse() * Eigen::Vector3d(300, 250, 1)).normalized();
  Eigen::Matrix3d P;
  P << R.col(0), R.col(1), distance_mm * ray;
  const Eigen::Matrix3d image_H_plane = K * P;
  const double ppm = 8;
  const cv::Mat texture = RenderMark(spec, ppm, 2);
  const cv::Matx33d tex_H_plane = MarkPlaneToRenderPixels(spec, ppm);
  Eigen::Matrix3d T;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T(r, c) = tex_H_plane(r, c);
  const Eigen::Matrix3d W = image_H_plane * T.inverse();
  cv::Matx33d warp;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) warp(r, c) = W(r, c);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(90, 130, 120));
  cv::warpPerspective(texture, image, warp, image.size(), cv::INTER_AREA, cv::BORDER_TRANSPARENT);
  EXPECT_TRUE(cv::imwrite(path, image));
  const Eigen::Vector3d c = image_H_plane * Eigen::Vector3d(0, 0, 1);
  return {c.x() / c.z(), c.y() / c.z()};
}

class DetectCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/vsgrasp_detect_cli_" + std::to_string(::getpid());
    ASSERT_EQ(std::system(("mkdir -p " + dir_).c_str()), 0);
  }
  void TearDown() override { std::system(("rm -rf " + dir_).c_str()); }
  std::string dir_;
};

TEST_F(DetectCli, OneLinePerImageInOrderAndErrorsDoNotStopTheRun) {
  const std::string a = dir_ + "/a.png", b = dir_ + "/b.png", missing = dir_ + "/missing.png",
                    text = dir_ + "/not_an_image.png";
  const cv::Point2d ca = WriteMarkImage(a, "Cu108*08*12gMmf", 450, 0.5);
  WriteMarkImage(b, "Bo201*07*25pLua;v1;D080", 500, 0.2);
  std::ofstream(text) << "this is text";
  const auto r = RunTool("vsgrasp-detect", a + " " + missing + " " + b + " " + text);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  EXPECT_EQ(lines[0]["image"], a);
  EXPECT_EQ(lines[1]["image"], missing);
  EXPECT_EQ(lines[2]["image"], b);
  EXPECT_EQ(lines[3]["image"], text);
  EXPECT_TRUE(lines[1].contains("error"));
  EXPECT_TRUE(lines[3].contains("error"));
  EXPECT_FALSE(lines[0].contains("error"));

  const json& la = lines[0];
  ASSERT_TRUE(la["ms"].is_number());
  ASSERT_EQ(la["marks"].size(), 1u);
  const json& m = la["marks"][0];
  EXPECT_NEAR(m["center_px"][0].get<double>(), ca.x, 0.5);
  EXPECT_NEAR(m["center_px"][1].get<double>(), ca.y, 0.5);
  EXPECT_GT(m["m00"].get<double>(), 1000);
  EXPECT_GT(m["outer_ellipse"]["semi_axes_px"][0].get<double>(),
            m["inner_ellipse"]["semi_axes_px"][0].get<double>());
  EXPECT_EQ(m["code_type"], "qr");
  EXPECT_EQ(m["payload_raw"], "Cu108*08*12gMmf");
  EXPECT_EQ(m["payload"]["name"], "Cu");
  EXPECT_EQ(m["payload"]["height_cm"], 12);
  EXPECT_EQ(m["payload"]["material"], "glass");
  EXPECT_TRUE(m["payload"]["diameter_mm"].is_null());
  EXPECT_FALSE(m["flags"]["border_cut"].get<bool>());
  ASSERT_GE(m["points"].size(), 7u);
  EXPECT_EQ(m["points"][0]["id"], 0);
  EXPECT_FALSE(m["points"][0].contains("mark_mm"));  // D unknown in the canonical form

  // The long form carries D: points get their printed positions in mm.
  const json& mb = lines[2]["marks"][0];
  EXPECT_EQ(mb["payload"]["diameter_mm"], 80);
  ASSERT_TRUE(mb["points"][0].contains("mark_mm"));
  EXPECT_NEAR(mb["points"][0]["mark_mm"][0].get<double>(), -20, 1e-9);  // code TL corner: -0.25 D
  EXPECT_NEAR(mb["points"][0]["mark_mm"][1].get<double>(), -20, 1e-9);
}

TEST_F(DetectCli, CameraFileSetsTheNormalizedCentre) {
  const std::string a = dir_ + "/a.png", cam_path = dir_ + "/cam.yaml";
  WriteMarkImage(a, "Cu108*08*12gMmf", 450, 0.3);
  CameraModel cam = ReferenceCamera();
  cam.K = cv::Matx33d(700, 0, 300, 0, 710, 250, 0, 0, 1);
  SaveCameraFile(cam_path, cam);
  const auto r = RunTool("vsgrasp-detect", "--camera " + cam_path + " " + a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  const json& m = lines[0]["marks"][0];
  const double u = m["center_px"][0], v = m["center_px"][1];
  EXPECT_NEAR(m["center_normalized"][0].get<double>(), (u - 300) / 700, 1e-9);
  EXPECT_NEAR(m["center_normalized"][1].get<double>(), (v - 250) / 710, 1e-9);
}

TEST_F(DetectCli, AnImageWithoutMarksGivesAnEmptyList) {
  const std::string a = dir_ + "/plain.png";
  cv::imwrite(a, cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 180, 160)));
  const auto r = RunTool("vsgrasp-detect", a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(lines[0]["marks"].is_array());
  EXPECT_TRUE(lines[0]["marks"].empty());
}

TEST_F(DetectCli, BadArgumentsExitTwo) {
  const std::string a = dir_ + "/a.png";
  cv::imwrite(a, cv::Mat(480, 640, CV_8UC3, cv::Scalar(200, 180, 160)));
  for (const std::string& args :
       std::vector<std::string>{"", "--camera", "--camera " + dir_ + "/nope.yaml " + a,
                                "--bogus " + a, "--grid-stride 2.5 " + a, "--grid-stride -1 " + a,
                                "--registry " + dir_ + "/nope.json " + a}) {
    const auto r = RunTool("vsgrasp-detect", args);
    EXPECT_EQ(r.exit_code, 2) << "args: " << args;
    EXPECT_TRUE(r.out.empty()) << "args: " << args;
    EXPECT_NE(r.err.find("vsgrasp-detect: error:"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
}  // namespace vsgrasp
