// The arm's hardware-in-the-loop bus (simulator/hil_m5_bus.h) as pure logic:
// scripted host lines (candump -L frames, common/can/candump.h) go in through the
// SLCAN adapter; the adapter's answers and the modules' replies come out, and the
// simulator's module models do what the frames say: golden replies, FRAMP moves the
// setpoint, FSTEP waits for START_MOVE, GET_EXTENDED reads ModuleLimits, a target
// beyond the limits is an error until RESET, the watchdog, the gripper, and the
// faults at the wire (seeded drops, a silent module, an injected error).

#include "simulator/hil_m5_bus.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "common/can/candump.h"
#include "common/can/slcan_codec.h"
#include "common/can/slcan_stream.h"
#include "common/m5/host_codec.h"
#include "common/m5/state_word.h"

namespace vsgrasp::sim {
namespace {

constexpr double kDt = 0.001;

ModuleLimits LimitsOf(int i) {
  ModuleLimits l;
  l.soft_min_rad = -1.0 - 0.1 * i;
  l.soft_max_rad = 1.5 + 0.1 * i;
  l.max_velocity_rad_s = 1.0 + 0.25 * i;
  l.max_acceleration_rad_s2 = 2.0 + i;
  return l;
}

// Four modules, the gripper and the bus; the joints follow their setpoints exactly.
struct Rig {
  explicit Rig(const HilFaultConfig& faults = {}, uint64_t seed = 0)
      : modules{PowercubeModule(LimitsOf(0), 0.0, true), PowercubeModule(LimitsOf(1), 0.0, true),
                PowercubeModule(LimitsOf(2), 0.0, true), PowercubeModule(LimitsOf(3), 0.0, true)},
        gripper(GripperLimits{}, 0.05),
        wire(faults, seed),
        bus({&modules[0], &modules[1], &modules[2], &modules[3]}, &gripper, HilM5Options{}, &wire) {
    Measure();
  }

  void Measure() {
    for (int i = 0; i < 4; ++i) {
      bus.SetMeasured(
          i, {modules[i].setpoint_position_rad(), modules[i].setpoint_velocity_rad_s(), 0.0});
    }
    bus.SetMeasured(4, {gripper_width, 0.0, 0.0});
  }

  // The host's bytes in at the current time; the answers as tokens: "OK" (\r),
  // "z" (z\r), "BEL", or the candump form of a received frame.
  std::vector<std::string> Send(const std::string& bytes) {
    std::string out;
    bus.Receive(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), now, &out);
    bus.Tick(now);
    std::vector<std::string> tokens;
    SlcanStreamParser parser;
    SlcanEvent e;
    for (char c : out) {
      if (!parser.Push(static_cast<uint8_t>(c), &e)) continue;
      switch (e.kind) {
        case SlcanEventKind::kOk:
          tokens.push_back("OK");
          break;
        case SlcanEventKind::kTransmitted:
          tokens.push_back("z");
          break;
        case SlcanEventKind::kError:
          tokens.push_back("BEL");
          break;
        case SlcanEventKind::kFrame:
          tokens.push_back(FormatCandumpFrame(e.frame));
          break;
        case SlcanEventKind::kBadLine:
          tokens.push_back("BAD");
          break;
      }
    }
    return tokens;
  }
  // One frame in candump form, sent as an SLCAN transmit line.
  std::vector<std::string> Frame(const std::string& candump) {
    const CandumpParse p = ParseCandumpFrame(candump);
    EXPECT_TRUE(p.ok) << p.error;
    return Send(Line(p.frame));
  }
  std::vector<std::string> Frame(const CanFrame& f) { return Send(Line(f)); }
  static std::string Line(const CanFrame& f) {
    char line[kSlcanMaxLineChars];
    const size_t n = EncodeSlcanFrame(f, line, sizeof line);
    return std::string(line, n);
  }
  void Open() { ASSERT_EQ(Send("C\rS8\rO\r"), (std::vector<std::string>{"OK", "OK", "OK"})); }

  // Runs the models for `seconds` (the simulator's tick: modules, then the bus).
  void Run(double seconds) {
    const double end = now + seconds;
    while (now < end - 1e-12) {
      for (PowercubeModule& m : modules) m.Step(now, kDt, m.setpoint_position_rad());
      gripper_width = gripper.Step(kDt, gripper_width, 0.0, 0.0).width_m;
      now += kDt;
      Measure();
      bus.Tick(now);
    }
  }

  // A reply token parsed (the test fails if it is none).
  static m5::Reply Parsed(const std::string& token) {
    const CandumpParse p = ParseCandumpFrame(token);
    EXPECT_TRUE(p.ok) << token;
    const m5::ReplyResult r = m5::ParseReply(p.frame);
    EXPECT_TRUE(r.ok()) << token;
    return r.reply;
  }

  std::array<PowercubeModule, 4> modules;
  GripperModel gripper;
  double gripper_width = 0.05;
  HilWireFaults wire;
  HilM5Bus bus;
  double now = 0;
};

using Tokens = std::vector<std::string>;

TEST(HilM5BusTest, AdapterStartSequenceThenGoldenRepliesAfterTheAdaptersAnswer) {
  Rig rig;
  // A frame before the channel is open: the adapter refuses it, nothing reaches a module.
  EXPECT_EQ(rig.Frame("0E1#00"), Tokens{"BEL"});
  rig.Open();
  EXPECT_EQ(rig.Frame("0E1#00"), (Tokens{"z", "0A1#00"}));                // RESET
  EXPECT_EQ(rig.Frame("0C1#0A1D"), (Tokens{"z", "0A1#0A1D0001"}));        // DEF_VERSION
  EXPECT_EQ(rig.Frame("0C2#0A1A"), (Tokens{"z", "0A2#0A1A02005100"}));    // DEF_SERIALNO
  EXPECT_EQ(rig.Frame("0E3#084F0000003F"), (Tokens{"z", "0A3#084F64"}));  // FRAMPVEL 0.5
  EXPECT_EQ(rig.Frame("0E4#0B0400000000"), (Tokens{"z", "0A4#0B04"}));    // FRAMP 0: echo
  // Module 2, never reset: at rest, homed, brake on (0x202).
  EXPECT_EQ(rig.Frame("0C2#0A27"), (Tokens{"z", "0A2#0A2702020000"}));
  // Several lines in one read: each answer, then its reply, in order.
  EXPECT_EQ(rig.Send(Rig::Line(m5::EncodeReset(2)) + Rig::Line(m5::EncodeHalt(3))),
            (Tokens{"z", "0A2#00", "z", "0A3#02"}));
  EXPECT_EQ(rig.bus.stats().replies, 8);
}

TEST(HilM5BusTest, GetExtendedLimitsAreTheModulesLimits) {
  Rig rig;
  rig.Open();
  using m5::Parameter;
  for (int i = 0; i < 4; ++i) {
    const int id = i + 1;
    const ModuleLimits l = LimitsOf(i);
    const std::pair<Parameter, double> expected[] = {
        {Parameter::kActFminPos, l.soft_min_rad},
        {Parameter::kActFmaxPos, l.soft_max_rad},
        {Parameter::kActFmaxVel, l.max_velocity_rad_s},
        {Parameter::kActFmaxAcc, l.max_acceleration_rad_s2}};
    for (const auto& [parameter, value] : expected) {
      const Tokens t = rig.Frame(m5::EncodeGetExtended(id, parameter));
      ASSERT_EQ(t.size(), 2u);
      const m5::Reply r = Rig::Parsed(t[1]);
      EXPECT_EQ(r.module_id, id);
      EXPECT_EQ(r.parameter, parameter);
      EXPECT_EQ(r.value_float, static_cast<float>(value));
    }
  }
  // The gripper (id 5) in metres.
  const Tokens t = rig.Frame(m5::EncodeGetExtended(5, Parameter::kActFmaxPos));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(Rig::Parsed(t[1]).value_float, static_cast<float>(GripperLimits{}.max_width_m));
}

TEST(HilM5BusTest, FrampMovesTheSetpointAtTheWrittenRampVelocity) {
  Rig rig;
  rig.Open();
  rig.Frame(m5::EncodeSetExtendedFloat(2, m5::Parameter::kActFrampVel, 0.5f));
  rig.Frame(m5::EncodeSetExtendedFloat(2, m5::Parameter::kActFrampAcc, 1.0f));
  const Tokens t = rig.Frame(m5::EncodeFramp(2, 1.0f, m5::MotionReply::kWithState));
  ASSERT_EQ(t.size(), 2u);
  const m5::Reply ack = Rig::Parsed(t[1]);
  EXPECT_EQ(ack.kind, m5::ReplyKind::kMotionState);
  EXPECT_EQ(ack.position_rad, 0.0f);
  rig.Run(1.0);
  // 1 rad/s^2 to 0.5 rad/s: accelerating 0.5 s, then steady.
  EXPECT_NEAR(rig.modules[1].setpoint_velocity_rad_s(), 0.5, 1e-6);
  EXPECT_NEAR(rig.modules[1].setpoint_position_rad(), 0.125 + 0.25, 0.003);
  EXPECT_EQ(rig.modules[0].setpoint_position_rad(), 0.0);  // only module 2 moved
  rig.Run(2.0);
  EXPECT_DOUBLE_EQ(rig.modules[1].setpoint_position_rad(), 1.0);
  // ACT_FPOSSTATEDIO: there, ramp ended, not moving.
  const Tokens p = rig.Frame(m5::EncodeGetExtended(2, m5::Parameter::kActFposStateDio));
  ASSERT_EQ(p.size(), 2u);
  const m5::Reply r = Rig::Parsed(p[1]);
  EXPECT_EQ(r.position_rad, 1.0f);
  EXPECT_EQ(r.short_state, m5::short_state::kRampEnd);
}

TEST(HilM5BusTest, OutOfLimitFrampIsAnErrorOnTheWireUntilReset) {
  Rig rig;
  rig.Open();
  const Tokens t = rig.Frame(m5::EncodeFramp(1, 1.6f, m5::MotionReply::kWithState));  // max 1.5
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(Rig::Parsed(t[1]).short_state & m5::short_state::kError, m5::short_state::kError);
  EXPECT_EQ(rig.modules[0].error(), ModuleError::kPositionLimit);
  const Tokens s = rig.Frame(m5::EncodeGetExtended(1, m5::Parameter::kActState));
  ASSERT_EQ(s.size(), 2u);
  const uint32_t word = Rig::Parsed(s[1]).value_uint32;
  EXPECT_TRUE(word & m5::state::kError);
  EXPECT_TRUE(word & m5::state::kBeyondSoft);
  // In error the module ignores motion (answering still) ...
  rig.Frame(m5::EncodeFramp(1, 0.5f));
  rig.Run(0.5);
  EXPECT_EQ(rig.modules[0].setpoint_position_rad(), 0.0);
  // ... until RESET.
  EXPECT_EQ(rig.Frame(m5::EncodeReset(1)), (Tokens{"z", "0A1#00"}));
  EXPECT_EQ(rig.modules[0].error(), ModuleError::kNone);
  rig.Frame(m5::EncodeFramp(1, 0.5f));
  rig.Run(0.5);
  EXPECT_GT(rig.modules[0].setpoint_position_rad(), 0.05);
}

TEST(HilM5BusTest, FstepIsLatchedUntilStartMoveThenAllModulesMoveTogether) {
  Rig rig;
  rig.Open();
  EXPECT_EQ(rig.Frame(m5::EncodeFstep(1, 0.5f, 500)), (Tokens{"z", "0A1#0B06"}));
  const Tokens t = rig.Frame(m5::EncodeFstep(2, -0.3f, 500, m5::MotionReply::kWithState));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(Rig::Parsed(t[1]).kind, m5::ReplyKind::kMotionState);
  rig.Run(0.2);
  EXPECT_EQ(rig.modules[0].setpoint_position_rad(), 0.0);  // latched, not started
  EXPECT_EQ(rig.modules[1].setpoint_position_rad(), 0.0);
  EXPECT_EQ(rig.Frame("100#0F"), Tokens{"z"});  // START_MOVE: broadcast, nobody answers
  EXPECT_DOUBLE_EQ(rig.modules[0].step_velocity_rad_s(), 1.0);    // 0.5 rad in 0.5 s
  EXPECT_NEAR(rig.modules[1].step_velocity_rad_s(), -0.6, 1e-6);  // -0.3f: a float
  rig.Run(0.1);
  EXPECT_GT(rig.modules[0].setpoint_position_rad(), 0.0);
  EXPECT_LT(rig.modules[1].setpoint_position_rad(), 0.0);
  EXPECT_EQ(rig.modules[2].setpoint_position_rad(), 0.0);  // had nothing latched
  rig.Run(1.0);
  EXPECT_DOUBLE_EQ(rig.modules[0].setpoint_position_rad(), 0.5);
  EXPECT_DOUBLE_EQ(rig.modules[1].setpoint_position_rad(), static_cast<double>(-0.3f));
  // A latched step dropped by HALT never starts.
  rig.Frame(m5::EncodeReset(1));
  rig.Frame(m5::EncodeFstep(1, 0.0f, 100));
  rig.Frame(m5::EncodeHalt(1));
  rig.Frame(m5::EncodeStartMove());
  rig.Run(0.3);
  EXPECT_DOUBLE_EQ(rig.modules[0].setpoint_position_rad(), 0.5);
  EXPECT_EQ(rig.bus.stats().start_moves, 2);
}

TEST(HilM5BusTest, WatchdogArmedByTheFirstRefreshStopsEveryModuleWhenRefreshesCease) {
  Rig rig;
  rig.Open();
  rig.Frame(m5::EncodeFvel(3, 0.2f));
  rig.Run(0.05);
  rig.Frame(m5::EncodeFvel(3, 0.2f));  // the model's own velocity watchdog is 250 ms
  rig.Run(0.05);
  EXPECT_EQ(rig.bus.stats().watchdog_expiries, 0);  // never refreshed: not armed
  rig.Frame(m5::EncodeWatchdogRefresh());
  for (int i = 0; i < 5; ++i) {
    rig.Run(0.04);  // dumbo's 40 ms
    rig.Frame(m5::EncodeWatchdogRefresh());
    rig.Frame(m5::EncodeFvel(3, 0.2f));
  }
  EXPECT_EQ(rig.bus.stats().watchdog_expiries, 0);
  EXPECT_EQ(rig.modules[2].error(), ModuleError::kNone);
  rig.Run(0.099);
  EXPECT_EQ(rig.modules[2].error(), ModuleError::kNone);
  rig.Run(0.003);  // 0.1 s since the last refresh: every module in error
  EXPECT_EQ(rig.bus.stats().watchdog_expiries, 5);
  for (const PowercubeModule& m : rig.modules) EXPECT_EQ(m.error(), ModuleError::kWatchdog);
  EXPECT_TRUE(rig.gripper.state() & M5State::kHalt);
  rig.Run(0.5);
  EXPECT_EQ(rig.modules[2].setpoint_velocity_rad_s(), 0.0);
  // RESET clears it; the watchdog waits for the next refresh.
  rig.Send(Rig::Line(m5::EncodeBroadcastReset()));
  for (const PowercubeModule& m : rig.modules) EXPECT_EQ(m.error(), ModuleError::kNone);
  rig.Run(1.0);
  EXPECT_EQ(rig.bus.stats().watchdog_expiries, 5);
}

TEST(HilM5BusTest, GripperMovesAndGripsWithCurrentAsForce) {
  Rig rig;
  rig.Open();
  rig.Frame(m5::EncodeSetExtendedFloat(5, m5::Parameter::kActFrampVel, 0.02f));
  EXPECT_EQ(rig.Frame(m5::EncodeFramp(5, 0.03f)), (Tokens{"z", "0A5#0B04"}));
  rig.Run(0.5);
  EXPECT_NEAR(rig.gripper_width, 0.05 - 0.02 * 0.5, 1e-6);  // on its way at 20 mm/s
  // FCUR -1.5 A: grip at half the maximum current (kGripperMaxCurrentA), so
  // half the maximum force.
  rig.Frame(m5::EncodeFcur(5, -1.5f));
  const GripperServo servo = rig.gripper.Step(kDt, rig.gripper_width, 0, 0);
  EXPECT_DOUBLE_EQ(servo.force_limit_n, 100.0);
  EXPECT_DOUBLE_EQ(rig.bus.GripperCurrentA(100.0), -1.5);
  // A width beyond the jaws is answered, not obeyed, and counted.
  const int64_t rejected = rig.bus.stats().rejected;
  EXPECT_EQ(rig.Frame(m5::EncodeFramp(5, 0.2f)).size(), 2u);
  EXPECT_EQ(rig.bus.stats().rejected, rejected + 1);
}

TEST(HilM5BusTest, ATargetAtTheLimitInSinglePrecisionIsTheLimit) {
  // The driver opens the jaws fully with FRAMP to float(0.068 m), which is
  // 0.0680000037: the module compares in floats, so that is the limit, not
  // beyond it.
  Rig rig;
  rig.Open();
  rig.Frame(m5::EncodeSetExtendedFloat(5, m5::Parameter::kActFrampVel, 0.04f));
  const int64_t rejected = rig.bus.stats().rejected;
  rig.Frame(m5::EncodeFramp(5, static_cast<float>(GripperLimits{}.max_width_m)));
  EXPECT_EQ(rig.bus.stats().rejected, rejected);
  rig.Run(2.0);                         // 18 mm at 40 mm/s, with the ramps
  EXPECT_GT(rig.gripper_width, 0.067);  // open, to within the model's end of ramp
  // An arm module's soft limit likewise: float(1.6 rad) is above 1.6, yet no error.
  ASSERT_GT(static_cast<double>(static_cast<float>(LimitsOf(1).soft_max_rad)),
            LimitsOf(1).soft_max_rad);
  rig.Frame(m5::EncodeFramp(2, static_cast<float>(LimitsOf(1).soft_max_rad)));
  EXPECT_EQ(rig.modules[1].error(), ModuleError::kNone);
  rig.Run(0.5);
  EXPECT_GT(rig.modules[1].setpoint_position_rad(), 0.05);
}

TEST(HilM5BusTest, FrampToClosedWithACurrentLimitIsAGripAtThatCurrentsForce) {
  // How the arm driver grips: ACT_FMAXCUR, then FRAMP to 0, a current-limited
  // close that stalls on the object; 0.45 A is 30 N (200 N at 3 A).
  Rig rig;
  rig.Open();
  rig.Frame(m5::EncodeSetExtendedFloat(5, m5::Parameter::kActFmaxCur, 0.45f));
  rig.Frame(m5::EncodeSetExtendedFloat(5, m5::Parameter::kActFrampVel, 0.04f));
  rig.Frame(m5::EncodeFramp(5, 0.0f, m5::MotionReply::kWithState));
  const GripperServo servo = rig.gripper.Step(kDt, rig.gripper_width, 0, 0);
  EXPECT_NEAR(servo.force_limit_n, 30.0, 1e-4);
}

TEST(HilM5BusTest, FramesNoModuleReadsGetOnlyTheAdaptersAnswer) {
  Rig rig;
  rig.Open();
  EXPECT_EQ(rig.Frame("0E9#00"), Tokens{"z"});      // id 9: nobody there (discovery)
  EXPECT_EQ(rig.Frame("7FF#0102"), Tokens{"z"});    // no M5 request
  EXPECT_EQ(rig.Frame("0C1#0A5A"), Tokens{"z"});    // ACT_IPOS: not modelled
  EXPECT_EQ(rig.Frame("0E1#0B0400"), Tokens{"z"});  // FRAMP too short
  EXPECT_EQ(rig.Send("t0E1\r"), Tokens{"BEL"});     // a malformed line
  EXPECT_EQ(rig.Send("X\r"), Tokens{"BEL"});        // no such adapter command
  const HilM5Stats& s = rig.bus.stats();
  EXPECT_EQ(s.unanswered, 1);
  EXPECT_EQ(s.not_requests, 2);
  EXPECT_EQ(s.unsupported, 1);
  EXPECT_EQ(s.adapter_refusals, 2);
  EXPECT_EQ(s.replies, 0);
}

// ---- Faults at the wire ----

// Which of `n` DEF_VERSION requests to module 1 were answered.
std::vector<bool> Answered(Rig* rig, int n) {
  std::vector<bool> answered;
  for (int i = 0; i < n; ++i)
    answered.push_back(rig->Frame(m5::EncodeGetExtended(1, m5::Parameter::kDefVersion)).size() ==
                       2);
  return answered;
}

TEST(HilM5BusTest, SeededDropFractionsLoseRequestsAndRepliesReproducibly) {
  HilFaultConfig f;
  f.drop_request_fraction = 0.2;
  f.drop_reply_fraction = 0.1;
  Rig a(f, 7), b(f, 7), c(f, 8);
  a.Open();
  b.Open();
  c.Open();
  const std::vector<bool> ra = Answered(&a, 2000), rb = Answered(&b, 2000), rc = Answered(&c, 2000);
  EXPECT_EQ(ra, rb);  // the same seed, the same losses
  EXPECT_NE(ra, rc);
  const HilM5Stats& s = a.bus.stats();
  // 2000 * 0.2 = 400 requests lost (sd 18); of the 1600 answered, 160 replies (sd 12).
  EXPECT_NEAR(s.dropped_requests, 400, 90);
  EXPECT_NEAR(s.dropped_replies, 160, 60);
  EXPECT_EQ(s.replies + s.dropped_replies + s.dropped_requests, 2000);
  int answered = 0;
  for (bool x : ra) answered += x;
  EXPECT_EQ(answered, s.replies);
}

TEST(HilM5BusTest, ASilentModuleNeitherAnswersNorActsAndItsWatchdogStopsIt) {
  HilFaultConfig f;
  f.silent_modules.push_back({2, 1.0});
  Rig rig(f);
  rig.Open();
  rig.Frame(m5::EncodeWatchdogRefresh());
  EXPECT_EQ(rig.Frame(m5::EncodeGetExtended(2, m5::Parameter::kActFpos)).size(), 2u);
  for (int i = 0; i < 30; ++i) {
    rig.Run(0.04);
    rig.Frame(m5::EncodeWatchdogRefresh());
  }
  ASSERT_GT(rig.now, 1.0);
  EXPECT_EQ(rig.Frame(m5::EncodeGetExtended(2, m5::Parameter::kActFpos)), Tokens{"z"});
  EXPECT_EQ(rig.Frame(m5::EncodeFramp(2, 0.5f)), Tokens{"z"});
  EXPECT_EQ(rig.Frame(m5::EncodeGetExtended(1, m5::Parameter::kActFpos)).size(), 2u);
  rig.Run(0.2);
  EXPECT_EQ(rig.modules[1].setpoint_position_rad(), 0.0);  // the FRAMP never arrived
  // It no longer hears the refreshes: its watchdog ran out (the others' did not).
  EXPECT_EQ(rig.modules[1].error(), ModuleError::kWatchdog);
  EXPECT_EQ(rig.modules[0].error(), ModuleError::kWatchdog);  // nobody refreshed for 0.2 s
  EXPECT_EQ(rig.bus.stats().unanswered, 2);
}

TEST(HilM5BusTest, AnInjectedErrorShowsOnTheWire) {
  Rig rig;
  rig.Open();
  rig.modules[2].InjectError();  // what the scenario's faults.module_error does
  const Tokens s = rig.Frame(m5::EncodeGetExtended(3, m5::Parameter::kActState));
  ASSERT_EQ(s.size(), 2u);
  EXPECT_TRUE(Rig::Parsed(s[1]).value_uint32 & m5::state::kError);
  const Tokens m = rig.Frame(m5::EncodeFvel(3, 0.1f, m5::MotionReply::kWithState));
  ASSERT_EQ(m.size(), 2u);
  EXPECT_TRUE(Rig::Parsed(m[1]).short_state & m5::short_state::kError);
  rig.Run(0.2);
  EXPECT_EQ(rig.modules[2].setpoint_velocity_rad_s(), 0.0);
}

}  // namespace
}  // namespace vsgrasp::sim
