// The arm driver's settings file: the shipped default is --print-config's output
// (the built-in defaults), and bad files are refused with the key named.

#include "drivers/arm/arm_driver_settings.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace vsgrasp {
namespace {

using namespace arm_driver;

TEST(ArmDriverSettingsTest, ShippedDefaultIsTheBuiltInDefaults) {
  const std::string path = std::string(VSGRASP_SOURCE_DIR) + "/config/arm_driver/default.yaml";
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), ArmDriverSettingsYaml(ArmDriverSettings{}))
      << "regenerate with vsgrasp-arm-driver --print-config > " << path;
  const ArmDriverSettings s = LoadArmDriverSettings(path);
  EXPECT_EQ(s.arm_module_ids, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(s.gripper_module_id, 5);
}

TEST(ArmDriverSettingsTest, BadIdsAreRefused) {
  ArmDriverSettings s;
  settings::Tree t = settings::TreeFromYaml("arm_module_ids: [1, 2, 2]", "t");
  ArmDriverSettingsTable().Read(t, &s);
  EXPECT_THROW(CheckArmDriverSettings(s), settings::SettingsError);
  t = settings::TreeFromYaml("arm_module_ids: [1, 40]", "t");
  EXPECT_THROW(ArmDriverSettingsTable().Read(t, &s), settings::SettingsError);
  s = ArmDriverSettings{};
  s.gripper_module_id = 3;
  EXPECT_THROW(CheckArmDriverSettings(s), settings::SettingsError);
}

}  // namespace
}  // namespace vsgrasp
