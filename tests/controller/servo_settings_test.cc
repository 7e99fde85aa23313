#include "controller/servo_settings.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace vsgrasp {
namespace {

using settings::SettingsError;
using settings::TreeFromYaml;

settings::Tree Tree(const ServoConfig& c) { return ServoSettingsTable().Write(c); }

std::string Error(const std::string& yaml) {
  ServoConfig c;
  try {
    ServoSettingsTable().Read(TreeFromYaml(yaml, "t"), &c);
  } catch (const SettingsError& e) {
    return e.what();
  }
  return "";
}

TEST(ServoSettingsTest, ShippedDefaultFileIsTheBuiltInDefault) {
  EXPECT_EQ(Tree(LoadServoConfig("default")), Tree(ServoConfig()))
      << "config/controller/default.yaml is out of date: regenerate it with "
         "vsgrasp-controller --print-config > config/controller/default.yaml";
}

TEST(ServoSettingsTest, PaperIsTheReferencesConfiguration) {
  const ServoConfig paper = LoadServoConfig("paper");
  EXPECT_TRUE(paper.look_and_move.use_ransac);
  EXPECT_FALSE(paper.depth_from_desired_grasp);
  EXPECT_FALSE(paper.look_plane_from_view);
  EXPECT_EQ(paper.gains.desired_depth_cm, 25.0);  // docs/method.md §5's Z*
  // Everything else is the default: the two configurations compare the servo.
  ServoConfig expected;
  expected.look_and_move.use_ransac = true;
  expected.depth_from_desired_grasp = false;
  expected.look_plane_from_view = false;
  EXPECT_EQ(Tree(paper), Tree(expected));
}

TEST(ServoSettingsTest, EverySettingRoundTripsBitForBit) {
  ServoConfig c;
  c.rate_hz = 50;
  c.camera.fx = 801.25;
  c.ee_T_cam.translation() = Eigen::Vector3d(0.1 + 0.2, -6, 1.0 / 3.0);
  c.gains.lambda = 0.123456789012345678;
  c.grasp.force_n[3] = 31.5;
  c.grasp.candidate_styles[5].roll_rad = 0.25;
  c.arm_limits.modules[1].max_velocity_rad_s = 1.25;
  c.look_and_move.ransac.seed = 42;
  c.survey.min_k = 0.75;
  c.search_arm_rad = Eigen::Vector3d(0.8, 0.1, -0.7);
  c.look_plane_from_view = false;
  c.max_recenters = 1;
  const std::string yaml = ServoConfigYaml(c, "test");
  ServoConfig back;
  ServoSettingsTable().Read(TreeFromYaml(yaml, "written"), &back);
  EXPECT_EQ(Tree(back), Tree(c)) << yaml;
  EXPECT_TRUE(back.ee_T_cam.isApprox(c.ee_T_cam, 0.0));
  EXPECT_NE(Tree(back), Tree(ServoConfig()));
}

TEST(ServoSettingsTest, TheFileIsGroupedByPhaseAndDocumented) {
  const std::string yaml = ServoConfigYaml(ServoConfig(), "title");
  for (const char* heading :
       {"\nsafety:\n", "\nsearch:\n", "\napproach:\n", "\nlook:\n", "\nmove:\n", "\ngripper:\n",
        "\nlift:\n", "\ndeliver:\n", "\ngains:\n"}) {
    EXPECT_NE(yaml.find(heading), std::string::npos) << heading;
  }
  EXPECT_NE(yaml.find("  # raise the grasp centre straight up by this [cm]\n  lift_cm: 8.0\n"),
            std::string::npos)
      << yaml;
}

TEST(ServoSettingsTest, BadFilesNameTheKey) {
  EXPECT_EQ(Error("lift:\n  lift_mm: 3\n"),
            "lift.lift_mm: unknown setting (known here: lift_cm, hold_s)");
  EXPECT_EQ(Error("look: {look_plane_from_view: yes}\n"),
            "look.look_plane_from_view: expected true or false, got 'yes'");
  EXPECT_EQ(Error("rate_hz: 0\n"), "rate_hz: 0.0 is outside [1.0, 2000.0]");
  EXPECT_EQ(Error("search: {search_arm_rad: [0.9, 0]}\n"),
            "search.search_arm_rad: expected a list of 3 numbers");
  EXPECT_EQ(Error("grasp: {force_n: {X: 3}}\n"),
            "grasp.force_n.X: unknown setting (known here: H, L, M, S, T)");
  EXPECT_EQ(Error("arm_limits: {modules: [{min_position_rad: 1, max_position_rad: 0}, {}, {}]}\n"),
            "arm_limits.modules[0]: min_position_rad must be below max_position_rad");
  EXPECT_EQ(Error("look_and_move: {ransac: {seed: -1}}\n"),
            "look_and_move.ransac.seed: expected a whole number >= 0");
  EXPECT_NE(Error("ee_T_cam: {T: [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\n")
                .find("ee_T_cam"),
            std::string::npos);
  EXPECT_NE(Error("lift_cm: 3\n").find("lift_cm: unknown setting"), std::string::npos)
      << "keys live in their group";
}

TEST(ServoSettingsTest, NamesAreFilesOfConfigController) {
  EXPECT_EQ(ServoSettingsPath("paper"),
            std::string(VSGRASP_SOURCE_DIR) + "/config/controller/paper.yaml");
  EXPECT_EQ(ServoSettingsPath("my.yaml"), "my.yaml");
  EXPECT_EQ(ServoSettingsPath("/tmp/x"), "/tmp/x");
  try {
    LoadServoConfig("no_such_settings");
    FAIL() << "no error";
  } catch (const SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_settings.yaml: cannot be read"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vsgrasp
