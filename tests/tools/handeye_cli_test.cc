// vsgrasp-handeye end to end: writes pose files, runs the tool, reads its JSON.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "common/handeye_opencv/handeye_opencv.h"
#include "tests/common/math/handeye_synthetic.h"
#include "tests/tools/run_command.h"

namespace vsgrasp {
namespace {

using test::RunTool;

nlohmann::json MatrixJson(const Transform& T) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 4; ++j) row.push_back(T.matrix()(i, j));
    rows.push_back(row);
  }
  return {{"T", rows}};
}

nlohmann::json RpyJson(const Transform& T) {
  const Eigen::Vector3d rpy = RpyFromRotation(T.linear());
  const Eigen::Vector3d p = T.translation();
  return {{"rpy", {rpy.x(), rpy.y(), rpy.z()}}, {"p", {p.x(), p.y(), p.z()}}};
}

// Poses as the file format, alternating the two POSE forms so both are read.
nlohmann::json PosesJson(const std::vector<HandEyePose>& poses) {
  nlohmann::json list = nlohmann::json::array();
  for (size_t i = 0; i < poses.size(); ++i) {
    const bool matrix = i % 2 == 0;
    list.push_back(
        {{"base_T_ee", matrix ? MatrixJson(poses[i].base_T_ee) : RpyJson(poses[i].base_T_ee)},
         {"cam_T_target",
          matrix ? RpyJson(poses[i].cam_T_target) : MatrixJson(poses[i].cam_T_target)}});
  }
  return {{"poses", list}};
}

// A temporary file removed when the test ends.
class TempFile {
 public:
  explicit TempFile(const std::string& text) {
    char path[] = "/tmp/vsgrasp_handeye_cli_XXXXXX";
    const int fd = mkstemp(path);
    if (fd < 0) throw std::runtime_error("mkstemp failed");
    close(fd);
    path_ = path;
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

Transform TransformFromOutput(const nlohmann::json& pose) {
  Eigen::Matrix4d M;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) M(i, j) = pose.at("T").at(i).at(j).get<double>();
  }
  Transform T;
  T.matrix() = M;
  return T;
}

std::vector<std::string> Keys(const nlohmann::json& object) {
  std::vector<std::string> keys;
  for (const auto& item : object.items()) keys.push_back(item.key());
  return keys;
}

void ExpectMalformed(const std::string& file_text, const std::string& needle) {
  const TempFile file(file_text);
  const test::CommandResult r = RunTool("vsgrasp-handeye", file.path());
  EXPECT_EQ(r.exit_code, 2) << file_text << "\n" << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("vsgrasp-handeye: error: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  // One line.
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
}

TEST(HandEyeCli, RecoversTheMountingWithExactKeys) {
  std::mt19937 rng(21);
  const test::SyntheticHandEye data = test::MakeSyntheticHandEye(8, 0.0, 0.0, rng);
  const TempFile file(PosesJson(data.exact).dump());
  const test::CommandResult r = RunTool("vsgrasp-handeye", file.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  EXPECT_EQ(Keys(out), (std::vector<std::string>{"ee_T_cam", "method", "methods", "residual"}));
  EXPECT_EQ(Keys(out["ee_T_cam"]), (std::vector<std::string>{"T", "p", "rpy"}));
  EXPECT_EQ(Keys(out["residual"]), (std::vector<std::string>{"rotation_rad", "translation_cm"}));
  EXPECT_EQ(out["method"], "refined");
  const std::set<std::string> names = {"andreff", "daniilidis", "horaud", "kronecker",
                                       "park",    "refined",    "tsai"};
  std::set<std::string> got;
  for (const auto& item : out["methods"].items()) {
    got.insert(item.key());
    EXPECT_EQ(Keys(item.value()), (std::vector<std::string>{"ee_T_cam", "residual"})) << item.key();
    const Transform X = TransformFromOutput(item.value()["ee_T_cam"]);
    EXPECT_LT(test::RotationErrorRad(X, data.ee_T_cam), 1e-6) << item.key();
    EXPECT_LT(test::TranslationErrorCm(X, data.ee_T_cam), 1e-5) << item.key();
  }
  EXPECT_EQ(got, names);
  const Transform X = TransformFromOutput(out["ee_T_cam"]);
  EXPECT_LT(test::RotationErrorRad(X, data.ee_T_cam), 1e-9);
  EXPECT_LT(test::TranslationErrorCm(X, data.ee_T_cam), 1e-9);
  // rpy and p describe the same transform as T.
  const Transform from_rpy = TransformFromRpyP(
      Eigen::Vector3d(out["ee_T_cam"]["rpy"][0], out["ee_T_cam"]["rpy"][1],
                      out["ee_T_cam"]["rpy"][2]),
      Eigen::Vector3d(out["ee_T_cam"]["p"][0], out["ee_T_cam"]["p"][1], out["ee_T_cam"]["p"][2]));
  EXPECT_LT((from_rpy.matrix() - X.matrix()).norm(), 1e-12);
  EXPECT_LT(out["residual"]["rotation_rad"].get<double>(), 1e-9);
  EXPECT_LT(out["residual"]["translation_cm"].get<double>(), 1e-8);
  EXPECT_EQ(out["residual"], out["methods"]["refined"]["residual"]);
}

TEST(HandEyeCli, ReadsStandardInputAndMatchesTheLibrary) {
  std::mt19937 rng(22);
  const test::SyntheticHandEye data = test::MakeSyntheticHandEye(10, 0.002, 0.5, rng);
  const std::string text = PosesJson(data.noisy).dump();
  const test::CommandResult r = RunTool("vsgrasp-handeye", "-", text);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  // The file round trip (17 significant digits) changes nothing that matters.
  const HandEyeResult expected = CalibrateHandEye(data.noisy);
  const Transform X = TransformFromOutput(out["ee_T_cam"]);
  EXPECT_LT(test::RotationErrorRad(X, expected.ee_T_cam), 1e-9);
  EXPECT_LT(test::TranslationErrorCm(X, expected.ee_T_cam), 1e-7);
  EXPECT_LT(test::RotationErrorRad(X, data.ee_T_cam), 0.6 * M_PI / 180.0);
  EXPECT_LT(test::TranslationErrorCm(X, data.ee_T_cam), 2.5);
  EXPECT_GT(out["residual"]["translation_cm"].get<double>(), 0.01);  // noisy data
}

TEST(HandEyeCli, NoiseSigmasWeightTheRefinement) {
  std::mt19937 rng(23);
  const test::SyntheticHandEye data = test::MakeSyntheticHandEye(10, 0.002, 0.5, rng);
  const TempFile file(PosesJson(data.noisy).dump());
  const test::CommandResult a = RunTool("vsgrasp-handeye", file.path());
  const test::CommandResult b = RunTool(
      "vsgrasp-handeye", file.path() + " --rotation-sigma-rad 0.05 --translation-sigma-cm 0.1");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const Transform Xa = TransformFromOutput(nlohmann::json::parse(a.out)["ee_T_cam"]);
  const Transform Xb = TransformFromOutput(nlohmann::json::parse(b.out)["ee_T_cam"]);
  EXPECT_GT(test::RotationErrorRad(Xa, Xb), 1e-5);
  const test::CommandResult bad =
      RunTool("vsgrasp-handeye", file.path() + " --rotation-sigma-rad -1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("must be positive"), std::string::npos) << bad.err;
}

TEST(HandEyeCli, MalformedInputExitsTwoWithOneLine) {
  std::mt19937 rng(24);
  const test::SyntheticHandEye data = test::MakeSyntheticHandEye(5, 0.0, 0.0, rng);
  const nlohmann::json good = PosesJson(data.exact);

  ExpectMalformed("{\"poses\": [", "bad JSON");
  ExpectMalformed("", "bad JSON");
  ExpectMalformed("[]", "expected an object");
  ExpectMalformed("{}", "missing key 'poses'");
  ExpectMalformed("{\"poses\": {}}", "poses: expected an array");
  ExpectMalformed("{\"poses\": [], \"extra\": 1}", "unknown key 'extra'");
  ExpectMalformed("{\"poses\": []}", "at least 3 poses");
  {
    nlohmann::json two = good;
    two["poses"].erase(two["poses"].begin() + 2, two["poses"].end());
    ExpectMalformed(two.dump(), "got 2");
  }
  {
    nlohmann::json j = good;
    j["poses"][1]["base_T_ee"]["p"] = {1.0, 2.0};  // wrong count
    ExpectMalformed(j.dump(), "poses[1].base_T_ee.p: expected an array of 3 numbers");
  }
  {
    nlohmann::json j = good;
    j["poses"][0]["cam_T_target"]["rpy"][1] = "x";
    ExpectMalformed(j.dump(), "poses[0].cam_T_target.rpy[1]");
  }
  {
    nlohmann::json j = good;
    j["poses"][2]["base_T_ee"]["T"][0][0] = 2.0;  // not a rotation
    ExpectMalformed(j.dump(), "not a rotation matrix");
  }
  {
    nlohmann::json j = good;
    j["poses"][3].erase("cam_T_target");
    ExpectMalformed(j.dump(), "poses[3]: needs both");
  }
  {
    nlohmann::json j = good;
    j["poses"][3]["cam_T_Target"] = j["poses"][3]["cam_T_target"];
    ExpectMalformed(j.dump(), "unknown key 'cam_T_Target'");
  }
  // NaN is not JSON; an overflowing literal is not finite.
  ExpectMalformed("{\"poses\": [{\"base_T_ee\": {\"rpy\": [0, 0, NaN], \"p\": [0, 0, 0]}}]}",
                  "bad JSON");
  ExpectMalformed("{\"poses\": [{\"base_T_ee\": {\"rpy\": [0, 0, 1e999], \"p\": [0, 0, 0]}}]}",
                  "bad JSON");
  {
    // The arm turns about one axis only.
    std::vector<HandEyePose> poses;
    for (double angle : {0.0, 0.2, 0.4, -0.3}) {
      HandEyePose pose;
      pose.base_T_ee = Transform(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
      pose.cam_T_target = (pose.base_T_ee * test::TrueEeTCam()).inverse() * test::TrueBaseTTarget();
      poses.push_back(pose);
    }
    ExpectMalformed(PosesJson(poses).dump(), "parallel");
  }
}

TEST(HandEyeCli, BadCommandLinesExitTwo) {
  for (const std::string& args : {std::string(""), std::string("/nonexistent/poses.json"),
                                  std::string("/tmp"), std::string("a.json b.json"),
                                  std::string("--bogus"), std::string("- --rotation-sigma-rad")}) {
    const test::CommandResult r = RunTool("vsgrasp-handeye", args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("vsgrasp-handeye: error: "), std::string::npos) << args << ": " << r.err;
  }
  const test::CommandResult help = RunTool("vsgrasp-handeye", "--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("usage:"), std::string::npos);
}

}  // namespace
}  // namespace vsgrasp
