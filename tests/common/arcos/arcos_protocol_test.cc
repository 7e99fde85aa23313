// ArcosProtocol, the shipped BaseProtocol: the connect sequence against a
// scripted robot (normal, a lost reply, a robot left open, a mute robot),
// (v, w) to VEL2 with every limit reported, and SIPs into a BaseState.

#include "common/arcos/arcos_protocol.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/arcos/commands.h"
#include "common/arcos/sip.h"
#include "common/arcos/stream_parser.h"
#include "common/arcos/sync2_reply.h"

namespace vsgrasp::arcos {
namespace {

// Plays the robot: decodes what the client sends and answers as ARCOS does.
class ScriptedRobot {
 public:
  bool mute = false;             // answers nothing
  int drop_sync1_replies = 0;    // this many SYNC1s go unanswered
  bool open = false;             // its controller is open: it sends SIPs
  std::vector<std::string> got;  // the commands it received, by name

  std::vector<std::uint8_t> Receive(const WireBytes& bytes) {
    std::vector<std::uint8_t> reply;
    parser_.Feed(bytes.data(), bytes.size, [&](const Packet& p) {
      ClientCommand c;
      ASSERT_EQ(DecodeCommand(p, &c), CommandError::kOk);
      if (mute) return;
      if (open) {
        got.push_back(c.number == command::kClose ? "CLOSE" : CommandName(c.number));
        if (c.number == command::kClose) open = false;
        return;
      }
      switch (c.number) {
        case 0:
          got.push_back("SYNC0");
          synced_ = 1;
          Append(EncodeSync(0), &reply);
          break;
        case 1:
          if (synced_ == 2) {  // after SYNC2: this is OPEN
            got.push_back("OPEN");
            open = true;
          } else {
            got.push_back("SYNC1");
            if (drop_sync1_replies > 0) {
              --drop_sync1_replies;
              break;
            }
            Append(EncodeSync(1), &reply);
          }
          break;
        case 2: {
          got.push_back("SYNC2");
          synced_ = 2;
          Packet id;
          EncodeSync2Reply({"Pioneer", "Pioneer", "p3at"}, &id);
          Append(FramePacket(id), &reply);
          break;
        }
        default:
          got.push_back(CommandName(c.number));
      }
    });
    return reply;
  }
  // One cycle's SIP when open.
  std::vector<std::uint8_t> Cycle() {
    std::vector<std::uint8_t> out;
    if (open && !mute) Append(FramePacket(EncodeSip(Sip{})), &out);
    return out;
  }

 private:
  static void Append(const Frame& f, std::vector<std::uint8_t>* out) {
    out->insert(out->end(), f.data(), f.data() + f.size);
  }
  PacketStreamParser parser_;
  int synced_ = 0;
};

// Runs the connect sequence for up to `seconds` in 10 ms steps.
ConnectStep RunConnect(ArcosProtocol* client, ScriptedRobot* robot, double seconds) {
  ConnectStep step;
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(seconds * 1e6); t += 10000) {
    std::vector<std::uint8_t> from_robot = robot->Cycle();
    step = client->Connect(nullptr, t);
    auto reply = robot->Receive(step.send);
    from_robot.insert(from_robot.end(), reply.begin(), reply.end());
    std::size_t at = 0;
    while (at < from_robot.size()) {
      at += client->Write(from_robot.data() + at, from_robot.size() - at);
      PacketView view;
      while (client->NextPacket(&view)) {
        step = client->Connect(&view, t);
        auto more = robot->Receive(step.send);
        from_robot.insert(from_robot.end(), more.begin(), more.end());
      }
    }
    if (step.state != ConnectState::kConnecting) return step;
  }
  return step;
}

TEST(ArcosConnect, SyncsOpensAndWaitsForTheFirstSip) {
  ArcosProtocol client;
  ScriptedRobot robot;
  const ConnectStep step = RunConnect(&client, &robot, 2.0);
  ASSERT_EQ(step.state, ConnectState::kConnected) << step.detail;
  EXPECT_EQ(robot.got, (std::vector<std::string>{"SYNC0", "SYNC1", "SYNC2", "OPEN"}));
  EXPECT_EQ(client.identity(), "Pioneer Pioneer p3at");
  EXPECT_EQ(client.connector().attempts(), 1);
  // Connected stays connected and sends nothing more.
  EXPECT_TRUE(client.Connect(nullptr, 10000000).send.empty());
}

TEST(ArcosConnect, ALostReplyStartsTheSequenceOver) {
  ArcosProtocol client;
  ScriptedRobot robot;
  robot.drop_sync1_replies = 1;
  const ConnectStep step = RunConnect(&client, &robot, 3.0);
  ASSERT_EQ(step.state, ConnectState::kConnected) << step.detail;
  EXPECT_EQ(robot.got,
            (std::vector<std::string>{"SYNC0", "SYNC1", "SYNC0", "SYNC1", "SYNC2", "OPEN"}));
  EXPECT_EQ(client.connector().attempts(), 2);
}

TEST(ArcosConnect, ARobotLeftOpenIsClosedFirst) {
  ArcosProtocol client;
  ScriptedRobot robot;
  robot.open = true;  // an earlier client left it running
  const ConnectStep step = RunConnect(&client, &robot, 3.0);
  ASSERT_EQ(step.state, ConnectState::kConnected) << step.detail;
  ASSERT_GE(robot.got.size(), 5u);
  EXPECT_NE(std::find(robot.got.begin(), robot.got.end(), "CLOSE"), robot.got.end());
  EXPECT_EQ(std::vector<std::string>(robot.got.end() - 4, robot.got.end()),
            (std::vector<std::string>{"SYNC0", "SYNC1", "SYNC2", "OPEN"}));
}

TEST(ArcosConnect, AMuteRobotFailsWithAReason) {
  ArcosConnectSettings settings;
  settings.retry_s = 0.1;
  settings.max_attempts = 3;
  ArcosProtocol client(ArcosGeometry{}, settings);
  ScriptedRobot robot;
  robot.mute = true;
  const ConnectStep step = RunConnect(&client, &robot, 5.0);
  ASSERT_EQ(step.state, ConnectState::kFailed);
  EXPECT_NE(step.detail.find("3 attempts"), std::string::npos) << step.detail;
  EXPECT_NE(step.detail.find("SYNC0"), std::string::npos) << step.detail;
  // Disconnect starts over.
  client.Disconnect();
  EXPECT_EQ(client.Connect(nullptr, 0).state, ConnectState::kConnecting);
}

Vel2Frame Decoded(const VelocityBytes& v) {
  Packet p;
  EXPECT_EQ(UnframePacket(v.bytes.data(), v.bytes.size, &p), UnframeError::kOk);
  ClientCommand c;
  EXPECT_EQ(DecodeCommand(p, &c), CommandError::kOk);
  EXPECT_EQ(c.number, command::kVel2);
  Vel2Frame f;
  f.right_sent = c.right_units;
  f.left_sent = c.left_units;
  return f;
}

TEST(ArcosVelocity, StraightAndTurningThroughTheTrackWidth) {
  ArcosProtocol p;  // track 0.588 m, 20 mm/s steps
  VelocityBytes v = p.EncodeVelocity(0.5, 0.0);
  EXPECT_FALSE(v.limited);
  EXPECT_EQ(Decoded(v).right_sent, 25);
  EXPECT_EQ(Decoded(v).left_sent, 25);
  EXPECT_NEAR(v.v_sent_m_s, 0.5, 1e-12);
  // w = 1 rad/s in place: each track 0.294 m/s, 14.7 steps -> 15 and -15.
  v = p.EncodeVelocity(0.0, 1.0);
  EXPECT_FALSE(v.limited);
  EXPECT_EQ(Decoded(v).right_sent, 15);
  EXPECT_EQ(Decoded(v).left_sent, -15);
  EXPECT_NEAR(v.w_sent_rad_s, 0.6 / 0.588, 1e-12);  // the wire's resolution
  EXPECT_NEAR(v.v_sent_m_s, 0.0, 1e-12);
}

TEST(ArcosVelocity, EveryLimitIsReported) {
  ArcosProtocol p;
  VelocityBytes v = p.EncodeVelocity(2.0, 0.0);  // above 1.2 m/s
  EXPECT_TRUE(v.limited);
  EXPECT_TRUE(v.speed_limited);
  EXPECT_FALSE(v.wheel_limited);
  EXPECT_NEAR(v.v_sent_m_s, 1.2, 1e-12);
  v = p.EncodeVelocity(0.0, -10.0);  // above 300 deg/s
  EXPECT_TRUE(v.turn_limited);
  // 1.2 m/s and 300 deg/s together: the outer track would need 2.74 m/s, 137
  // steps: both tracks scaled by one factor, keeping the curvature v / w.
  v = p.EncodeVelocity(1.2, 300 * M_PI / 180);
  EXPECT_TRUE(v.limited);
  EXPECT_TRUE(v.wheel_limited);
  EXPECT_FALSE(v.speed_limited);
  const Vel2Frame f = Decoded(v);
  EXPECT_EQ(f.right_sent, 126);
  EXPECT_LE(std::abs(f.left_sent), 126);
  EXPECT_NEAR(v.v_sent_m_s / v.w_sent_rad_s, 1.2 / (300 * M_PI / 180), 0.01);
  v = p.EncodeVelocity(std::nan(""), 0.3);
  EXPECT_TRUE(v.limited);
  EXPECT_TRUE(v.not_finite);
  EXPECT_EQ(Decoded(v).right_sent, 0);
  EXPECT_EQ(Decoded(v).left_sent, 0);
}

TEST(ArcosVelocity, OtherCommandsAreTheCodecsPackets) {
  ArcosProtocol p;
  const WireBytes stop = p.EncodeStop(), estop = p.EncodeEStop(), pulse = p.EncodeKeepAlive(),
                  enable = p.EncodeEnableMotors(true);
  EXPECT_EQ(stop.bytes[3], command::kStop);
  EXPECT_EQ(estop.bytes[3], command::kEStop);
  EXPECT_EQ(pulse.bytes[3], command::kPulse);
  EXPECT_EQ(pulse.size, 6u);
  EXPECT_EQ(enable.size, 9u);
  EXPECT_EQ(enable.bytes[5], 1);
}

TEST(ArcosGeometryTest, BadGeometryIsRefused) {
  ArcosGeometry g;
  g.track_width_m = 0;
  EXPECT_THROW(ArcosProtocol{g}, std::invalid_argument);
  g = ArcosGeometry{};
  g.vel2_divisor_mm_s = std::nan("");
  EXPECT_THROW(ArcosProtocol{g}, std::invalid_argument);
}

PacketResult Feed(ArcosProtocol* p, const Sip& sip, BaseState* state) {
  const Frame f = FramePacket(EncodeSip(sip));
  p->Write(f.data(), f.size);
  PacketView view;
  EXPECT_TRUE(p->NextPacket(&view));
  return p->OnPacket(view, 0, state);
}

TEST(ArcosStatus, SipsBecomeTheBaseStateInSi) {
  ArcosProtocol p;
  BaseState state;
  Sip sip;
  sip.type = kSipMoving;
  sip.x_count = 32700;
  sip.heading = 0;
  ASSERT_EQ(Feed(&p, sip, &state).kind, PacketKind::kStatus);
  EXPECT_EQ(state.x_m, 0.0);
  sip.x_count = 132;  // 200 counts forward, across the wrap
  sip.left_velocity = 100;
  sip.right_velocity = 394;  // w = 0.294 / 0.588 = 0.5 rad/s
  sip.battery_dv = 131;
  sip.flags = kSipFlagMotorsEnabled;
  sip.front_bumpers = 0x02;
  sip.right_stalled = true;
  ASSERT_EQ(Feed(&p, sip, &state).kind, PacketKind::kStatus);
  EXPECT_NEAR(state.x_m, 0.2, 1e-12);
  EXPECT_NEAR(state.v_m_s, 0.247, 1e-12);
  EXPECT_NEAR(state.w_rad_s, 0.5, 1e-12);
  EXPECT_NEAR(state.battery_v, 13.1, 1e-12);
  EXPECT_TRUE(state.motors_enabled);
  EXPECT_TRUE(state.bumper_front);
  EXPECT_FALSE(state.bumper_rear);
  EXPECT_TRUE(state.right_stalled);
  EXPECT_FALSE(state.left_stalled);
  EXPECT_EQ(state.status_count, 2);
}

TEST(ArcosStatus, OtherAndMalformedPackets) {
  ArcosProtocol p;
  BaseState state;
  Packet echo;
  echo.Push(0);
  const PacketView echo_view{echo.data.data(), echo.size};
  EXPECT_EQ(p.OnPacket(echo_view, 0, &state).kind, PacketKind::kOther);
  Packet shortsip = EncodeSip(Sip{});
  shortsip.size = 10;
  const PacketView bad{shortsip.data.data(), shortsip.size};
  const PacketResult r = p.OnPacket(bad, 0, &state);
  EXPECT_EQ(r.kind, PacketKind::kMalformed);
  EXPECT_STRNE(r.error, "");
  EXPECT_EQ(state.status_count, 0);
}

}  // namespace
}  // namespace vsgrasp::arcos
