// The bus scheduler (drivers/arm/bus_scheduler.h): the FSTEP target formula, the
// cycle's order, the watchdog broadcast's period, and the bus budget: the worst
// cycle of 4 modules and a gripper stays below half of a 1 Mbit/s bus at 100 Hz.

#include "drivers/arm/bus_scheduler.h"

#include <gtest/gtest.h>

#include "common/can/bus_load.h"
#include "common/can/candump.h"

namespace vsgrasp {
namespace {

using namespace arm_driver;

ModuleModel Homed(int id, double position) {
  ModuleInfo info;
  info.id = id;
  info.position = position;
  info.limits = {-2, 2, 1.5, 3};
  info.state_word = m5::state::kHome;
  return ModuleModel(info, 5);
}

TEST(BusSchedulerTest, VelocityStepIsPositionPlusVelocityTimesDtPlusTenMs) {
  ModuleModel m = Homed(1, 0.5);
  m.SetVelocity(1.0, 0);
  // The first step: dt = the period.
  StepTarget s = VelocityStep(m, 0, 0.01);
  EXPECT_DOUBLE_EQ(s.target, 0.5 + 1.0 * 0.02);
  EXPECT_EQ(s.time_ms, 20);
  m.OnStepSent(1000000);
  s = VelocityStep(m, 1000000 + 15000, 0.01);  // 15 ms later
  EXPECT_NEAR(s.target, 0.5 + 0.025, 1e-12);
  EXPECT_EQ(s.time_ms, 25);
  s = VelocityStep(m, 1000000 + 500000, 0.01);  // a stall: dt capped at 50 ms
  EXPECT_NEAR(s.target, 0.5 + 0.06, 1e-12);
  EXPECT_EQ(s.time_ms, 60);
}

TEST(BusSchedulerTest, CommandsThenStartMoveThenReadsThenWatchdog) {
  std::vector<ModuleModel> models = {Homed(1, 0), Homed(2, 0), Homed(3, 0)};
  models[0].SetVelocity(0.1, 0);
  models[1].RequestHalt();
  ScheduleInput in;
  in.modules = &models;
  in.cycle = 2;
  in.now_utime = 40000;
  in.last_watchdog_utime = 0;
  CycleFrames c = ScheduleCycle(in);
  std::vector<std::string> text;
  for (const ScheduledFrame& f : c.frames) text.push_back(FormatCandumpFrame(f.frame));
  ASSERT_EQ(text.size(), 6u);
  EXPECT_EQ(text[0].substr(0, 8), "0E1#0B10");
  EXPECT_EQ(text[1], "0E2#02");
  EXPECT_EQ(text[2], "100#0F");
  EXPECT_EQ(text[3], "0C3#0A62");
  EXPECT_EQ(text[4], "0C3#0A27");  // round robin: cycle 2 of 3 modules
  EXPECT_EQ(text[5], "100#07");    // 40 ms since the last
  EXPECT_TRUE(c.watchdog_sent);
  in.now_utime = 30000;
  EXPECT_FALSE(ScheduleCycle(in).watchdog_sent);
}

TEST(BusSchedulerTest, WorstCycleStaysBelowHalfOfOneMegabit) {
  const CycleFrames worst = WorstCaseCycle(4, true);
  const CycleBudget b = BudgetOf(worst, 100, 1000000);
  // Per module SET 0x4F, SET 0x50, FRAMP_ACK (the gripper also ACT_FMAXCUR), one
  // ACT_STATE read, START_MOVE, WATCHDOG.
  EXPECT_EQ(b.requests, 4 * 3 + 4 + 1);
  EXPECT_EQ(b.replies, b.requests);
  EXPECT_EQ(b.broadcasts, 2);
  EXPECT_LT(b.load, 0.5);
  // The bits add up frame by frame (bus_load.h's worst-case stuffing).
  int bits = 0;
  for (const ScheduledFrame& f : worst.frames) {
    bits += CanFrameBits(f.frame, CanStuffing::kWorstCase);
    if (f.reply_dlc) bits += CanStandardFrameBits(f.reply_dlc, CanStuffing::kWorstCase);
  }
  EXPECT_EQ(b.bits, bits);
  EXPECT_DOUBLE_EQ(b.load, bits * 100.0 / 1e6);
  // The steady velocity cycle is lighter.
  EXPECT_LT(BudgetOf(VelocityCycle(4, true), 100, 1000000).bits, b.bits);
}

}  // namespace
}  // namespace vsgrasp
