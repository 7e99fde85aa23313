// BaseSerialDriver (drivers/base/base_driver.h) against a scripted ARCOS robot
// on simulated time: the connect sequence, motors off until ENABLE, VEL2 every
// cycle (golden packets worked out by hand), the 250 ms watchdog, the e-stop
// latch, refused commands, odometry across the 15-bit wrap, a noisy line, lost
// SIPs and the reconnect, and BASE_STATUS's fields.

#include "drivers/base/base_driver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "common/arcos/arcos_protocol.h"
#include "drivers/base/base_driver_process.h"
#include "tests/drivers/base/scripted_arcos_robot.h"

namespace vsgrasp::drivers {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Cmd = vsgrasp_lcm::base_command_t;
using Status = vsgrasp_lcm::base_status_t;
using test::InMemoryLine;
using test::ScriptedArcosRobot;

constexpr std::int64_t kCycleUs = 20000;  // the driver's 50 Hz

// The robot, its line, the protocol and the driver, on one simulated clock.
struct Rig {
  explicit Rig(BaseDriverSettings s = {})
      : settings(s),
        line(&robot, &now),
        protocol(s.geometry, s.connect),
        driver(s, &line, &protocol) {}

  // Runs the driver's cycle every 20 ms for `seconds`; `each` runs before each cycle.
  template <typename Each>
  void RunFor(double seconds, Each&& each) {
    const std::int64_t end = now + static_cast<std::int64_t>(std::llround(seconds * 1e6));
    while (now < end) {
      now += kCycleUs;
      robot.Advance(now);
      each();
      driver.Cycle(now);
    }
  }
  void RunFor(double seconds) {
    RunFor(seconds, [] {});
  }
  CommandVerdict Command(std::int8_t mode, double v = 0, double w = 0, std::int64_t utime = 0,
                         std::int64_t source_utime = 0) {
    Cmd c{};
    c.utime = utime;
    c.mode = mode;
    c.v_m_s = v;
    c.w_rad_s = w;
    c.source_image_utime = source_utime;
    return driver.OnCommand(c, now);
  }
  // Connected and enabled, the robot at rest.
  void ConnectAndEnable() {
    RunFor(0.5);
    ASSERT_TRUE(driver.connected());
    ASSERT_EQ(Command(Cmd::MODE_ENABLE), CommandVerdict::kAccepted);
    RunFor(0.3);
    ASSERT_TRUE(robot.motors_enabled);
  }
  Status Fill() {
    Status s{};
    driver.FillStatus(&s);
    return s;
  }

  BaseDriverSettings settings;
  std::int64_t now = 0;
  ScriptedArcosRobot robot;
  InMemoryLine line;
  arcos::ArcosProtocol protocol;
  BaseSerialDriver driver;
};

TEST(BaseSerialDriverTest, ConnectsWithSyncsAndOpenThenOnlyKeepsAlive) {
  Rig rig;
  rig.line.max_read = 5;  // every packet split across reads
  rig.RunFor(0.5);
  ASSERT_TRUE(rig.driver.connected());
  const std::vector<std::string> names = rig.robot.NamesSince(0);
  ASSERT_GE(names.size(), 5u);
  EXPECT_EQ(names[0], "SYNC0");
  EXPECT_EQ(names[1], "SYNC1");
  EXPECT_EQ(names[2], "SYNC2");
  EXPECT_EQ(names[3], "OPEN");
  // Motors off: nothing but the keep-alive after OPEN, one per cycle.
  for (std::size_t i = 4; i < names.size(); ++i) EXPECT_EQ(names[i], "PULSE") << i;
  EXPECT_FALSE(rig.robot.motors_enabled);
  EXPECT_TRUE(rig.driver.has_status());
  EXPECT_EQ(rig.robot.decode_errors, 0);
  EXPECT_EQ(rig.driver.protocol_errors(), 0);
  const Status s = rig.Fill();
  EXPECT_EQ(s.flags & Status::FLAG_MOTORS_ENABLED, 0);
  EXPECT_NE(s.flags & Status::FLAG_WATCHDOG_STOPPED, 0);  // as the simulator's, at start
  EXPECT_EQ(s.flags & Status::FLAG_COMM_FAULT, 0);
}

TEST(BaseSerialDriverTest, ProbeReportsTheIdentityAndClosesAgain) {
  std::int64_t now = 0;
  ScriptedArcosRobot robot;
  InMemoryLine line(&robot, &now);
  arcos::ArcosProtocol protocol;
  const ProbeResult r = ProbeBase(&line, &protocol, [&] { return now; });
  ASSERT_TRUE(r.connected) << r.detail;
  EXPECT_EQ(r.protocol, "ARCOS");
  EXPECT_EQ(r.name, "Grandar");
  EXPECT_EQ(r.type, "AS-RF");
  EXPECT_EQ(r.subtype, "scripted");
  EXPECT_FALSE(robot.open);  // CLOSE sent
  EXPECT_EQ(robot.NamesSince(0).back(), "CLOSE");
  EXPECT_EQ(ProbeJson(r, "/dev/x").substr(0, 60),
            R"({"connected":true,"port":"/dev/x","protocol":"ARCOS","name":)");
}

TEST(BaseSerialDriverTest, ProbeGivesUpWhenNothingAnswers) {
  std::int64_t now = 0;
  ScriptedArcosRobot robot;
  robot.mute = true;
  InMemoryLine line(&robot, &now);
  arcos::ArcosProtocol protocol;  // 10 attempts of 0.5 s
  const ProbeResult r = ProbeBase(&line, &protocol, [&] { return now; });
  EXPECT_FALSE(r.connected);
  EXPECT_NEAR(r.seconds, 5.0, 0.05);
  EXPECT_NE(r.detail.find("no connection after 10 attempts"), std::string::npos) << r.detail;
  EXPECT_EQ(robot.Count("SYNC0/PULSE"), 10u);
}

TEST(BaseSerialDriverTest, MotorsStayOffUntilEnable) {
  Rig rig;
  rig.RunFor(0.5);
  ASSERT_TRUE(rig.driver.connected());
  // VELOCITY before ENABLE: the driver's state, not bad input (as the simulator).
  EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.2, 0), CommandVerdict::kIgnoredInState);
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.2, 0); });
  EXPECT_EQ(rig.robot.Count("VEL2"), 0u);
  EXPECT_EQ(rig.robot.Count("ENABLE"), 0u);
  EXPECT_EQ(rig.driver.rejected_commands(), 0);
  const std::size_t from = rig.robot.received.size();
  EXPECT_EQ(rig.Command(Cmd::MODE_ENABLE), CommandVerdict::kAccepted);
  rig.RunFor(0.02);
  ASSERT_GE(rig.robot.received.size(), from + 1);
  EXPECT_EQ(rig.robot.received[from].wire, (Bytes{0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x01, 0x00, 0x05,
                                                  0x3B}));  // ENABLE 1 (docs/hardware.md §4)
  EXPECT_TRUE(rig.robot.motors_enabled);
  rig.RunFor(0.2);
  EXPECT_NE(rig.Fill().flags & Status::FLAG_MOTORS_ENABLED, 0);  // as the SIP reports it
  // A repeated MODE_ENABLE with the motors on sends nothing more.
  rig.Command(Cmd::MODE_ENABLE);
  rig.RunFor(0.1);
  EXPECT_EQ(rig.robot.Count("ENABLE"), 1u);
}

TEST(BaseSerialDriverTest, VelocityGoesOutAsVel2EveryCycle) {
  Rig rig;
  rig.ConnectAndEnable();
  std::size_t from = rig.robot.received.size();
  // 0.4 m/s, 0.4 / 0.588 rad/s: right (0.4 + w * 0.294) / 0.02 = 30, left 10
  // (VEL2 steps of 20 mm/s); data 20 3B 1E 0A, checksum 0x203B + 0x1E0A = 0x3E45.
  // (Speeds a whole number of steps: a fraction would be carried over to the
  // next packets, ASlowTurnBelowOneStepIsCarriedOverCyclesNotLost.)
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.4, 0.4 / 0.588); });
  std::vector<std::string> names = rig.robot.NamesSince(from);
  ASSERT_EQ(names.size(), 10u);  // one packet per 20 ms cycle, nothing else
  for (std::size_t i = from; i < rig.robot.received.size(); ++i) {
    EXPECT_EQ(rig.robot.received[i].wire,
              (Bytes{0xFA, 0xFB, 0x06, 0x20, 0x3B, 0x1E, 0x0A, 0x3E, 0x45}));
  }
  EXPECT_EQ(rig.robot.right_units, 30);
  EXPECT_EQ(rig.robot.left_units, 10);
  // Backwards, 0.4 m/s: both -20 = 0xEC; 0x203B + 0xECEC = 0x0D27 (16 bits).
  from = rig.robot.received.size();
  rig.RunFor(0.1, [&] { rig.Command(Cmd::MODE_VELOCITY, -0.4, 0); });
  ASSERT_EQ(rig.robot.NamesSince(from).size(), 5u);
  EXPECT_EQ(rig.robot.received.back().wire,
            (Bytes{0xFA, 0xFB, 0x06, 0x20, 0x3B, 0xEC, 0xEC, 0x0D, 0x27}));
  // The measured speeds come back from the SIPs' wheel velocities.
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, -0.4, 0); });
  const Status s = rig.Fill();
  EXPECT_DOUBLE_EQ(s.v_m_s, -0.4);
  EXPECT_DOUBLE_EQ(s.w_rad_s, 0.0);
  EXPECT_EQ(s.flags & Status::FLAG_WATCHDOG_STOPPED, 0);
}

TEST(BaseSerialDriverTest, ASlowTurnBelowOneStepIsCarriedOverCyclesNotLost) {
  // 0.006 rad/s is +-1.8 mm/s a track, a tenth of a 20 mm/s VEL2 step: rounded
  // alone it would be no motion at all, and the controller's last
  // milliradians of a turn would never come. What each packet cannot carry
  // goes into the next, so over a second the tracks turn the base at
  // 0.006 rad/s on average, each packet at most one step from the request.
  Rig rig;
  rig.ConnectAndEnable();
  const double w = 0.006, step_rad_s = 2 * 0.020 / 0.588;
  double sum_w = 0;
  int packets = 0, moving = 0;
  rig.RunFor(1.0, [&] {
    rig.Command(Cmd::MODE_VELOCITY, 0.0, w);
    if (packets++ == 0) return;  // before the first velocity packet
    const double sent = rig.robot.w_rad_s();
    EXPECT_LE(std::abs(sent - w), step_rad_s);
    EXPECT_EQ(rig.robot.right_units, -rig.robot.left_units);  // no forward speed
    sum_w += sent;
    if (sent != 0) ++moving;
  });
  EXPECT_NEAR(sum_w / (packets - 1), w, step_rad_s / (packets - 1) + 1e-9);
  EXPECT_GT(moving, 0);
  EXPECT_LT(moving, packets - 1);  // some packets carry nothing: it is a slow turn
}

TEST(BaseSerialDriverTest, WatchdogStops250msAfterTheLastCommand) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0); });
  const std::int64_t last = rig.now;
  rig.Command(Cmd::MODE_VELOCITY, 0.3, 0);  // the last command, at `last`
  const std::size_t from = rig.robot.received.size();
  // Shift the cycles by 10 ms so that one falls exactly 250 ms after the command.
  rig.now += 10000;
  rig.robot.Advance(rig.now);
  rig.driver.Cycle(rig.now);
  rig.RunFor(0.22);  // up to last + 230 ms: still obeyed
  EXPECT_EQ(rig.robot.NamesSince(from), std::vector<std::string>(12, "VEL2"));
  EXPECT_EQ(rig.Fill().flags & Status::FLAG_WATCHDOG_STOPPED, 0);
  rig.RunFor(0.02);  // last + 250 ms: the watchdog fires (>= 250 ms, as the simulator's)
  EXPECT_EQ(rig.robot.received.back().name, "STOP");
  EXPECT_EQ(rig.robot.received.back().t_us, last + 250000);
  EXPECT_TRUE(rig.driver.watchdog_stopped());
  EXPECT_EQ(rig.robot.right_units, 0);
  // STOP every cycle until a SIP shows the base at rest, then the keep-alive.
  const std::size_t stop_from = rig.robot.received.size() - 1;
  rig.RunFor(0.4);
  const std::vector<std::string> after = rig.robot.NamesSince(stop_from);
  ASSERT_GE(after.size(), 3u);
  EXPECT_EQ(after.front(), "STOP");
  EXPECT_EQ(after.back(), "PULSE");
  EXPECT_LE(rig.robot.Count("STOP", stop_from), 6u);  // at most one SIP period and a cycle
  EXPECT_NE(rig.Fill().flags & Status::FLAG_WATCHDOG_STOPPED, 0);
  EXPECT_EQ(rig.Fill().v_m_s, 0.0);
  // A new command moves it again.
  rig.RunFor(0.1, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0); });
  EXPECT_EQ(rig.robot.received.back().name, "VEL2");
  EXPECT_FALSE(rig.driver.watchdog_stopped());
}

TEST(BaseSerialDriverTest, StopModeSendsStopUntilAtRest) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0); });
  const std::size_t from = rig.robot.received.size();
  rig.RunFor(0.4, [&] { rig.Command(Cmd::MODE_STOP); });
  const std::vector<std::string> names = rig.robot.NamesSince(from);
  EXPECT_EQ(names.front(), "STOP");
  EXPECT_EQ(names.back(), "PULSE");
  EXPECT_EQ(rig.robot.Count("VEL2", from), 0u);
  EXPECT_FALSE(rig.driver.watchdog_stopped());  // STOP feeds the watchdog, as the simulator's
  EXPECT_EQ(rig.robot.right_units, 0);
}

TEST(BaseSerialDriverTest, EstopSendsEStopAndRefusesMotionUntilEnable) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0.2); });
  const std::size_t from = rig.robot.received.size();
  rig.driver.OnEstop(true, rig.now);
  // At once, not at the next cycle.
  ASSERT_EQ(rig.robot.received.size(), from + 1);
  EXPECT_EQ(rig.robot.received.back().wire, (Bytes{0xFA, 0xFB, 0x03, 0x37, 0x00, 0x37}));
  EXPECT_EQ(rig.robot.right_units, 0);
  rig.RunFor(0.2, [&] {
    EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.3, 0.2), CommandVerdict::kIgnoredInState);
  });
  // E_STOP every cycle while latched, no motion.
  EXPECT_EQ(rig.robot.NamesSince(from), std::vector<std::string>(11, "E_STOP"));
  EXPECT_NE(rig.Fill().flags & Status::FLAG_ESTOPPED, 0);
  // Released alone: still latched (the base waits for MODE_ENABLE, as the simulator's).
  rig.driver.OnEstop(false, rig.now);
  rig.RunFor(0.1, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0.2); });
  EXPECT_EQ(rig.robot.received.back().name, "E_STOP");
  EXPECT_EQ(rig.driver.rejected_commands(), 0);
  // MODE_ENABLE clears it; motion follows.
  EXPECT_EQ(rig.Command(Cmd::MODE_ENABLE), CommandVerdict::kAccepted);
  rig.RunFor(0.02);
  EXPECT_FALSE(rig.driver.estopped());
  EXPECT_EQ(rig.Fill().flags & Status::FLAG_ESTOPPED, 0);
  rig.RunFor(0.1, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0.2); });
  EXPECT_EQ(rig.robot.received.back().name, "VEL2");
  EXPECT_NE(rig.robot.right_units, 0);
}

TEST(BaseSerialDriverTest, CommandsBeyondTheLimitsOrNotFiniteAreRefusedAndCounted) {
  Rig rig;
  rig.ConnectAndEnable();
  ASSERT_DOUBLE_EQ(rig.settings.geometry.max_v_m_s, 0.6);
  ASSERT_DOUBLE_EQ(rig.settings.geometry.max_w_rad_s, 1.5);
  rig.RunFor(0.1, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.2, 0); });
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.6, 1.5), CommandVerdict::kAccepted);  // at the limit
  EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.2, 0), CommandVerdict::kAccepted);
  const std::size_t from = rig.robot.received.size();
  int refused = 0;
  // Only refused commands from here: the last obeyed (0.2 m/s) stays in force
  // until the watchdog stops it; none is clipped and sent.
  rig.RunFor(0.4, [&] {
    EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.61, 0), CommandVerdict::kRejectedBeyondLimits);
    EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, -0.2, -1.6), CommandVerdict::kRejectedBeyondLimits);
    EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, nan, 0), CommandVerdict::kRejectedNonFinite);
    EXPECT_EQ(rig.Command(Cmd::MODE_STOP, 0, inf), CommandVerdict::kRejectedNonFinite);
    EXPECT_EQ(rig.Command(Cmd::MODE_ENABLE, nan, nan), CommandVerdict::kRejectedNonFinite);
    EXPECT_EQ(rig.Command(7, 0, 0), CommandVerdict::kRejectedUnknownMode);
    refused += 6;
  });
  EXPECT_EQ(rig.driver.rejected_commands(), refused);
  for (std::size_t i = from; i < rig.robot.received.size(); ++i) {
    const auto& r = rig.robot.received[i];
    if (r.name == "VEL2") {
      EXPECT_EQ(r.command.right_units, 10) << "only the obeyed 0.2 m/s goes out";
    }
  }
  EXPECT_TRUE(rig.driver.watchdog_stopped());  // refused commands do not feed it
  EXPECT_EQ(rig.robot.right_units, 0);
}

// The driver's pose against the robot's own encoder odometry, expressed in
// the frame of the first SIP, across the 15-bit wrap of x and y.
TEST(BaseSerialDriverTest, OdometryAcrossThe15BitWrapMatchesTheRobot) {
  Rig rig;
  const double h0 = 1.0;  // the robot's heading at the first SIP
  rig.robot.SetPose(32700.0, 32740.0, h0);
  rig.RunFor(0.5);
  ASSERT_TRUE(rig.driver.connected());
  rig.RunFor(0.15);  // the first status SIP fixes the frame (no motion yet)
  const double x0 = rig.robot.x_mm, y0 = rig.robot.y_mm;
  rig.Command(Cmd::MODE_ENABLE);
  rig.RunFor(0.2);
  double max_err_mm = 0, max_err_rad = 0;
  int wraps_seen = 0;
  double last_x = rig.robot.x_mm;
  for (int leg = 0; leg < 4; ++leg) {
    const double v = leg % 2 == 0 ? 0.5 : -0.3, w = leg < 2 ? 0.4 : -0.9;
    rig.RunFor(2.0, [&] { rig.Command(Cmd::MODE_VELOCITY, v, w); });
    rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_STOP); });  // at rest: the last SIP is current
    const Status s = rig.Fill();
    const double dx = rig.robot.x_mm - x0, dy = rig.robot.y_mm - y0;
    const double ex = (std::cos(h0) * dx + std::sin(h0) * dy) * 1e-3;
    const double ey = (-std::sin(h0) * dx + std::cos(h0) * dy) * 1e-3;
    const double eyaw = std::remainder(rig.robot.theta_rad - h0, 2 * M_PI);
    max_err_mm = std::max({max_err_mm, std::abs(s.x_m - ex) * 1e3, std::abs(s.y_m - ey) * 1e3});
    max_err_rad = std::max(max_err_rad, std::abs(std::remainder(s.yaw_rad - eyaw, 2 * M_PI)));
    if (std::floor(rig.robot.x_mm / 32768) != std::floor(last_x / 32768)) ++wraps_seen;
    last_x = rig.robot.x_mm;
  }
  EXPECT_GE(wraps_seen, 1) << "the test must cross the wrap";
  // The SIP carries whole counts (1 mm) and angle units (0.001534 rad).
  EXPECT_LT(max_err_mm, 1.5);
  EXPECT_LT(max_err_rad, 0.001534);
  EXPECT_EQ(rig.driver.protocol_errors(), 0);
}

TEST(BaseSerialDriverTest, GarbageAndBadPacketsAreCountedAndReportedNotFatal) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.2, 0); });
  ASSERT_EQ(rig.driver.protocol_errors(), 0);
  ASSERT_EQ(rig.Fill().flags & Status::FLAG_COMM_FAULT, 0);
  const std::int64_t sips_before = rig.driver.base_state().status_count;
  int step = 0;
  rig.RunFor(0.2, [&] {
    rig.Command(Cmd::MODE_VELOCITY, 0.2, 0);
    switch (step++) {
      case 1:
        rig.robot.SendGarbage(40);
        break;  // noise: one error for the read
      case 3:
        rig.robot.SendBadChecksumSip();
        break;
      case 5:
        rig.robot.SendBadCount();
        break;  // count byte 2: outside [3, 197]
      case 7:
        rig.robot.SendTruncatedSip();
        break;  // frames, but is no SIP
      default:
        break;
    }
  });
  EXPECT_EQ(rig.driver.protocol_errors(), 4);
  EXPECT_NE(rig.Fill().flags & Status::FLAG_COMM_FAULT, 0);
  // Not a lost link: the SIPs around the noise arrive, the base keeps going.
  EXPECT_FALSE(rig.driver.link_lost());
  EXPECT_TRUE(rig.driver.connected());
  EXPECT_GT(rig.driver.base_state().status_count, sips_before);
  EXPECT_EQ(rig.robot.received.back().name, "VEL2");
  // The flag clears status_timeout_s after the last error.
  rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.2, 0); });
  EXPECT_EQ(rig.Fill().flags & Status::FLAG_COMM_FAULT, 0);
  EXPECT_EQ(rig.driver.protocol_errors(), 4);
  EXPECT_EQ(rig.robot.decode_errors, 0);
}

TEST(BaseSerialDriverTest, LostSipsStopTheBaseAndReportACommFault) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0); });
  const Status before = rig.Fill();
  const std::int64_t last_sip_utime = before.utime;
  rig.robot.send_sips = false;
  // One SIP lost is tolerated; past status_timeout_s (0.25 s) it is a lost link.
  std::int64_t fault_at = -1;
  for (int i = 0; i < 20; ++i) {
    rig.RunFor(0.02, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0); });
    if (fault_at < 0 && rig.driver.link_lost()) fault_at = rig.now;
  }
  ASSERT_GE(fault_at, 0);
  EXPECT_GT(fault_at - last_sip_utime, 250000);
  EXPECT_LE(fault_at - last_sip_utime, 250000 + kCycleUs);
  const Status s = rig.Fill();
  EXPECT_NE(s.flags & Status::FLAG_COMM_FAULT, 0);
  EXPECT_EQ(s.utime, last_sip_utime) << "old data keeps its own time";
  EXPECT_EQ(rig.robot.received.back().name, "STOP");  // every cycle while lost
  EXPECT_EQ(rig.robot.right_units, 0);
  EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.3, 0), CommandVerdict::kIgnoredInState);
  // SIPs return: motion is obeyed again.
  rig.robot.send_sips = true;
  rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.3, 0); });
  EXPECT_FALSE(rig.driver.link_lost());
  EXPECT_EQ(rig.robot.received.back().name, "VEL2");
  EXPECT_EQ(rig.Fill().flags & Status::FLAG_COMM_FAULT, 0);
}

TEST(BaseSerialDriverTest, ALongSilenceReconnectsAndKeepsTheOdometry) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.RunFor(1.0, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.4, 0); });
  rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_STOP); });
  const Status before = rig.Fill();
  ASSERT_GT(before.x_m, 0.3);
  rig.robot.send_sips = false;
  const std::size_t from = rig.robot.received.size();
  rig.RunFor(2.2, [&] { rig.Command(Cmd::MODE_STOP); });
  EXPECT_EQ(rig.driver.reconnects(), 1);
  EXPECT_FALSE(rig.driver.connected());
  rig.robot.send_sips = true;  // the open controller's SIPs: the driver closes it first
  const std::int64_t sips_before = rig.driver.base_state().status_count;
  int checked = 0;
  rig.RunFor(1.5, [&] {
    rig.Command(Cmd::MODE_STOP);
    // Connected again but no new status yet: the status keeps its old time.
    if (rig.driver.connected() && rig.driver.base_state().status_count == sips_before) {
      EXPECT_EQ(rig.Fill().utime, before.utime);
      ++checked;
    }
  });
  EXPECT_GT(checked, 0);
  ASSERT_TRUE(rig.driver.connected()) << rig.driver.connect_detail();
  EXPECT_GE(rig.robot.Count("CLOSE", from), 1u);  // SIPs while syncing: close, start over
  EXPECT_GE(rig.robot.Count("SYNC0", from), 1u);
  EXPECT_GE(rig.robot.Count("OPEN", from), 1u);
  EXPECT_FALSE(rig.driver.motors_enabled_commanded());  // a fresh MODE_ENABLE is needed
  const Status after = rig.Fill();
  EXPECT_NEAR(after.x_m, before.x_m, 1e-3);
  EXPECT_NEAR(after.y_m, before.y_m, 1e-3);
  EXPECT_EQ(after.flags & Status::FLAG_MOTORS_ENABLED, 0);  // CLOSE turned them off
  // Motion after the reconnect adds to the old pose.
  rig.Command(Cmd::MODE_ENABLE);
  rig.RunFor(0.2);
  rig.RunFor(0.5, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.4, 0); });
  rig.RunFor(0.3, [&] { rig.Command(Cmd::MODE_STOP); });
  EXPECT_NEAR(rig.Fill().x_m, before.x_m + 0.4 * 0.5, 0.03);
}

TEST(BaseSerialDriverTest, StatusCarriesFlagsSeqBatteryAndTheTrace) {
  Rig rig;
  rig.ConnectAndEnable();
  rig.robot.front_bumpers = 0x04;
  rig.robot.left_stalled = true;
  rig.robot.battery_dv = 221;  // 22.1 V < 23 V
  EXPECT_EQ(rig.Command(Cmd::MODE_VELOCITY, 0.1, 0, /*utime=*/111, /*source=*/99),
            CommandVerdict::kAccepted);
  const std::int64_t taken_at = rig.now;
  rig.RunFor(0.02);  // the next cycle writes it: that is when it was applied
  Status s = rig.Fill();
  EXPECT_EQ(s.last_command_utime, 111);
  EXPECT_EQ(s.last_command_source_image_utime, 99);
  EXPECT_EQ(s.last_command_applied_utime, taken_at + kCycleUs);
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.1, 0, 222, 199); });
  s = rig.Fill();
  EXPECT_EQ(s.last_command_utime, 222);
  EXPECT_EQ(s.last_command_source_image_utime, 199);
  EXPECT_EQ(s.flags & (Status::FLAG_BUMPER_FRONT | Status::FLAG_BUMPER_REAR),
            Status::FLAG_BUMPER_FRONT);
  EXPECT_NE(s.flags & Status::FLAG_MOTOR_FAULT, 0);
  EXPECT_NE(s.flags & Status::FLAG_BATTERY_LOW, 0);
  EXPECT_NE(s.flags & Status::FLAG_MOTORS_ENABLED, 0);
  EXPECT_EQ(
      s.flags & (Status::FLAG_ESTOPPED | Status::FLAG_WATCHDOG_STOPPED | Status::FLAG_COMM_FAULT),
      0);
  EXPECT_DOUBLE_EQ(s.battery_v, 22.1);
  // Bumpers are only reported (docs/hardware.md §4): the base was not stopped.
  EXPECT_EQ(rig.robot.received.back().name, "VEL2");
  // utime: when the SIP the numbers come from arrived, a multiple of the cycle here.
  EXPECT_EQ(s.utime % kCycleUs, 0);
  EXPECT_LE(rig.now - s.utime, 100000 + kCycleUs);
  const Status a = rig.Fill(), b = rig.Fill();
  EXPECT_EQ(b.seq, a.seq + 1);
  rig.robot.rear_bumpers = 0x02;
  rig.robot.front_bumpers = 0;
  rig.robot.left_stalled = false;
  rig.robot.battery_dv = 0;  // the base does not measure it: no low flag
  rig.RunFor(0.2, [&] { rig.Command(Cmd::MODE_VELOCITY, 0.1, 0); });
  s = rig.Fill();
  EXPECT_EQ(s.flags & (Status::FLAG_BUMPER_FRONT | Status::FLAG_BUMPER_REAR),
            Status::FLAG_BUMPER_REAR);
  EXPECT_EQ(s.flags & (Status::FLAG_MOTOR_FAULT | Status::FLAG_BATTERY_LOW), 0);
}

}  // namespace
}  // namespace vsgrasp::drivers
