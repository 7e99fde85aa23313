#include "simulator/sim_settings.h"

#include <gtest/gtest.h>

#include <string>

namespace vsgrasp::sim {
namespace {

settings::Tree Tree(const SimSettings& s) { return SimSettingsTable().Write(s); }

TEST(SimSettingsTest, DefaultsAreTheProcessDefaults) {
  const SimSettings s;
  const SimOptions o;
  EXPECT_EQ(s.sync_timeout_s, o.sync_timeout_s);
  EXPECT_EQ(s.sync_startup_timeout_s, o.sync_startup_timeout_s);
  EXPECT_EQ(s.late_frame_margin_s, o.late_frame_margin_s);
  EXPECT_EQ(s.clock_every_ms, o.clock_every_ticks);
}

TEST(SimSettingsTest, ShippedDefaultFileIsTheBuiltInDefault) {
  SimSettings from_file;
  settings::ReadFile(std::string(VSGRASP_SOURCE_DIR) + "/config/simulator/default.yaml",
                     SimSettingsTable(), &from_file);
  EXPECT_EQ(Tree(from_file), Tree(SimSettings()))
      << "config/simulator/default.yaml is out of date: regenerate it with vsgrasp-sim "
         "--print-config";
}

TEST(SimSettingsTest, RoundTripsAndNamesBadKeys) {
  SimSettings s;
  s.sync_timeout_s = 2.5;
  s.clock_every_ms = 10;
  SimSettings back;
  SimSettingsTable().Read(settings::TreeFromYaml(SimSettingsYaml(s), "written"), &back);
  EXPECT_EQ(Tree(back), Tree(s));
  try {
    SimSettingsTable().Read(settings::TreeFromYaml("clock_every_ms: 2000\n", "t"), &back);
    FAIL() << "no error";
  } catch (const settings::SettingsError& e) {
    EXPECT_EQ(std::string(e.what()), "clock_every_ms: 2000 is outside [0, 1000]");
  }
}

}  // namespace
}  // namespace vsgrasp::sim
