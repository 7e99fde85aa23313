// Tests of the active calibration (tools/calibrate_handeye): the library on views
// rendered in process from simulator/models/calibration.xml, and
// vsgrasp-calibrate-handeye against vsgrasp-sim --fast --sync over LCM, checked
// against the model's true ee_T_cam (2 mm, 0.2 deg) and the renderer's K.

#include "tools/calibrate_handeye/calibrate_handeye.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/cli.h"
#include "common/math/kinematics.h"
#include "simulator/camera_renderer.h"
#include "simulator/gl_context.h"
#include "simulator/scenario.h"
#include "simulator/world.h"
#include "tests/tools/run_command.h"

namespace vsgrasp::handeye_cal {
namespace {

using test::RunTool;

const std::string kScenario =
    std::string(VSGRASP_SOURCE_DIR) + "/simulator/scenarios/calibration.json";
const ArmJoints kStart = {0.0, 0.6, 0.0, -1.6};  // calibration.json's arm_start

double AngleDeg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A * B.transpose()).angle() * 180.0 / M_PI;
}

std::string TempDir(const std::string& tag) {
  const std::string dir = "/tmp/vsgrasp_calibrate_handeye_" + tag + "_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// ---------------------------------------------------------------------------
// Library.

TEST(CalibrateHandEyeLibTest, ArmKinematicsAddModuleOneToTheta3) {
  const ArmJoints j = {0.3, 0.6, -0.2, -1.5};
  JointVector q;
  q << 0, 0, 0.3, 0.6, -0.2, -1.5;
  EXPECT_TRUE(BaseTEeOfArm(j).isApprox(ForwardKinematics(q), 1e-12));
  // Module axes: module 1 turns {E} about the base's vertical.
  const auto axes = ModuleAxesInEe(j);
  const Eigen::Vector3d vertical_in_ee =
      BaseTEeOfArm(j).linear().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::abs(axes[0].dot(vertical_in_ee)), 1.0, 1e-6);
}

TEST(CalibrateHandEyeLibTest, MovementFiles) {
  const MovementSet def = DefaultMovements();
  EXPECT_TRUE(def.relative);
  EXPECT_EQ(def.configurations.size(), 24u);
  const auto targets = Targets(def, kStart);
  ASSERT_EQ(targets.size(), 24u);
  EXPECT_NEAR(targets[0][1], kStart[1] + def.configurations[0][1], 1e-15);

  const MovementSet abs = MovementsFromJson(nlohmann::json::parse(
      R"({"relative": false, "configurations": [[0, 0.5, 0, -1.5], [0.1, 0.6, 0.2, -1.6]]})"));
  EXPECT_FALSE(abs.relative);
  EXPECT_EQ(Targets(abs, kStart)[1][2], 0.2);

  for (const char* bad :
       {R"([1, 2])", R"({"configuration": []})", R"({"configurations": [[0, 0, 0, 0]]})",
        R"({"configurations": [[0, 0, 0], [0, 0, 0, 0]]})",
        R"({"configurations": [[0, 0, 0, "x"], [0, 0, 0, 0]]})",
        R"({"configurations": [[0, 0, 0, 7], [0, 0, 0, 0]]})",
        R"({"relative": 1, "configurations": [[0, 0, 0, 0], [0, 0, 0, 0]]})"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(MovementsFromJson(nlohmann::json::parse(bad)), cli::CliError);
  }
}

TEST(CalibrateHandEyeLibTest, SceneFileOfScenario) {
  using sim::SceneFileOf;
  EXPECT_EQ(SceneFileOf(nlohmann::json()), sim::World::DefaultSceneFile());
  EXPECT_EQ(SceneFileOf(nlohmann::json::parse(R"({"arm_start": [0, 0, 0, 0]})")),
            sim::World::DefaultSceneFile());
  EXPECT_EQ(SceneFileOf(nlohmann::json::parse(R"({"scene": "calibration.xml"})")),
            sim::World::ModelsDirectory() + "/calibration.xml");
  for (const char* bad :
       {R"({"scene": 3})", R"({"scene": "../models/home.xml"})", R"({"scene": "missing.xml"})",
        R"({"scene": "robot"})", R"({"scene": ""})"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(SceneFileOf(nlohmann::json::parse(bad)), cli::CliError);
  }
  // The calibration scenario parses (against the home scene too, as every
  // example scenario must).
  sim::World home(sim::World::DefaultSceneFile());
  EXPECT_NO_THROW(sim::ParseScenario(sim::ReadScenarioJson(kScenario), home));
}

// Renders the calibration scene at each configuration, as the tool would see it.
class RenderedViews : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    world_ = new sim::World(sim::World::ModelsDirectory() + "/calibration.xml");
    gl_ = new sim::HeadlessGlContext();
    gl_->MakeCurrent();
    renderer_ = new sim::CameraRenderer(world_->model(), world_->CameraId(),
                                        sim::PinholeIntrinsics::Reference());
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete gl_;
    delete world_;
  }
  static std::vector<BoardView> Render(const std::vector<ArmJoints>& configurations) {
    std::vector<BoardView> views;
    for (size_t i = 0; i < configurations.size(); ++i) {
      world_->SetArmPositions(configurations[i]);
      world_->Forward();
      cv::Mat rgb, bgr;
      renderer_->Render(world_->model(), world_->data(), &rgb);
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      views.push_back({"view_" + std::to_string(i), configurations[i], bgr});
    }
    return views;
  }
  static sim::World* world_;
  static sim::HeadlessGlContext* gl_;
  static sim::CameraRenderer* renderer_;
};
sim::World* RenderedViews::world_ = nullptr;
sim::HeadlessGlContext* RenderedViews::gl_ = nullptr;
sim::CameraRenderer* RenderedViews::renderer_ = nullptr;

TEST_F(RenderedViews, DefaultMovementsRecoverTheTrueCameraMount) {
  std::vector<ArmJoints> visit = {kStart};
  for (const ArmJoints& t : Targets(DefaultMovements(), kStart)) visit.push_back(t);
  const Result r = Calibrate(Render(visit), Settings{});
  ASSERT_TRUE(r.handeye_solved);
  EXPECT_TRUE(r.accepted) << (r.problems.empty() ? "" : r.problems.front());
  const Transform truth = world_->ee_T_cam_cm();
  const double t_mm = 10 * (r.ee_T_cam.translation() - truth.translation()).norm();
  const double rot_deg = AngleDeg(r.ee_T_cam.linear(), truth.linear());
  std::printf(
      "library, 25 rendered views: %.3f mm, %.4f deg off the truth; jackknife %.3f mm, %.4f deg\n",
      t_mm, rot_deg, 10 * r.translation_std_cm, r.rotation_std_rad * 180 / M_PI);
  EXPECT_LT(t_mm, 2.0);
  EXPECT_LT(rot_deg, 0.2);
  const CameraModel ref = ReferenceCamera();
  EXPECT_NEAR(r.camera.K(0, 0), ref.K(0, 0), 0.01 * ref.K(0, 0));
  EXPECT_NEAR(r.camera.K(1, 1), ref.K(1, 1), 0.01 * ref.K(1, 1));
  EXPECT_NEAR(r.camera.K(0, 2), ref.K(0, 2), 3.0);
  EXPECT_NEAR(r.camera.K(1, 2), ref.K(1, 2), 3.0);
  // Every view was used: the board's symmetric corner orders were resolved.
  for (const ViewReport& v : r.views) EXPECT_TRUE(v.used) << v.name << ": " << v.reject_reason;
}

TEST_F(RenderedViews, OneJointOnlyIsRefusedWithTheMovementToAdd) {
  // The wrist alone (module 4): every rotation is about one axis.
  std::vector<ArmJoints> visit;
  for (double d : {0.0, -0.08, -0.06, -0.04, -0.02, 0.02, 0.04, 0.06, 0.08})
    visit.push_back({0.0, 0.6, 0.0, -1.6 + d});
  const Result r = Calibrate(Render(visit), Settings{});
  EXPECT_FALSE(r.accepted);
  for (const ViewReport& v : r.views) EXPECT_TRUE(v.used) << v.name << ": " << v.reject_reason;
  std::string problems, advice;
  for (const std::string& p : r.problems) problems += p + "\n";
  for (const std::string& a : r.advice) advice += a + "\n";
  EXPECT_NE(problems.find("rotations about one axis only"), std::string::npos) << problems;
  EXPECT_NE(problems.find("module 4"), std::string::npos) << problems;  // the axis moved
  EXPECT_NE(advice.find("add movements of module"), std::string::npos) << advice;
  EXPECT_EQ(advice.find("add movements of module 4"), std::string::npos)
      << advice;  // not the same one
}

TEST_F(RenderedViews, ViewsWithoutTheBoardAreReportedNotFatal) {
  std::vector<ArmJoints> visit = {kStart,
                                  {0.0, 0.6, 0.0, -0.4}};  // the second looks far above the board
  const Result r = Calibrate(Render(visit), Settings{});
  EXPECT_FALSE(r.accepted);
  ASSERT_EQ(r.views.size(), 2u);
  EXPECT_FALSE(r.views[1].used);
  EXPECT_FALSE(r.views[1].reject_reason.empty());
  EXPECT_FALSE(r.problems.empty());
}

// ---------------------------------------------------------------------------
// The process, over LCM, against vsgrasp-sim.

// Starts vsgrasp-sim in the background on this test's LCM URL (set in the
// environment, which children inherit).
pid_t StartSim(const std::string& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd =
        std::string(VSGRASP_BIN_DIR) + "/vsgrasp-sim " + args + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

void StopSim(pid_t pid) {
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
}

class CalibrateHandEyeCliTest : public ::testing::Test {
 protected:
  void SetUpPort(int port) {
    setenv(
        "LCM_DEFAULT_URL",
        ("udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0&recv_buf_size=4194304").c_str(),
        1);
  }
};

TEST_F(CalibrateHandEyeCliTest, SimulatedCalibrationMatchesGroundTruth) {
  SetUpPort(7741);
  const std::string dir = TempDir("sim");
  const pid_t sim =
      StartSim("--fast --sync CALIBRATE --sync-startup-timeout 30 --scenario " + kScenario);
  const auto r = RunTool("vsgrasp-calibrate-handeye", "--sim-clock --ground-truth --camera-out " +
                                                          dir + "/camera.yaml --handeye-out " +
                                                          dir + "/handeye.json");
  StopSim(sim);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(r.out);
  EXPECT_TRUE(summary["written"].get<bool>());

  // The files perception and controller read.
  std::ifstream f(dir + "/handeye.json");
  const nlohmann::json handeye = nlohmann::json::parse(f);
  const Transform X = cli::TransformFromJson(handeye.at("ee_T_cam"), "ee_T_cam");
  sim::World world(sim::World::ModelsDirectory() + "/calibration.xml");
  const Transform truth = world.ee_T_cam_cm();
  const double t_mm = 10 * (X.translation() - truth.translation()).norm();
  const double rot_deg = AngleDeg(X.linear(), truth.linear());
  std::printf(
      "vsgrasp-calibrate-handeye on vsgrasp-sim: %.3f mm, %.4f deg off the model's ee_T_cam; %.1f "
      "s wall\n",
      t_mm, rot_deg, summary.value("wall_s", 0.0));
  EXPECT_LT(t_mm, 2.0);
  EXPECT_LT(rot_deg, 0.2);
  // The tool's own ground-truth check (SIM_GROUND_TRUTH) agrees.
  EXPECT_NEAR(summary["ground_truth_error"]["translation_mm"].get<double>(), t_mm, 0.05);

  const CameraModel camera = LoadCameraFile(dir + "/camera.yaml");
  const CameraModel ref = ReferenceCamera();
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.height, 480);
  EXPECT_NEAR(camera.K(0, 0), ref.K(0, 0), 0.01 * ref.K(0, 0));
  EXPECT_NEAR(camera.K(1, 1), ref.K(1, 1), 0.01 * ref.K(1, 1));
  EXPECT_NEAR(camera.K(0, 2), ref.K(0, 2), 3.0);
  EXPECT_NEAR(camera.K(1, 2), ref.K(1, 2), 3.0);
  std::filesystem::remove_all(dir);
}

TEST_F(CalibrateHandEyeCliTest, LostSimulatorHaltsAndFails) {
  SetUpPort(7742);
  const std::string dir = TempDir("lost");
  const pid_t sim = StartSim("--fast --sync CALIBRATE --scenario " + kScenario);
  // Kill the simulator a few seconds in, while the arm moves.
  const pid_t killer = fork();
  if (killer == 0) {
    sleep(4);
    kill(sim, SIGKILL);
    _exit(0);
  }
  const auto r = RunTool("vsgrasp-calibrate-handeye",
                         "--sim-clock --lost-timeout-s 1 --startup-timeout-s 10 --camera-out " +
                             dir + "/camera.yaml --handeye-out " + dir + "/handeye.json");
  waitpid(killer, nullptr, 0);
  StopSim(sim);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("lost the simulator"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("arm halted"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/handeye.json"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/camera.yaml"));
  std::filesystem::remove_all(dir);
}

TEST_F(CalibrateHandEyeCliTest, ModuleErrorHaltsAndFails) {
  SetUpPort(7745);
  const std::string dir = TempDir("module_error");
  // The calibration scenario with module 3 put in error 1.5 s in (mid-move).
  nlohmann::json scenario = sim::ReadScenarioJson(kScenario);
  scenario["faults"] = {{"module_error", {{"module_id", 3}, {"time_s", 1.5}}}};
  std::ofstream(dir + "/scenario.json") << scenario.dump();
  const pid_t sim = StartSim("--fast --sync CALIBRATE --scenario " + dir + "/scenario.json");
  const auto r = RunTool(
      "vsgrasp-calibrate-handeye",
      "--sim-clock --camera-out " + dir + "/camera.yaml --handeye-out " + dir + "/handeye.json");
  StopSim(sim);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("module 3 is in error"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("arm halted"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/handeye.json"));
  std::filesystem::remove_all(dir);
}

TEST_F(CalibrateHandEyeCliTest, NoArmDriverIsAClearError) {
  SetUpPort(7743);
  const auto r =
      RunTool("vsgrasp-calibrate-handeye", "--startup-timeout-s 0.5 --camera-out /tmp/x.yaml");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("no ARM_STATUS"), std::string::npos) << r.err;
}

TEST_F(CalibrateHandEyeCliTest, MalformedInputExitsTwo) {
  SetUpPort(7744);
  const std::string dir = TempDir("bad");
  {
    std::ofstream(dir + "/bad.json") << "{\"configurations\": [[0, 0, 0]]";
    std::ofstream(dir + "/short.json") << "{\"configurations\": [[0, 0, 0, 0]]}";
  }
  for (const std::string& args :
       {"--movements " + dir + "/bad.json", "--movements " + dir + "/short.json",
        "--movements " + dir + "/none.json", std::string("--board 1x3"),
        std::string("--board 3by3"), std::string("--square-mm -2"), std::string("--speed nan"),
        std::string("--distortion fisheye"), std::string("--frobnicate"),
        std::string("--save-images /nonexistent_dir"), "--from-views " + dir}) {
    SCOPED_TRACE(args);
    const auto r = RunTool("vsgrasp-calibrate-handeye", args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("vsgrasp-calibrate-handeye: error:"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vsgrasp::handeye_cal
