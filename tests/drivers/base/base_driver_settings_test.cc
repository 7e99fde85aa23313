// vsgrasp-base-driver's settings file (drivers/base/base_driver_settings.h).

#include "drivers/base/base_driver_settings.h"

#include <gtest/gtest.h>

#include <string>

#include "simulator/base_driver.h"

namespace vsgrasp::drivers {
namespace {

settings::Tree Tree(const BaseDriverSettings& s) { return BaseDriverSettingsTable().Write(s); }

TEST(BaseDriverSettingsTest, ShippedDefaultFileIsTheBuiltInDefault) {
  BaseDriverSettings from_file;
  from_file.watchdog_s = 9;  // the file must set everything back
  from_file.geometry.max_v_m_s = 9;
  settings::ReadFile(std::string(VSGRASP_SOURCE_DIR) + "/config/base_driver/default.yaml",
                     BaseDriverSettingsTable(), &from_file);
  EXPECT_EQ(Tree(from_file), Tree(BaseDriverSettings()))
      << "config/base_driver/default.yaml is out of date: regenerate it with "
         "vsgrasp-base-driver --print-config > config/base_driver/default.yaml";
}

// The real base obeys what the simulated one does: the same limits and watchdog.
TEST(BaseDriverSettingsTest, LimitsAndWatchdogAreTheSimulatedBasesOwn) {
  const BaseDriverSettings s;
  const sim::BaseLimits sim;
  EXPECT_EQ(s.geometry.max_v_m_s, sim.max_v_m_s);
  EXPECT_EQ(s.geometry.max_w_rad_s, sim.max_w_rad_s);
  EXPECT_EQ(s.watchdog_s, sim.watchdog_s);
}

TEST(BaseDriverSettingsTest, RoundTripsAndNamesBadKeys) {
  BaseDriverSettings s;
  s.geometry.track_width_m = 0.5;
  s.connect.max_attempts = 3;
  s.battery_low_v = 11.5;
  BaseDriverSettings back;
  BaseDriverSettingsTable().Read(settings::TreeFromYaml(BaseDriverSettingsYaml(s), "written"),
                                 &back);
  EXPECT_EQ(Tree(back), Tree(s));
  try {
    BaseDriverSettingsTable().Read(settings::TreeFromYaml("geometry:\n  max_v_m_s: -1\n", "t"),
                                   &back);
    FAIL() << "no error";
  } catch (const settings::SettingsError& e) {
    EXPECT_NE(std::string(e.what()).find("geometry.max_v_m_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(BaseDriverSettingsTable().Read(settings::TreeFromYaml("watchdog: 1\n", "t"), &back),
               settings::SettingsError);
  BaseDriverSettings bad;
  bad.reconnect_after_s = 0.1;  // before the comm fault
  EXPECT_THROW(ValidateBaseDriverSettings(bad), settings::SettingsError);
}

}  // namespace
}  // namespace vsgrasp::drivers
