#include "common/m5/module_codec.h"

#include <gtest/gtest.h>

#include <random>

#include "common/m5/host_codec.h"
#include "common/m5/state_word.h"
#include "tests/common/m5/m5_test_frames.h"

namespace vsgrasp {
namespace m5 {
namespace {

RequestResult DecodeOk(const CanFrame& frame) {
  const RequestResult r = DecodeRequest(frame);
  EXPECT_TRUE(r.ok()) << Candump(frame) << ": " << DecodeErrorName(r.error);
  return r;
}

TEST(M5ModuleCodecTest, DecodesEveryCommandTheHostEncodes) {
  struct Case {
    CanFrame frame;
    Command command;
    bool broadcast;
    int module_id;
  };
  const Case cases[] = {
      {EncodeReset(1), Command::kReset, false, 1},
      {EncodeHome(4), Command::kHome, false, 4},
      {EncodeHalt(31), Command::kHalt, false, 31},
      {EncodeBroadcastReset(), Command::kReset, true, 0},
      {EncodeBroadcastHome(), Command::kHome, true, 0},
      {EncodeBroadcastHalt(), Command::kHalt, true, 0},
      {EncodeWatchdogRefresh(), Command::kWatchdog, true, 0},
      {EncodeSavePos(), Command::kSavePos, true, 0},
      {EncodeStartMove(), Command::kStartMove, true, 0},
  };
  for (const Case& c : cases) {
    const RequestResult r = DecodeOk(c.frame);
    EXPECT_EQ(r.request.command, c.command) << Candump(c.frame);
    EXPECT_EQ(r.request.broadcast, c.broadcast) << Candump(c.frame);
    EXPECT_EQ(r.request.module_id, c.module_id) << Candump(c.frame);
  }
}

TEST(M5ModuleCodecTest, DecodesParameterWritesAndReadsWithTheirTypes) {
  RequestResult r = DecodeOk(EncodeSetExtendedFloat(2, Parameter::kActFrampAcc, 2.5f));
  EXPECT_EQ(r.request.command, Command::kSetExtended);
  EXPECT_EQ(r.request.parameter, Parameter::kActFrampAcc);
  EXPECT_EQ(r.request.value_type, ValueType::kFloat);
  EXPECT_EQ(r.request.value_float, 2.5f);
  r = DecodeOk(EncodeSetExtendedUint32(3, Parameter::kActConfig, 0xDEADBEEF));
  EXPECT_EQ(r.request.value_type, ValueType::kUint32);
  EXPECT_EQ(r.request.value_uint32, 0xDEADBEEFu);
  r = DecodeOk(EncodeSetExtendedInt32(3, Parameter::kActImaxPos, -123456));
  EXPECT_EQ(r.request.value_type, ValueType::kInt32);
  EXPECT_EQ(r.request.value_int32, -123456);
  r = DecodeOk(EncodeGetExtended(5, Parameter::kDefVersion));
  EXPECT_EQ(r.request.command, Command::kGetExtended);
  EXPECT_EQ(r.request.module_id, 5);
  EXPECT_EQ(r.request.parameter, Parameter::kDefVersion);
  EXPECT_EQ(r.request.value_type, ValueType::kUint16);
}

TEST(M5ModuleCodecTest, DecodesEveryMotionModeWithValueAndTime) {
  for (MotionReply reply : {MotionReply::kEcho, MotionReply::kWithState}) {
    const bool ack = reply == MotionReply::kWithState;
    RequestResult r = DecodeOk(EncodeFramp(3, 1.25f, reply));
    EXPECT_EQ(r.request.mode, ack ? MotionMode::kFrampAck : MotionMode::kFramp);
    EXPECT_EQ(r.request.motion_value, 1.25f);
    r = DecodeOk(EncodeFstep(4, -0.75f, 65535, reply));
    EXPECT_EQ(r.request.mode, ack ? MotionMode::kFstepAck : MotionMode::kFstep);
    EXPECT_EQ(r.request.motion_value, -0.75f);
    EXPECT_EQ(r.request.time_ms, 65535);
    r = DecodeOk(EncodeFvel(1, 0.3f, reply));
    EXPECT_EQ(r.request.mode, ack ? MotionMode::kFvelAck : MotionMode::kFvel);
    EXPECT_EQ(r.request.motion_value, 0.3f);
    EXPECT_EQ(r.request.time_ms, 0);
    r = DecodeOk(EncodeFcur(2, -2.0f, reply));
    EXPECT_EQ(r.request.mode, ack ? MotionMode::kFcurAck : MotionMode::kFcur);
    EXPECT_EQ(r.request.motion_value, -2.0f);
  }
}

TEST(M5ModuleCodecTest, EncodesRepliesAsTheGoldenFrames) {
  EXPECT_EQ(Candump(EncodeCommandAck(3, Command::kReset)), "0A3#00");
  EXPECT_EQ(Candump(EncodeCommandAck(1, Command::kHome)), "0A1#01");
  EXPECT_EQ(Candump(EncodeSetExtendedAck(1, Parameter::kActFrampVel)), "0A1#084F64");
  EXPECT_EQ(Candump(EncodeGetReplyFloat(2, Parameter::kActFpos, 0.5f)), "0A2#0A3C0000003F");
  EXPECT_EQ(Candump(EncodeGetReplyUint32(1, Parameter::kActState, 0x805)), "0A1#0A2705080000");
  EXPECT_EQ(Candump(EncodeGetReplyUint16(4, Parameter::kDefVersion, 0x3518)), "0A4#0A1D1835");
  EXPECT_EQ(Candump(EncodeGetReplyInt32(3, Parameter::kActIpos, -2)), "0A3#0A5AFEFFFFFF");
  EXPECT_EQ(Candump(EncodeGetReplyPosStateDio(2, 1.0f, 0x30, 0x00)), "0A2#0A620000803F3000");
  EXPECT_EQ(Candump(EncodeMotionEcho(1, MotionMode::kFvel)), "0A1#0B07");
  EXPECT_EQ(Candump(EncodeMotionStateReply(3, MotionMode::kFrampAck, -1.0f, 0x10, 0x01)),
            "0A3#0B0E000080BF1001");
}

// The whole exchange, both codecs: what the host sends decodes on the module side;
// the module's reply parses on the host side and matches the request.
TEST(M5ModuleCodecTest, RequestAndReplyRoundTripThroughBothCodecs) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> value(-10.0f, 10.0f);
  for (int trial = 0; trial < 200; ++trial) {
    const int id = 1 + static_cast<int>(rng() % 31);
    const float v = value(rng);
    const uint8_t state_byte = static_cast<uint8_t>(rng());
    const uint8_t dio = static_cast<uint8_t>(rng());
    const CanFrame requests[] = {
        EncodeReset(id),
        EncodeHalt(id),
        EncodeSetExtendedFloat(id, Parameter::kActFmaxVel, v),
        EncodeGetExtended(id, Parameter::kActFvel),
        EncodeGetExtended(id, Parameter::kActFposStateDio),
        EncodeFramp(id, v, MotionReply::kWithState),
        EncodeFstep(id, v, static_cast<uint16_t>(rng()), MotionReply::kWithState),
        EncodeFvel(id, v),
    };
    for (const CanFrame& request : requests) {
      const RequestResult q = DecodeOk(request);
      ASSERT_EQ(q.request.module_id, id);
      CanFrame reply_frame;
      switch (q.request.command) {
        case Command::kReset:
        case Command::kHalt:
          reply_frame = EncodeCommandAck(id, q.request.command);
          break;
        case Command::kSetExtended:
          EXPECT_EQ(q.request.value_float, v);
          reply_frame = EncodeSetExtendedAck(id, q.request.parameter);
          break;
        case Command::kGetExtended:
          reply_frame = q.request.value_type == ValueType::kPosStateDio
                            ? EncodeGetReplyPosStateDio(id, v, state_byte, dio)
                            : EncodeGetReplyFloat(id, q.request.parameter, v);
          break;
        case Command::kSetMotion:
          EXPECT_EQ(q.request.motion_value, v);
          reply_frame = IsAcknowledgedMode(q.request.mode)
                            ? EncodeMotionStateReply(id, q.request.mode, v, state_byte, dio)
                            : EncodeMotionEcho(id, q.request.mode);
          break;
        default:
          FAIL() << Candump(request);
      }
      const ReplyResult r = ParseReply(reply_frame);
      ASSERT_TRUE(r.ok()) << Candump(reply_frame) << ": " << DecodeErrorName(r.error);
      EXPECT_TRUE(IsReplyTo(r.reply, request)) << Candump(request) << " / " << Candump(reply_frame);
      if (r.reply.kind == ReplyKind::kMotionState ||
          (r.reply.kind == ReplyKind::kGetExtended &&
           r.reply.value_type == ValueType::kPosStateDio)) {
        EXPECT_EQ(r.reply.position_rad, v);
        EXPECT_EQ(r.reply.short_state, state_byte);
        EXPECT_EQ(r.reply.dio, dio);
      } else if (r.reply.kind == ReplyKind::kGetExtended) {
        EXPECT_EQ(r.reply.value_float, v);
      }
    }
  }
}

struct MalformedRequest {
  const char* frame;
  DecodeError error;
  uint8_t dlc_needed;
};

class M5MalformedRequestTest : public ::testing::TestWithParam<MalformedRequest> {};

TEST_P(M5MalformedRequestTest, IsRejectedWithTheRightError) {
  const MalformedRequest c = GetParam();
  const RequestResult r = DecodeRequest(FrameFromCandump(c.frame));
  EXPECT_FALSE(r.ok()) << c.frame;
  EXPECT_EQ(r.error, c.error) << c.frame << ": " << DecodeErrorName(r.error);
  if (c.error == DecodeError::kWrongDlc) {
    EXPECT_EQ(r.dlc_needed, c.dlc_needed) << c.frame;
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryCase, M5MalformedRequestTest,
    ::testing::Values(MalformedRequest{"0E3#", DecodeError::kWrongDlc, 1},
                      MalformedRequest{"0C2#0A", DecodeError::kWrongDlc, 2},
                      MalformedRequest{"0E1#084F0000", DecodeError::kWrongDlc, 6},
                      MalformedRequest{"0E3#0B04", DecodeError::kWrongDlc, 6},
                      MalformedRequest{"0E3#0B", DecodeError::kWrongDlc, 6},
                      MalformedRequest{"0E4#0B060000803E", DecodeError::kWrongDlc, 8},
                      MalformedRequest{"0E4#0B100000803E3C", DecodeError::kWrongDlc, 8},
                      MalformedRequest{"0E3#05", DecodeError::kUnknownCommand, 0},
                      MalformedRequest{"100#FF", DecodeError::kUnknownCommand, 0},
                      MalformedRequest{"0C2#0AFF", DecodeError::kUnknownParameter, 0},
                      MalformedRequest{"0E2#08FF00000000", DecodeError::kUnknownParameter, 0},
                      MalformedRequest{"0E3#0B050000803F", DecodeError::kUnknownMotionMode, 0},
                      MalformedRequest{"0E3#0B040000C07F", DecodeError::kNonFiniteFloat, 0},
                      MalformedRequest{"0E1#084F0000807F", DecodeError::kNonFiniteFloat, 0},
                      MalformedRequest{"0E2#083C0000803F", DecodeError::kNotWritable, 0},
                      MalformedRequest{"0E2#08270000803F", DecodeError::kNotWritable, 0},
                      // Commands on an id they do not travel on.
                      MalformedRequest{"0C2#0B040000803F", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"0C2#00", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"0E2#0A3C", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"0E1#0E", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"0E1#0F", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"0E1#07", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"100#0A3C", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"100#0B040000803F", DecodeError::kWrongIdForCommand, 0},
                      MalformedRequest{"100#084F0000003F", DecodeError::kWrongIdForCommand, 0},
                      // Ids that are no request: module 0, replies, state messages, other ids.
                      MalformedRequest{"0E0#00", DecodeError::kNotARequestId, 0},
                      MalformedRequest{"0C0#0A3C", DecodeError::kNotARequestId, 0},
                      MalformedRequest{"0A1#00", DecodeError::kNotARequestId, 0},
                      MalformedRequest{"061#00", DecodeError::kNotARequestId, 0},
                      MalformedRequest{"101#0F", DecodeError::kNotARequestId, 0},
                      MalformedRequest{"00000100#0F", DecodeError::kExtendedId, 0},
                      MalformedRequest{"0E3#R", DecodeError::kRemoteFrame, 0}));

TEST(M5ModuleCodecDeathTest, EncodersDemandTheRightFormForEachReply) {
  EXPECT_DEATH(EncodeCommandAck(1, Command::kSetMotion), "kReset");
  EXPECT_DEATH(EncodeMotionEcho(1, MotionMode::kFrampAck), "IsAcknowledgedMode");
  EXPECT_DEATH(EncodeMotionStateReply(1, MotionMode::kFramp, 0, 0, 0), "IsAcknowledgedMode");
  EXPECT_DEATH(EncodeGetReplyFloat(1, Parameter::kActState, 1.0f), "info.type == type");
  EXPECT_DEATH(EncodeGetReplyFloat(0, Parameter::kActFpos, 1.0f), "IsValidModuleId");
}

}  // namespace
}  // namespace m5
}  // namespace vsgrasp
