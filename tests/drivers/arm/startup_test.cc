// The start-up machine (drivers/arm/startup.h) and RunStartup over the scripted bus:
// every module answers; one is missing (refused, its id named); unhomed modules
// reported; frames that answer nothing asked are ignored; no motion frame ever.

#include "drivers/arm/startup.h"

#include <gtest/gtest.h>

#include "common/can/candump.h"
#include "drivers/arm/bus_io.h"
#include "tests/drivers/arm/scripted_m5_bus.h"

namespace vsgrasp {
namespace {

using arm_driver::ModuleInfo;
using arm_driver::RunStartup;
using arm_driver::Startup;
using arm_driver::StartupError;

test::ScriptedModule Module(int id, double position) {
  test::ScriptedModule m;
  m.id = id;
  m.position = position;
  m.version = static_cast<uint16_t>(0x4600 + id);
  m.min_pos = -1.5 - 0.1 * id;
  m.max_pos = 1.5 + 0.1 * id;
  m.max_vel = 1.0 + id;
  m.max_acc = 2.0 + id;
  return m;
}

TEST(StartupTest, ReadsVersionLimitsPositionAndStateOfEveryModule) {
  test::ScriptedBus bus;
  for (int id : {2, 3, 4}) bus.modules().Add(Module(id, 0.25 * id));
  std::vector<int> unhomed;
  const std::vector<ModuleInfo> infos = RunStartup(&bus, {2, 3, 4}, 1.0, 0.05, &unhomed);
  ASSERT_EQ(infos.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const int id = static_cast<int>(i) + 2;
    EXPECT_EQ(infos[i].id, id);
    EXPECT_EQ(infos[i].version, 0x4600 + id);
    EXPECT_FLOAT_EQ(infos[i].limits.min_position, -1.5f - 0.1f * id);
    EXPECT_FLOAT_EQ(infos[i].limits.max_position, 1.5f + 0.1f * id);
    EXPECT_FLOAT_EQ(infos[i].limits.max_velocity, 1.0f + id);
    EXPECT_FLOAT_EQ(infos[i].limits.max_acceleration, 2.0f + id);
    EXPECT_FLOAT_EQ(infos[i].position, 0.25f * id);
    EXPECT_EQ(infos[i].state_word, bus.modules()[id].StateWord());
  }
  EXPECT_TRUE(unhomed.empty());
  // Reads only: no command, write or motion frame (0x0E0 + id), no broadcast.
  for (const CanFrame& f : bus.sent()) {
    EXPECT_GE(f.id, 0x0C1u);
    EXPECT_LE(f.id, 0x0DFu) << FormatCandumpFrame(f);
  }
  // DEF_VERSION first for each module.
  EXPECT_EQ(FormatCandumpFrame(bus.sent()[0]), "0C2#0A1D");
}

TEST(StartupTest, AMissingModuleIsRefusedWithItsId) {
  test::ScriptedBus bus;
  bus.modules().Add(Module(1, 0));
  bus.modules().Add(Module(2, 0));
  try {
    RunStartup(&bus, {1, 2, 3}, 0.1, 0.02, nullptr);
    FAIL() << "start-up succeeded without module 3";
  } catch (const StartupError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("module 3 did not answer DEF_VERSION (0x1D) within 0.1 s"),
              std::string::npos)
        << what;
  }
  // A module that answers its version but not the rest is named with the read.
  test::ScriptedBus bus2;
  bus2.modules().Add(Module(1, 0));
  bus2.modules()[1].lose_every = 1;  // every reply lost
  EXPECT_THROW(RunStartup(&bus2, {1}, 0.05, 0.01, nullptr), StartupError);
}

TEST(StartupTest, UnhomedModulesAreReported) {
  test::ScriptedBus bus;
  for (int id : {1, 2, 3}) bus.modules().Add(Module(id, 0));
  bus.modules()[1].homed = false;
  bus.modules()[3].homed = false;
  std::vector<int> unhomed;
  RunStartup(&bus, {1, 2, 3}, 1.0, 0.05, &unhomed);
  EXPECT_EQ(unhomed, (std::vector<int>{1, 3}));
}

TEST(StartupTest, MachineRepeatsUnansweredReadsAndIgnoresOtherFrames) {
  Startup s({5}, 1.0, 0.1);
  std::vector<CanFrame> out;
  s.Poll(0, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(FormatCandumpFrame(out[0]), "0C5#0A1D");
  out.clear();
  s.Poll(50000, &out);  // 50 ms: not yet repeated
  EXPECT_TRUE(out.empty());
  s.Poll(100000, &out);
  EXPECT_EQ(out.size(), 1u);
  // Garbage, a reply of another module, a reply to another read: ignored.
  s.OnFrame(ParseCandumpFrame("0A5#55AA").frame);
  s.OnFrame(ParseCandumpFrame("0A6#0A1D1246").frame);
  s.OnFrame(ParseCandumpFrame("0A5#0A3C00000000").frame);
  EXPECT_EQ(s.ignored_frames(), 3);
  s.OnFrame(ParseCandumpFrame("0A5#0A1D1246").frame);  // version 0x4612
  out.clear();
  s.Poll(110000, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(FormatCandumpFrame(out[0]), "0C5#0A45");  // then the limits
  EXPECT_EQ(s.modules()[0].version, 0x4612);
  s.Poll(1200000, &out);
  EXPECT_EQ(s.status(), Startup::Status::kFailed);
  EXPECT_NE(s.error().find("module 5 did not answer ACT_FMINPOS (0x45)"), std::string::npos)
      << s.error();
}

TEST(StartupTest, UnusableLimitsAreRefused) {
  test::ScriptedBus bus;
  test::ScriptedModule m = Module(1, 0);
  m.max_vel = 0;
  bus.modules().Add(m);
  try {
    RunStartup(&bus, {1}, 1.0, 0.05, nullptr);
    FAIL();
  } catch (const StartupError& e) {
    EXPECT_NE(std::string(e.what()).find("module 1 reports unusable limits"), std::string::npos);
  }
}

}  // namespace
}  // namespace vsgrasp
