// The base's hardware-in-the-loop robot (simulator/hil_arcos_robot.h) as pure
// logic, driven by the driver's own codec (common/arcos ArcosProtocol): the
// connect sequence and SYNC2's identity, ENABLE, VEL2 moving the base model,
// SIPs every 100 ms whose wrapping odometry the client unwraps to the model's,
// the robot's 2 s watchdog, E_STOP, CLOSE, garbage and bad checksums ignored and
// counted, and the wire faults (seeded corrupt checksums, garbage bursts).

#include "simulator/hil_arcos_robot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/arcos/commands.h"
#include "common/arcos/sip.h"

namespace vsgrasp::sim {
namespace {

constexpr double kDt = 0.001;

BaseLimits Limits() {
  BaseLimits l;
  l.max_v_m_s = 0.6;
  l.max_w_rad_s = 1.5;
  l.max_acc_m_s2 = 0.8;
  l.max_wacc_rad_s2 = 3.0;
  l.watchdog_s = 0.25;  // the LCM protocol's: must not stop a robot that holds its setpoint
  return l;
}

// The base model, the robot, and a client speaking through ArcosProtocol, stepped
// at the simulator's 1 ms tick.
struct Rig {
  explicit Rig(const HilFaultConfig& faults = {}, uint64_t seed = 0)
      : base(Limits()), wire(faults, seed), robot(&base, HilArcosOptions{}, &wire) {}

  // One tick: the base model steps, then the robot takes what the client sent and
  // answers; the client reads the answers.
  void Tick() {
    base.Step(now, kDt);
    now += kDt;
    std::string out;
    robot.Receive(reinterpret_cast<const uint8_t*>(to_robot.data()), to_robot.size(), now, &out);
    to_robot.clear();
    robot.Tick(now, &out);
    const auto* p = reinterpret_cast<const uint8_t*>(out.data());
    size_t n = out.size();
    arcos::PacketView view;
    while (true) {
      while (client.NextPacket(&view)) OnClientPacket(view);
      if (n == 0) break;
      const size_t k = client.Write(p, n);
      p += k;
      n -= k;
    }
    if (!connected) Queue(client.Connect(nullptr, Us()).send);
  }
  void OnClientPacket(const arcos::PacketView& view) {
    if (!connected) {
      const arcos::ConnectStep step = client.Connect(&view, Us());
      Queue(step.send);
      connected = step.state == arcos::ConnectState::kConnected;
    }
    if (connected && client.OnPacket(view, Us(), &state).kind == arcos::PacketKind::kStatus) {
      ++sips;
      sip_times.push_back(now);
    }
  }
  void Run(double seconds) {
    const double end = now + seconds;
    while (now < end - 1e-12) Tick();
  }
  void Queue(const arcos::WireBytes& b) {
    to_robot.append(reinterpret_cast<const char*>(b.data()), b.size);
  }
  void Queue(const arcos::Frame& f) {
    to_robot.append(reinterpret_cast<const char*>(f.data()), f.size);
  }
  // The connector retries every 0.5 s, so a lost reply costs that much.
  void Connect(double max_s = 2.0) {
    for (int i = 0; i < max_s / kDt && !connected; ++i) Tick();
    ASSERT_TRUE(connected);
  }
  int64_t Us() const { return std::llround(now * 1e6); }

  BaseDriver base;
  HilWireFaults wire;
  HilArcosRobot robot;
  arcos::ArcosProtocol client;
  arcos::BaseState state;
  bool connected = false;
  int sips = 0;
  std::vector<double> sip_times;
  std::string to_robot;
  double now = 0;
};

TEST(HilArcosRobotTest, TheDriversConnectSequenceSucceedsWithTheSimulatorsIdentity) {
  Rig rig;
  rig.Connect();
  EXPECT_EQ(rig.client.identity(), "vsgrasp-sim Grandar AS-RF");
  EXPECT_EQ(rig.robot.stage(), HilArcosRobot::Stage::kOpen);
  EXPECT_EQ(rig.client.connector().attempts(), 1);
  EXPECT_FALSE(rig.state.motors_enabled);  // ARCOS opens with the motors off
  EXPECT_EQ(rig.robot.stats().out_of_sequence, 0);
}

TEST(HilArcosRobotTest, EnableAndVel2MoveTheBaseAndSipsReportItEvery100ms) {
  Rig rig;
  rig.Connect();
  // Motion before ENABLE: the motors are off, nothing moves.
  rig.Queue(rig.client.EncodeVelocity(0.2, 0.0).bytes);
  rig.Run(0.3);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Run(0.2);
  EXPECT_TRUE(rig.state.motors_enabled);
  // VEL2 once, then only PULSEs: the robot holds its setpoint (the model's 250 ms
  // watchdog is the driver's, not the robot's).
  const arcos::VelocityBytes cmd = rig.client.EncodeVelocity(0.2, 0.4);
  ASSERT_FALSE(cmd.limited);
  rig.Queue(cmd.bytes);
  const int sips_before = rig.sips;
  for (int i = 0; i < 3; ++i) {
    rig.Run(0.5);
    rig.Queue(rig.client.EncodeKeepAlive());
  }
  EXPECT_NEAR(rig.base.track_v_m_s(), cmd.v_sent_m_s, 1e-9);
  EXPECT_NEAR(rig.base.track_w_rad_s(), cmd.w_sent_rad_s, 1e-9);
  EXPECT_EQ(rig.sips - sips_before, 15);  // 1.5 s at 100 ms
  for (size_t i = 1; i < rig.sip_times.size(); ++i)
    EXPECT_NEAR(rig.sip_times[i] - rig.sip_times[i - 1], 0.1, 1e-6);
  // The client's odometry (1 mm counts, 0.001534 rad units) is the model's.
  EXPECT_NEAR(rig.state.x_m - rig.base.odom_x_m(), 0.0, 0.03);  // up to 100 ms behind
  rig.Run(0.0995);
  rig.Queue(rig.client.EncodeStop());
  rig.Run(1.0);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);
  EXPECT_NEAR(rig.state.x_m, rig.base.odom_x_m(), 0.0011);
  EXPECT_NEAR(rig.state.y_m, rig.base.odom_y_m(), 0.0011);
  EXPECT_NEAR(rig.state.yaw_rad, rig.base.odom_yaw_rad(), 0.001);
  EXPECT_EQ(rig.state.v_m_s, 0.0);
  EXPECT_NEAR(rig.state.battery_v, 25.2, 1e-9);
}

TEST(HilArcosRobotTest, OdometryCountsWrapAt15BitsAndTheClientUnwrapsThem) {
  Rig rig;
  rig.Connect();
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Run(0.1);
  // Backwards at 0.6 m/s for 60 s: -36 m, past the 32.768 m of the counts.
  for (int i = 0; i < 60; ++i) {
    rig.Queue(rig.client.EncodeVelocity(-0.6, 0.0).bytes);
    rig.Run(1.0);
  }
  ASSERT_LT(rig.base.odom_x_m(), -33.0);
  const arcos::Sip sip = rig.robot.CurrentSip();
  const long mm = std::lround(rig.base.odom_x_m() * 1e3);
  EXPECT_EQ(sip.x_count, static_cast<uint16_t>(((mm % 32768) + 32768) % 32768));
  EXPECT_EQ(sip.left_velocity, -600);
  EXPECT_EQ(sip.right_velocity, -600);
  EXPECT_EQ(sip.type, arcos::kSipMoving);
  EXPECT_NEAR(rig.state.x_m, rig.base.odom_x_m(), 0.07);  // one SIP period at 0.6 m/s
}

TEST(HilArcosRobotTest, TheRobotsWatchdogStopsTheBaseTwoSecondsAfterTheLastPacket) {
  Rig rig;
  rig.Connect();
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Run(0.1);
  rig.Queue(rig.client.EncodeVelocity(0.3, 0.0).bytes);
  rig.Run(1.9);
  EXPECT_NEAR(rig.base.track_v_m_s(), 0.3, 1e-9);
  rig.Run(0.2);  // 2.1 s without a packet
  EXPECT_EQ(rig.robot.stats().watchdog_stops, 1);
  rig.Run(1.0);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);
  EXPECT_TRUE(rig.state.motors_enabled);  // stopped, not disabled
}

TEST(HilArcosRobotTest, EStopLatchesUntilEnable) {
  Rig rig;
  rig.Connect();
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Run(0.1);
  rig.Queue(rig.client.EncodeVelocity(0.3, 0.0).bytes);
  rig.Run(1.0);
  rig.Queue(rig.client.EncodeEStop());
  rig.Run(1.0);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);
  EXPECT_TRUE(rig.base.flags() & BaseFlags::kEstopped);
  rig.Queue(rig.client.EncodeVelocity(0.3, 0.0).bytes);
  rig.Run(0.5);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Run(0.01);
  rig.Queue(rig.client.EncodeVelocity(0.3, 0.0).bytes);
  rig.Run(0.5);
  EXPECT_GT(rig.base.track_v_m_s(), 0.0);
}

TEST(HilArcosRobotTest, CloseStopsDisablesAndEndsTheSips) {
  Rig rig;
  rig.Connect();
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Queue(rig.client.EncodeVelocity(0.3, 0.0).bytes);
  rig.Run(0.5);
  rig.Queue(arcos::EncodeClose());
  rig.Run(0.05);
  const int sips = rig.sips;
  rig.Run(1.0);
  EXPECT_EQ(rig.sips, sips);
  EXPECT_EQ(rig.robot.stage(), HilArcosRobot::Stage::kSync0);
  EXPECT_FALSE(rig.base.flags() & BaseFlags::kMotorsEnabled);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);
}

TEST(HilArcosRobotTest, GarbageBadChecksumsAndBadCommandsAreIgnoredAndCounted) {
  Rig rig;
  rig.Connect();
  rig.Queue(rig.client.EncodeEnableMotors(true));
  rig.Run(0.1);
  // Garbage, a VEL2 with its checksum broken, an unknown command number, ENABLE 7.
  rig.to_robot += std::string("\x01\x02\xFB\x33garbage", 11);
  arcos::Frame bad = arcos::EncodeVel2(10, 10).frame;
  bad.bytes[bad.size - 1] ^= 0xFF;
  rig.Queue(bad);
  arcos::Packet unknown;
  unknown.Push(200);
  rig.Queue(arcos::FramePacket(unknown));
  arcos::Packet enable7;
  for (uint8_t b : {uint8_t{4}, arcos::kArgPositiveInt, uint8_t{7}, uint8_t{0}}) enable7.Push(b);
  rig.Queue(arcos::FramePacket(enable7));
  rig.Run(0.5);
  EXPECT_EQ(rig.base.track_v_m_s(), 0.0);  // nothing obeyed
  EXPECT_EQ(rig.robot.parser_errors().bad_checksum, 1u);
  EXPECT_GE(rig.robot.parser_errors().skipped_bytes, 11u);
  EXPECT_EQ(rig.robot.stats().bad_commands, 2);
  // ... and the line still works.
  rig.Queue(arcos::EncodeVel2(10, 10).frame);
  rig.Run(1.0);
  EXPECT_NEAR(rig.base.track_v_m_s(), 0.2, 1e-9);
}

TEST(HilArcosRobotTest, HandshakeOutOfOrderAndMotionBeforeOpenAreIgnored) {
  BaseDriver base(Limits());
  HilArcosRobot robot(&base, HilArcosOptions{}, nullptr);
  std::string out;
  auto send = [&](const arcos::Frame& f) { robot.Receive(f.data(), f.size, 0.0, &out); };
  send(arcos::EncodeSync(1));  // SYNC1 first: ignored
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(robot.stats().out_of_sequence, 1);
  send(arcos::EncodeSync(0));
  send(arcos::EncodeSync(1));
  send(arcos::EncodeSync(2));
  EXPECT_EQ(robot.stage(), HilArcosRobot::Stage::kSynced);
  // The three replies: 00, 01, then 02 with the identity.
  arcos::PacketStreamParser parser;
  std::vector<arcos::Packet> replies;
  parser.Feed(reinterpret_cast<const uint8_t*>(out.data()), out.size(),
              [&](const arcos::Packet& p) { replies.push_back(p); });
  ASSERT_EQ(replies.size(), 3u);
  EXPECT_EQ(replies[0].size, 1u);
  EXPECT_EQ(replies[1].data[0], 1);
  arcos::RobotIdentity id;
  ASSERT_EQ(arcos::DecodeSync2Reply(replies[2], &id), arcos::Sync2Error::kOk);
  EXPECT_EQ(id.name, "vsgrasp-sim");
  EXPECT_EQ(id.type, "Grandar");
  EXPECT_EQ(id.subtype, "AS-RF");
  send(arcos::EncodeEnable(true));  // before OPEN
  EXPECT_EQ(robot.stats().ignored_closed, 1);
  EXPECT_FALSE(base.flags() & BaseFlags::kMotorsEnabled);
}

TEST(HilArcosRobotTest, WireFaultsCorruptSeededChecksumsAndAddGarbageTheClientSurvives) {
  HilFaultConfig f;
  f.arcos_bad_checksum_fraction = 0.3;
  f.arcos_garbage_period_s = 0.25;
  f.arcos_garbage_bytes = 12;
  Rig rig(f, 3);
  rig.Connect(15.0);  // the handshake needs retries when a reply is corrupted
  const int sips = rig.sips;
  rig.Run(20.0);
  const int64_t sent = rig.robot.stats().sips, corrupted = rig.robot.stats().corrupted_sent;
  // Every SIP the robot sent reached the client unless corrupted.
  EXPECT_NEAR(static_cast<double>(corrupted) / (sent + 3), 0.3, 0.1);
  EXPECT_GT(rig.sips - sips, 120);
  EXPECT_GT(rig.client.framing_errors().bad_checksum, 40u);
  EXPECT_GE(rig.robot.stats().garbage_bytes_sent, 12 * 80);
  EXPECT_GT(rig.client.framing_errors().skipped_bytes, 0u);
  // Seeded: the same seed corrupts the same packets.
  Rig again(f, 3);
  again.Connect(15.0);
  again.Run(rig.now - again.now);
  EXPECT_EQ(again.robot.stats().corrupted_sent, corrupted);
}

}  // namespace
}  // namespace vsgrasp::sim
