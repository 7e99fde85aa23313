// ArmDriver against the scripted M5 bus (driver_fixture.h): the frames each LCM
// command puts on the bus (golden candump -L sequences), the watchdogs, limits,
// e-stop, communication loss, module errors, the gripper, and ARM_STATUS against the
// modules' own replies. lcmtypes/README.md and the simulator (simulator/sim_process.cc,
// powercube_module.h) are the reference for the semantics.

#include "drivers/arm/arm_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/m5/state_word.h"
#include "tests/drivers/arm/driver_fixture.h"

namespace vsgrasp {
namespace {

using test::Contains;
using test::CountPrefix;
using test::DriverFixture;
using test::Mode;
using test::Ramp;
using test::Velocity;
using vsgrasp_lcm::arm_module_command_t;
using vsgrasp_lcm::arm_module_status_t;
using vsgrasp_lcm::gripper_command_t;
namespace st = m5::state;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

TEST(ArmDriverTest, VelocityCommandIsFstepAckPerModuleThenStartMoveGolden) {
  DriverFixture f;
  f.Start();
  f.Command({Velocity(2, 0.5), Velocity(3, -0.25)});
  f.Cycle();
  // The whole first cycle, both directions, as candump -L prints it. FSTEP_ACK (0x10)
  // targets pos + v (dt + 10 ms) with dt = the 10 ms period on the first step:
  // 0.2 + 0.5 * 0.02 = 0.21 (3E0A573E as the float is little-endian after
  // 0.2f's rounding), 0.3 - 0.25 * 0.02 = 0.295, in 20 ms (1400). START_MOVE follows
  // the motions; the idle modules get ACT_FPOSSTATEDIO reads; module 1 (round robin,
  // cycle 0) its state word (HOME | BRAKEACTIVE | RAMP_END = 0x8202); the watchdog
  // broadcast is due on the first cycle.
  const std::vector<std::string> expected = {
      "(0.000000) can0 0E2#0B103E0A573E1400",
      "(0.000000) can0 0A2#0B10CDCC4C3E2000",
      "(0.000000) can0 0E3#0B103E0A973E1400",
      "(0.000000) can0 0A3#0B109A99993E2000",
      "(0.000000) can0 100#0F",
      "(0.000000) can0 0C1#0A62",
      "(0.000000) can0 0A1#0A62CDCCCC3D2000",
      "(0.000000) can0 0C4#0A62",
      "(0.000000) can0 0A4#0A62CDCCCC3E2000",
      "(0.000000) can0 0C5#0A62",
      "(0.000000) can0 0A5#0A6296438B3D2000",
      "(0.000000) can0 0C1#0A27",
      "(0.000000) can0 0A1#0A2702820000",
      "(0.000000) can0 100#07",
  };
  EXPECT_EQ(f.bus.TakeLog(), expected);
  EXPECT_EQ(f.last_stats.replies, 6);
  EXPECT_EQ(f.last_stats.garbage, 0);

  // The modules move together from START_MOVE; each next step starts from the
  // acknowledged position, dt measured from the previous step.
  std::vector<std::string> second = f.Cycle();
  ASSERT_GE(second.size(), 3u);
  EXPECT_EQ(second[0].substr(0, 8), "0E2#0B10");
  EXPECT_EQ(second[1].substr(0, 8), "0E3#0B10");
  EXPECT_EQ(second[2], "100#0F");
  f.Cycles(30);  // the controller repeats nothing: the driver watchdog halts them at 250 ms
  f.Command({Velocity(2, 0.5), Velocity(3, -0.25)});  // ignored: halted until RESET
  EXPECT_FALSE(Contains(f.Cycles(3), "0E2#0B10"));
}

TEST(ArmDriverTest, RampAndEstopCyclesGolden) {
  DriverFixture f;
  f.Start();
  f.Cycles(4);  // the watchdog broadcast went out at cycle 0; the next is due at cycle 4
  f.bus.TakeLog();
  // POSITION_RAMP of module 3 to -0.5 rad at 0.25 rad/s, 0.5 rad/s^2: the ramp
  // parameters, then FRAMP_ACK (0x0E), START_MOVE; the other modules' reads; ACT_STATE
  // of module 5 (cycle 4 of 5); the watchdog (40 ms after the last).
  f.Command({Ramp(3, -0.5, 0.25, 0.5)});
  f.Cycle();
  const std::vector<std::string> ramp = {
      "(0.040000) can0 0E3#084F0000803E",
      "(0.040000) can0 0A3#084F64",
      "(0.040000) can0 0E3#08500000003F",
      "(0.040000) can0 0A3#085064",
      "(0.040000) can0 0E3#0B0E000000BF",
      "(0.040000) can0 0A3#0B0E9A99993E2000",
      "(0.040000) can0 100#0F",
      "(0.040000) can0 0C1#0A62",
      "(0.040000) can0 0A1#0A62CDCCCC3D2000",
      "(0.040000) can0 0C2#0A62",
      "(0.040000) can0 0A2#0A62CDCC4C3E2000",
      "(0.040000) can0 0C4#0A62",
      "(0.040000) can0 0A4#0A62CDCCCC3E2000",
      "(0.040000) can0 0C5#0A62",
      "(0.040000) can0 0A5#0A6296438B3D2000",
      "(0.040000) can0 0C5#0A27",
      "(0.040000) can0 0A5#0A2702820000",
      "(0.040000) can0 100#07",
  };
  EXPECT_EQ(f.bus.TakeLog(), ramp);
  // E-stop: HALT to every module in the next cycle, each acknowledged, no motion and
  // no START_MOVE; the round robin's ACT_STATE of module 1 now shows HALT (0x8206).
  vsgrasp_lcm::estop_t estop{};
  estop.engaged = true;
  f.driver->OnEstop(estop);
  f.Cycle();
  const std::vector<std::string> halt = {
      "(0.050000) can0 0E1#02", "(0.050000) can0 0A1#02",   "(0.050000) can0 0E2#02",
      "(0.050000) can0 0A2#02", "(0.050000) can0 0E3#02",   "(0.050000) can0 0A3#02",
      "(0.050000) can0 0E4#02", "(0.050000) can0 0A4#02",   "(0.050000) can0 0E5#02",
      "(0.050000) can0 0A5#02", "(0.050000) can0 0C1#0A27", "(0.050000) can0 0A1#0A2706820000",
  };
  EXPECT_EQ(f.bus.TakeLog(), halt);
}

TEST(ArmDriverTest, ModulesTheControllerDidNotNameNeverMove) {
  DriverFixture f;
  f.Start();
  const std::vector<std::string> frames = f.Cycles(20);
  EXPECT_FALSE(Contains(frames, "0E")) << "a command or motion frame without a command";
  EXPECT_FALSE(Contains(frames, "100#0F"));
  EXPECT_EQ(CountPrefix(frames, "100#07"), 5);  // the watchdog every 40 ms: 0, 40, ..., 160
  // A command to module 2 moves module 2 only.
  f.Command({Velocity(2, 0.1)});
  const std::vector<std::string> one = f.Cycle();
  EXPECT_TRUE(Contains(one, "0E2#0B10"));
  for (const char* other : {"0E1#", "0E3#", "0E4#", "0E5#"}) EXPECT_FALSE(Contains(one, other));
}

TEST(ArmDriverTest, VelocityWatchdogHaltsAfter250MsWithoutACommand) {
  DriverFixture f;
  f.Start();
  f.Command({Velocity(2, 0.3)});
  const int64_t commanded = f.now_utime;
  int halt_cycle_ms = -1;
  for (int i = 0; i < 40 && halt_cycle_ms < 0; ++i) {
    const std::vector<std::string> frames = f.Cycle();
    if (Contains(frames, "0E2#02")) {
      halt_cycle_ms = static_cast<int>((f.now_utime - commanded) / 1000);
      EXPECT_FALSE(Contains(frames, "0E2#0B")) << "a step in the halting cycle";
    } else {
      EXPECT_TRUE(Contains(frames, "0E2#0B10"));
    }
  }
  // The first cycle more than 250 ms after the command.
  EXPECT_EQ(halt_cycle_ms, 260);
  const auto status = f.driver->ArmStatus(f.now_utime);
  EXPECT_TRUE(status.modules[1].state & st::kError);
  EXPECT_EQ(status.modules[1].error_code, arm_module_status_t::ERROR_WATCHDOG);
  EXPECT_EQ(f.driver->rejected(), 0);  // a watchdog is no refused command
  // A command every cycle keeps it going.
  f.Command({Mode(2, arm_module_command_t::MODE_RESET)});
  f.Cycle();
  for (int i = 0; i < 40; ++i) {
    f.Command({Velocity(2, 0.1)});
    EXPECT_FALSE(Contains(f.Cycle(), "0E2#02"));
  }
}

TEST(ArmDriverTest, TargetBeyondALimitIsRefusedCountedAndNeverSent) {
  DriverFixture f;
  f.Start();
  f.Command({Ramp(2, 2.5)});  // max 2 rad
  EXPECT_EQ(f.driver->rejected(), 1);
  std::vector<std::string> frames = f.Cycle();
  EXPECT_FALSE(Contains(frames, "0E2#0B")) << "a motion with the refused target";
  EXPECT_FALSE(Contains(frames, "0E2#08")) << "ramp parameters for the refused target";
  // As the simulator's module: it enters error (BEYOND_SOFT) and stops.
  EXPECT_TRUE(Contains(frames, "0E2#02"));
  auto status = f.driver->ArmStatus(f.now_utime);
  EXPECT_EQ(status.modules[1].state & (st::kError | st::kBeyondSoft), st::kError | st::kBeyondSoft);
  EXPECT_EQ(status.modules[1].error_code, arm_module_status_t::ERROR_POSITION_LIMIT);
  // Ignored until RESET (not counted: well formed).
  f.Command({Ramp(2, 1.0)});
  EXPECT_FALSE(Contains(f.Cycles(2), "0E2#0B"));
  EXPECT_EQ(f.driver->rejected(), 1);
  f.Command({Mode(2, arm_module_command_t::MODE_RESET)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E2#00"));
  status = f.driver->ArmStatus(f.now_utime);
  EXPECT_FALSE(status.modules[1].state & st::kError);
  // A valid ramp: ramp velocity 0.5, acceleration 0 = the module's 3, then FRAMP_ACK 1.0.
  f.Command({Ramp(2, 1.0, 0.5, 0)});
  frames = f.Cycle();
  ASSERT_GE(frames.size(), 4u);
  EXPECT_EQ(frames[0], "0E2#084F0000003F");
  EXPECT_EQ(frames[1], "0E2#085000004040");  // 3.0f
  EXPECT_EQ(frames[2], "0E2#0B0E0000803F");
  EXPECT_EQ(frames[3], "100#0F");
  // Repeated every cycle by the controller: sent once.
  f.Command({Ramp(2, 1.0, 0.5, 0)});
  EXPECT_FALSE(Contains(f.Cycle(), "0E2#0B"));

  // A velocity above the module's maximum (1.5 rad/s).
  f.Command({Velocity(3, 1.6)});
  EXPECT_EQ(f.driver->rejected(), 2);
  EXPECT_FALSE(Contains(f.Cycle(), "0E3#0B"));
  EXPECT_EQ(f.driver->ArmStatus(f.now_utime).modules[2].error_code,
            arm_module_status_t::ERROR_VELOCITY_LIMIT);

  // A velocity whose step would pass the limit: module 4 at 0.4, limits moved close.
  DriverFixture g;
  g.bus.modules()[4].max_pos = 0.405;
  g.Start();
  g.Command({Velocity(4, 1.0)});  // 0.4 + 1.0 * 0.02 > 0.405
  EXPECT_FALSE(Contains(g.Cycle(), "0E4#0B"));
  EXPECT_EQ(g.driver->rejected(), 1);
  EXPECT_EQ(g.driver->ArmStatus(g.now_utime).modules[3].error_code,
            arm_module_status_t::ERROR_POSITION_LIMIT);

  // A module stopped a hair beyond its limit may step back, or hold, but not go on.
  DriverFixture h;
  h.bus.modules()[4].max_pos = 0.3999;
  h.Start();
  h.Command({Velocity(4, -0.2)});
  EXPECT_TRUE(Contains(h.Cycle(), "0E4#0B10"));
  h.Command({Velocity(4, 0.0)});
  EXPECT_TRUE(Contains(h.Cycle(), "0E4#0B10"));
  EXPECT_EQ(h.driver->rejected(), 0);
}

TEST(ArmDriverTest, MalformedCommandsAreIgnoredWholeAndCounted) {
  DriverFixture f;
  f.Start();
  f.Command({Velocity(2, 0.1), Velocity(3, kNan)});
  EXPECT_EQ(f.driver->rejected(), 1);
  EXPECT_NE(f.driver->last_rejection().find("non-finite"), std::string::npos);
  f.Command({Ramp(2, std::numeric_limits<double>::infinity())});
  f.Command({Velocity(2, 0.1), Velocity(9, 0.1)});  // id 9: not configured
  f.Command({Velocity(5, 0.1)});                    // the gripper is no arm module
  f.Command({Velocity(2, 0.1), Velocity(2, 0.2)});  // twice
  f.Command({Mode(2, 42)});                         // no such mode
  vsgrasp_lcm::arm_command_t bad{};
  bad.num_modules = 2;
  bad.modules = {Velocity(2, 0.1)};
  f.driver->OnArmCommand(bad, f.now_utime);
  EXPECT_EQ(f.driver->rejected(), 7);
  // Nothing of any of them was obeyed.
  EXPECT_FALSE(Contains(f.Cycles(3), "0E"));
}

TEST(ArmDriverTest, EstopHaltsEveryModuleWithinOneCycleAndRefusesMotionUntilReleasedAndReset) {
  DriverFixture f;
  f.Start();
  f.Command({Velocity(1, 0.1), Velocity(2, 0.1), Velocity(3, 0.1), Velocity(4, 0.1)});
  f.Cycle();
  vsgrasp_lcm::estop_t estop{};
  estop.engaged = true;
  f.driver->OnEstop(estop);
  std::vector<std::string> frames = f.Cycle();
  for (const char* halt : {"0E1#02", "0E2#02", "0E3#02", "0E4#02", "0E5#02"})
    EXPECT_TRUE(Contains(frames, halt)) << halt;
  EXPECT_FALSE(Contains(frames, "100#0F"));
  EXPECT_EQ(CountPrefix(frames, "0E"), 5);  // the halts and nothing else
  // Acknowledged: not repeated. Motion, RESET and HOME refused while engaged.
  f.Command({Velocity(1, 0.1), Mode(2, arm_module_command_t::MODE_RESET),
             Mode(3, arm_module_command_t::MODE_HOME)});
  gripper_command_t move{};
  move.mode = gripper_command_t::MODE_MOVE;
  move.width_m = 0.03;
  f.driver->OnGripperCommand(move, f.now_utime);
  EXPECT_FALSE(Contains(f.Cycles(5), "0E"));
  EXPECT_EQ(f.driver->rejected(), 0);
  // Released: still halted until RESET, as the simulator's modules.
  estop.engaged = false;
  f.driver->OnEstop(estop);
  f.Command({Velocity(1, 0.1)});
  EXPECT_FALSE(Contains(f.Cycles(2), "0E1#0B"));
  f.Command({Mode(1, arm_module_command_t::MODE_RESET)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E1#00"));
  f.Command({Velocity(1, 0.1)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E1#0B10"));
}

TEST(ArmDriverTest, SilentModuleIsCommErrorAfterFiveCyclesAndStaysInErrorUntilReset) {
  DriverFixture f;
  f.Start();
  f.bus.modules()[3].silent = true;
  for (int i = 0; i < 4; ++i) f.Cycle();
  EXPECT_FALSE(f.driver->ArmStatus(f.now_utime).modules[2].state & st::kCommError);
  f.Cycle();  // the fifth silent cycle: 50 ms at 100 Hz
  auto status = f.driver->ArmStatus(f.now_utime);
  EXPECT_EQ(status.modules[2].state & (st::kCommError | st::kError), st::kCommError | st::kError);
  EXPECT_EQ(status.modules[2].error_code, arm_module_status_t::ERROR_COMMUNICATION);
  EXPECT_FALSE(status.modules[1].state & st::kCommError);
  EXPECT_EQ(f.driver->comm_errors(), 1);
  EXPECT_EQ(f.driver->comm_lost_ids(), std::vector<int>{3});
  // Motion refused; the HALT is repeated until the module hears it.
  f.Command({Velocity(3, 0.1)});
  std::vector<std::string> frames = f.Cycle();
  EXPECT_TRUE(Contains(frames, "0E3#02"));
  EXPECT_FALSE(Contains(frames, "0E3#0B"));
  // It answers again: COMM_ERROR goes, the error stays until RESET.
  f.bus.modules()[3].silent = false;
  f.Cycles(2);
  status = f.driver->ArmStatus(f.now_utime);
  EXPECT_FALSE(status.modules[2].state & st::kCommError);
  EXPECT_TRUE(status.modules[2].state & st::kError);
  EXPECT_TRUE(f.driver->comm_lost_ids().empty());
  f.Command({Mode(3, arm_module_command_t::MODE_RESET)});
  f.Cycles(2);
  EXPECT_FALSE(f.driver->ArmStatus(f.now_utime).modules[2].state & st::kError);
  f.Command({Velocity(3, 0.1)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E3#0B10"));
}

TEST(ArmDriverTest, AnUnpluggedAdapterPutsEveryModuleInCommErrorAndNeverCrashes) {
  DriverFixture f;
  f.Start();
  f.Command({Velocity(2, 0.1)});
  f.Cycle();
  f.bus.unplugged = true;
  for (int i = 0; i < 5; ++i) {
    f.Command({Velocity(2, 0.1)});
    f.Cycle();
    EXPECT_GT(f.last_stats.send_errors, 0);
  }
  EXPECT_EQ(f.driver->comm_lost_ids(), (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(f.driver->comm_errors(), 5);
  // Plugged back: the HALTs go out first; motion waits for RESET.
  f.bus.unplugged = false;
  const std::vector<std::string> frames = f.Cycle();
  for (const char* halt : {"0E1#02", "0E2#02", "0E3#02", "0E4#02", "0E5#02"})
    EXPECT_TRUE(Contains(frames, halt)) << halt;
  EXPECT_TRUE(f.driver->comm_lost_ids().empty());
}

TEST(ArmDriverTest, GarbageRepliesAreCountedAndAreNoAnswer) {
  DriverFixture f;
  f.Start();
  f.bus.modules()[2].garbage = true;
  f.Cycles(5);
  EXPECT_GT(f.last_stats.garbage, 0);
  EXPECT_TRUE(f.driver->ArmStatus(f.now_utime).modules[1].state & st::kCommError);
}

TEST(ArmDriverTest, OneReplyInTwoLostIsNoCommError) {
  DriverFixture f;
  f.Start();
  f.bus.modules()[2].lose_every = 2;
  f.Command({Velocity(2, 0.1)});
  for (int i = 0; i < 20; ++i) {
    f.Command({Velocity(2, 0.1)});
    f.Cycle();
  }
  EXPECT_EQ(f.driver->comm_errors(), 0);
  EXPECT_FALSE(f.driver->ArmStatus(f.now_utime).modules[1].state & st::kError);
}

TEST(ArmDriverTest, ModuleInErrorRefusesMotionUntilReset) {
  DriverFixture f;
  f.Start();
  f.bus.modules()[4].error = true;  // the module faults by itself
  f.Cycle();                        // its ACT_FPOSSTATEDIO short state says ERROR
  auto status = f.driver->ArmStatus(f.now_utime);
  EXPECT_TRUE(status.modules[3].state & st::kError);
  f.Command({Velocity(4, 0.1)});
  EXPECT_FALSE(Contains(f.Cycles(6), "0E4#0B"));
  EXPECT_TRUE(f.driver->ArmStatus(f.now_utime).modules[3].state & st::kError);
  f.Command({Mode(4, arm_module_command_t::MODE_RESET)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E4#00"));
  EXPECT_FALSE(f.bus.modules()[4].error);
  f.Command({Velocity(4, 0.1)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E4#0B10"));
  EXPECT_FALSE(f.driver->ArmStatus(f.now_utime).modules[3].state & st::kError);
}

TEST(ArmDriverTest, UnhomedModuleIsReportedAndMustHomeBeforeMoving) {
  DriverFixture f;
  f.bus.modules()[4].homed = false;
  f.bus.modules()[4].position = 0.05;
  f.Start();
  EXPECT_EQ(f.unhomed, std::vector<int>{4});
  f.Command({Velocity(4, 0.1)});
  EXPECT_EQ(f.driver->rejected(), 1);
  EXPECT_EQ(f.driver->ArmStatus(f.now_utime).modules[3].error_code,
            arm_module_status_t::ERROR_NOT_HOMED);
  f.Command({Mode(4, arm_module_command_t::MODE_RESET)});
  f.Cycle();
  f.Command({Mode(4, arm_module_command_t::MODE_HOME)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E4#01"));
  f.Cycles(20);  // 0.05 rad at 0.75 rad/s, then read back in the round robin
  const auto status = f.driver->ArmStatus(f.now_utime);
  EXPECT_TRUE(status.modules[3].state & st::kHome);
  EXPECT_NEAR(status.modules[3].position_rad, 0.0, 1e-6);
  f.Command({Velocity(4, 0.1)});
  EXPECT_TRUE(Contains(f.Cycle(), "0E4#0B10"));
}

TEST(ArmDriverTest, ArmStatusIsTheModulesRepliesBitForBit) {
  DriverFixture f;
  f.Start();
  f.Command({Ramp(2, 0.5, 0.5, 1.0)});
  for (int i = 0; i < 30; ++i) f.Cycle();  // moving at 0.5 rad/s
  f.Cycle();
  const auto a = f.driver->ArmStatus(111);
  const auto b = f.driver->ArmStatus(222);
  EXPECT_EQ(b.seq, a.seq + 1);
  EXPECT_EQ(a.utime, 111);
  ASSERT_EQ(a.num_modules, 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(a.modules[i].module_id, i + 1);
  }
  // Module 1 idle: its word as it answered ACT_STATE; position as its replies.
  const test::ScriptedModule& m1 = f.bus.modules()[1];
  EXPECT_EQ(static_cast<uint32_t>(a.modules[0].state), m1.StateWord());
  EXPECT_FLOAT_EQ(a.modules[0].position_rad, static_cast<float>(m1.position));
  EXPECT_TRUE(a.modules[0].brake_active);
  EXPECT_DOUBLE_EQ(a.modules[0].velocity_rad_s, 0.0);
  // Module 2 ramping: MOTION, velocity by finite differences of the read positions.
  EXPECT_TRUE(a.modules[1].state & st::kMotion);
  EXPECT_FALSE(a.modules[1].brake_active);
  EXPECT_NEAR(a.modules[1].velocity_rad_s, 0.5, 1e-3);
  EXPECT_NEAR(a.modules[1].position_rad, f.bus.modules()[2].position, 0.5 * 0.011);
}

TEST(ArmDriverTest, GripperMoveGripHalt) {
  DriverFixture f;
  f.Start();
  gripper_command_t c{};
  c.mode = gripper_command_t::MODE_MOVE;
  c.width_m = 0.03;
  c.speed_m_s = 0.02;
  f.driver->OnGripperCommand(c, f.now_utime);
  std::vector<std::string> frames = f.Cycle();
  // Current limit of the move force (30 N / 66.7 N/A), ramp speed 0.02, acceleration
  // 0.5, FRAMP_ACK to 0.03 m (the module's position is the opening, in m).
  ASSERT_GE(frames.size(), 5u);
  EXPECT_EQ(frames[0], "0E5#084CEC48E63E");
  EXPECT_EQ(frames[1], "0E5#084F0AD7A33C");
  EXPECT_EQ(frames[2], "0E5#08500000003F");
  EXPECT_EQ(frames[3], "0E5#0B0E8FC2F53C");
  EXPECT_EQ(frames[4], "100#0F");
  f.Cycles(200);
  auto g = f.driver->GripperStatus(f.now_utime);
  EXPECT_NEAR(g.width_m, 0.03, 1e-6);
  EXPECT_FALSE(g.object_detected);

  // GRIP 100 N on an object 20 mm wide: the current limit 1.5 A, a close to 0 at the
  // default speed; it stalls at 20 mm at the limit: object detected.
  f.bus.modules()[5].object_width = 0.02;
  c.mode = gripper_command_t::MODE_GRIP;
  c.force_n = 100;
  c.speed_m_s = 0;
  f.driver->OnGripperCommand(c, f.now_utime);
  frames = f.Cycle();
  EXPECT_EQ(frames[0], "0E5#084C70E7BF3F");
  EXPECT_EQ(frames[1], "0E5#084FCDCC4C3D");  // 0.05 m/s, the default
  EXPECT_EQ(frames[2], "0E5#0B0E00000000");
  int detected_after = -1;
  for (int i = 0; i < 100 && detected_after < 0; ++i) {
    f.Cycle();
    if (f.driver->GripperStatus(f.now_utime).object_detected) detected_after = i;
  }
  ASSERT_GE(detected_after, 0);
  g = f.driver->GripperStatus(f.now_utime);
  EXPECT_NEAR(g.width_m, 0.02, 1e-6);
  EXPECT_NEAR(g.force_n, 100, 0.5);  // the current read back, times N per A
  // Closing 10 mm at 50 mm/s takes 200 ms; then 50 ms of stall.
  EXPECT_GE(detected_after, 20);
  EXPECT_LE(detected_after, 30);

  // HALT: the M5 HALT; a bad width is refused and counted.
  c.mode = gripper_command_t::MODE_HALT;
  f.driver->OnGripperCommand(c, f.now_utime);
  EXPECT_TRUE(Contains(f.Cycle(), "0E5#02"));
  c.mode = gripper_command_t::MODE_MOVE;
  c.width_m = 0.1;
  f.driver->OnGripperCommand(c, f.now_utime);
  c.width_m = kNan;
  f.driver->OnGripperCommand(c, f.now_utime);
  c.mode = gripper_command_t::MODE_GRIP;
  c.width_m = 0;
  c.force_n = 500;
  f.driver->OnGripperCommand(c, f.now_utime);
  EXPECT_EQ(f.driver->rejected(), 3);
}

TEST(ArmDriverTest, GripOnNothingClosesWithoutAnObject) {
  DriverFixture f;
  f.Start();
  gripper_command_t c{};
  c.mode = gripper_command_t::MODE_GRIP;
  c.force_n = 50;
  f.driver->OnGripperCommand(c, f.now_utime);
  f.Cycles(200);
  const auto g = f.driver->GripperStatus(f.now_utime);
  EXPECT_NEAR(g.width_m, 0.0, 1e-6);
  EXPECT_FALSE(g.object_detected);
}

TEST(ArmDriverTest, ProbeFindsTheModulesThatAnswer) {
  test::ScriptedBus bus;
  test::ScriptedModule a = test::ArmModule(3, 0);
  a.version = 0x3512;
  bus.modules().Add(a);
  test::ScriptedModule b = test::ArmModule(17, 0);
  bus.modules().Add(b);
  const auto found = arm_driver::ProbeModules(&bus, 0.05);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].id, 3);
  EXPECT_EQ(found[0].version, 0x3512);
  EXPECT_EQ(found[1].id, 17);
  EXPECT_EQ(bus.sent().size(), 31u);
  test::ScriptedBus empty;
  EXPECT_TRUE(arm_driver::ProbeModules(&empty, 0.05).empty());
}

}  // namespace
}  // namespace vsgrasp
