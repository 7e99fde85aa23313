#include "common/m5/host_codec.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "common/m5/state_word.h"
#include "tests/common/m5/m5_test_frames.h"

namespace vsgrasp {
namespace m5 {
namespace {

// Each expected frame was written by hand from the layout (docs/hardware.md §1):
// id = base + module, byte 0 command, byte 1 parameter or mode, bytes 2-5 the value
// little-endian (1.0f = 3F800000 -> 00 00 80 3F), bytes 6-7 FSTEP's time.
TEST(M5HostCodecTest, EncodesEveryRequestAsTheGoldenFrame) {
  // Commands to one module and to all.
  EXPECT_EQ(Candump(EncodeReset(1)), "0E1#00");
  EXPECT_EQ(Candump(EncodeHome(4)), "0E4#01");
  EXPECT_EQ(Candump(EncodeHalt(2)), "0E2#02");
  EXPECT_EQ(Candump(EncodeHalt(31)), "0FF#02");
  EXPECT_EQ(Candump(EncodeBroadcastReset()), "100#00");
  EXPECT_EQ(Candump(EncodeBroadcastHome()), "100#01");
  EXPECT_EQ(Candump(EncodeBroadcastHalt()), "100#02");
  EXPECT_EQ(Candump(EncodeWatchdogRefresh()), "100#07");
  EXPECT_EQ(Candump(EncodeSavePos()), "100#0E");
  EXPECT_EQ(Candump(EncodeStartMove()), "100#0F");
  // Parameter writes: ramp velocity 0.5 rad/s (3F000000), ramp acceleration 2.0
  // rad/s^2 (40000000), soft minimum -1.5 rad (BFC00000), configuration word 1,
  // encoder-tick limit -2 (FFFFFFFE).
  EXPECT_EQ(Candump(EncodeSetExtendedFloat(1, Parameter::kActFrampVel, 0.5f)), "0E1#084F0000003F");
  EXPECT_EQ(Candump(EncodeSetExtendedFloat(1, Parameter::kActFrampAcc, 2.0f)), "0E1#085000000040");
  EXPECT_EQ(Candump(EncodeSetExtendedFloat(2, Parameter::kActFminPos, -1.5f)), "0E2#08450000C0BF");
  EXPECT_EQ(Candump(EncodeSetExtendedUint32(3, Parameter::kActConfig, 1)), "0E3#083901000000");
  EXPECT_EQ(Candump(EncodeSetExtendedInt32(3, Parameter::kActIminPos, -2)), "0E3#085CFEFFFFFF");
  // Parameter reads (docs/hardware.md's SLCAN example: t0C220A3C).
  EXPECT_EQ(Candump(EncodeGetExtended(2, Parameter::kActFpos)), "0C2#0A3C");
  EXPECT_EQ(Candump(EncodeGetExtended(5, Parameter::kDefVersion)), "0C5#0A1D");
  EXPECT_EQ(Candump(EncodeGetExtended(1, Parameter::kActFposStateDio)), "0C1#0A62");
  // Motion, plain and acknowledged: FRAMP to 1.0 rad (the brief's example), to 0.5
  // rad (docs' SLCAN example t0E260B040000003F), FSTEP to 0.25 rad (3E800000) in
  // 60 ms (003C), FVEL -0.5 rad/s (BF000000), FCUR 1.5 A (3FC00000).
  EXPECT_EQ(Candump(EncodeFramp(3, 1.0f)), "0E3#0B040000803F");
  EXPECT_EQ(Candump(EncodeFramp(2, 0.5f)), "0E2#0B040000003F");
  EXPECT_EQ(Candump(EncodeFramp(3, 1.0f, MotionReply::kWithState)), "0E3#0B0E0000803F");
  EXPECT_EQ(Candump(EncodeFstep(4, 0.25f, 60)), "0E4#0B060000803E3C00");
  EXPECT_EQ(Candump(EncodeFstep(4, 0.25f, 60, MotionReply::kWithState)), "0E4#0B100000803E3C00");
  EXPECT_EQ(Candump(EncodeFstep(1, 0.0f, 0x1234)), "0E1#0B06000000003412");
  EXPECT_EQ(Candump(EncodeFvel(1, -0.5f)), "0E1#0B07000000BF");
  EXPECT_EQ(Candump(EncodeFvel(1, -0.5f, MotionReply::kWithState)), "0E1#0B11000000BF");
  EXPECT_EQ(Candump(EncodeFcur(2, 1.5f)), "0E2#0B080000C03F");
  EXPECT_EQ(Candump(EncodeFcur(2, 1.5f, MotionReply::kWithState)), "0E2#0B120000C03F");
}

TEST(M5HostCodecTest, ParsesCommandAcknowledgements) {
  const ReplyResult r = ParseReply(FrameFromCandump("0A3#00"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.kind, ReplyKind::kCommandAck);
  EXPECT_EQ(r.reply.module_id, 3);
  EXPECT_EQ(r.reply.command, Command::kReset);
  EXPECT_TRUE(IsReplyTo(r.reply, EncodeReset(3)));
  EXPECT_FALSE(IsReplyTo(r.reply, EncodeReset(2)));
  EXPECT_FALSE(IsReplyTo(r.reply, EncodeHome(3)));
  // Echoing two bytes is fine too; 0xBF is module 31.
  const ReplyResult home = ParseReply(FrameFromCandump("0BF#0100"));
  ASSERT_TRUE(home.ok());
  EXPECT_EQ(home.reply.module_id, 31);
  EXPECT_EQ(home.reply.command, Command::kHome);
  EXPECT_EQ(ParseReply(FrameFromCandump("0A2#02")).reply.command, Command::kHalt);
}

TEST(M5HostCodecTest, ParsesTheSetExtendedAcknowledgementWith0x64) {
  const ReplyResult r = ParseReply(FrameFromCandump("0A1#084F64"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.kind, ReplyKind::kSetExtendedAck);
  EXPECT_EQ(r.reply.parameter, Parameter::kActFrampVel);
  EXPECT_TRUE(IsReplyTo(r.reply, EncodeSetExtendedFloat(1, Parameter::kActFrampVel, 0.5f)));
  EXPECT_FALSE(IsReplyTo(r.reply, EncodeSetExtendedFloat(1, Parameter::kActFrampAcc, 0.5f)));
}

TEST(M5HostCodecTest, ParsesGetExtendedRepliesByTheParametersType) {
  // Float: ACT_FPOS 0.5 rad.
  ReplyResult r = ParseReply(FrameFromCandump("0A2#0A3C0000003F"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.kind, ReplyKind::kGetExtended);
  EXPECT_EQ(r.reply.parameter, Parameter::kActFpos);
  EXPECT_EQ(r.reply.value_type, ValueType::kFloat);
  EXPECT_EQ(r.reply.value_float, 0.5f);
  EXPECT_TRUE(IsReplyTo(r.reply, EncodeGetExtended(2, Parameter::kActFpos)));
  EXPECT_FALSE(IsReplyTo(r.reply, EncodeGetExtended(2, Parameter::kActFvel)));
  // uint32: the state word ERROR|HALT|MOTION.
  r = ParseReply(FrameFromCandump("0A1#0A2705080000"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.reply.value_type, ValueType::kUint32);
  EXPECT_EQ(r.reply.value_uint32, state::kError | state::kHalt | state::kMotion);
  // uint32: serial number 12345 (00003039).
  r = ParseReply(FrameFromCandump("0A1#0A1A39300000"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.reply.value_uint32, 12345u);
  // uint16: DEF_VERSION 0x3518 in bytes 2-3.
  r = ParseReply(FrameFromCandump("0A4#0A1D1835"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.value_type, ValueType::kUint16);
  EXPECT_EQ(r.reply.value_uint32, 0x3518u);
  // int32: encoder ticks -2.
  r = ParseReply(FrameFromCandump("0A3#0A5AFEFFFFFF"));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.reply.value_type, ValueType::kInt32);
  EXPECT_EQ(r.reply.value_int32, -2);
  // ACT_FPOSSTATEDIO: 1.0 rad, short state RAMP_END|MOTION (0x30), I/O 0x00.
  r = ParseReply(FrameFromCandump("0A2#0A620000803F3000"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.value_type, ValueType::kPosStateDio);
  EXPECT_EQ(r.reply.position_rad, 1.0f);
  EXPECT_EQ(r.reply.short_state, short_state::kMotion | short_state::kRampEnd);
  EXPECT_EQ(r.reply.dio, 0);
  EXPECT_TRUE(IsReplyTo(r.reply, EncodeGetExtended(2, Parameter::kActFposStateDio)));
}

TEST(M5HostCodecTest, ParsesMotionRepliesPlainAndWithState) {
  ReplyResult r = ParseReply(FrameFromCandump("0A1#0B07"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.kind, ReplyKind::kMotionEcho);
  EXPECT_EQ(r.reply.mode, MotionMode::kFvel);
  EXPECT_TRUE(IsReplyTo(r.reply, EncodeFvel(1, 0.1f)));
  EXPECT_FALSE(IsReplyTo(r.reply, EncodeFvel(1, 0.1f, MotionReply::kWithState)));
  // FRAMP_ACK on module 3: at -1.0 rad (BF800000), moving, digital I/O 0x01.
  r = ParseReply(FrameFromCandump("0A3#0B0E000080BF1001"));
  ASSERT_TRUE(r.ok()) << DecodeErrorName(r.error);
  EXPECT_EQ(r.reply.kind, ReplyKind::kMotionState);
  EXPECT_EQ(r.reply.mode, MotionMode::kFrampAck);
  EXPECT_EQ(r.reply.position_rad, -1.0f);
  EXPECT_EQ(r.reply.short_state, short_state::kMotion);
  EXPECT_EQ(r.reply.dio, 0x01);
  EXPECT_TRUE(IsReplyTo(r.reply, EncodeFramp(3, 0.2f, MotionReply::kWithState)));
  EXPECT_FALSE(IsReplyTo(r.reply, EncodeFramp(3, 0.2f)));
  for (const char* text :
       {"0A4#0B100000803E2000", "0A4#0B110000803E2000", "0A4#0B120000803E2000"}) {
    const ReplyResult ack = ParseReply(FrameFromCandump(text));
    ASSERT_TRUE(ack.ok()) << text;
    EXPECT_EQ(ack.reply.kind, ReplyKind::kMotionState) << text;
    EXPECT_EQ(ack.reply.position_rad, 0.25f);
  }
}

struct MalformedReply {
  const char* frame;
  DecodeError error;
  uint8_t dlc_needed;
};

class M5MalformedReplyTest : public ::testing::TestWithParam<MalformedReply> {};

TEST_P(M5MalformedReplyTest, IsRejectedWithTheRightError) {
  const MalformedReply c = GetParam();
  const ReplyResult r = ParseReply(FrameFromCandump(c.frame));
  EXPECT_FALSE(r.ok()) << c.frame;
  EXPECT_EQ(r.error, c.error) << c.frame << ": " << DecodeErrorName(r.error);
  if (c.error == DecodeError::kWrongDlc) {
    EXPECT_EQ(r.dlc_needed, c.dlc_needed) << c.frame;
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryCase, M5MalformedReplyTest,
    ::testing::Values(
        // Wrong dlc: empty, or shorter than the reply's content.
        MalformedReply{"0A3#", DecodeError::kWrongDlc, 1},
        MalformedReply{"0A1#084F", DecodeError::kWrongDlc, 3},
        MalformedReply{"0A2#0A", DecodeError::kWrongDlc, 2},
        MalformedReply{"0A2#0A3C0000", DecodeError::kWrongDlc, 6},
        MalformedReply{"0A4#0A1D18", DecodeError::kWrongDlc, 4},
        MalformedReply{"0A2#0A620000803F30", DecodeError::kWrongDlc, 8},
        MalformedReply{"0A3#0B", DecodeError::kWrongDlc, 2},
        MalformedReply{"0A3#0B0E000080BF10", DecodeError::kWrongDlc, 8},
        // Unknown command, parameter, mode; a command no module acknowledges.
        MalformedReply{"0A3#03", DecodeError::kUnknownCommand, 0},
        MalformedReply{"0A3#FF", DecodeError::kUnknownCommand, 0},
        MalformedReply{"0A1#0AFF00000000", DecodeError::kUnknownParameter, 0},
        MalformedReply{"0A1#08FF64", DecodeError::kUnknownParameter, 0},
        MalformedReply{"0A3#0B05", DecodeError::kUnknownMotionMode, 0},
        MalformedReply{"0A3#0B0F000080BF1001", DecodeError::kUnknownMotionMode, 0},
        MalformedReply{"0A1#0F", DecodeError::kWrongIdForCommand, 0},
        MalformedReply{"0A1#07", DecodeError::kWrongIdForCommand, 0},
        // SET_EXTENDED acknowledged without 0x64.
        MalformedReply{"0A1#084F00", DecodeError::kBadAckByte, 0},
        // Non-finite floats: NaN (7FC00000), +inf (7F800000), -inf (FF800000).
        MalformedReply{"0A2#0A3C0000C07F", DecodeError::kNonFiniteFloat, 0},
        MalformedReply{"0A2#0A3C0000807F", DecodeError::kNonFiniteFloat, 0},
        MalformedReply{"0A2#0A620000C07F0000", DecodeError::kNonFiniteFloat, 0},
        MalformedReply{"0A3#0B0E000080FF1001", DecodeError::kNonFiniteFloat, 0},
        // Ids outside the acknowledgement range: module 0, past 31, requests,
        // broadcast, a state message; extended ids and remote frames.
        MalformedReply{"0A0#00", DecodeError::kNotAReplyId, 0},
        MalformedReply{"0C0#00", DecodeError::kNotAReplyId, 0},
        MalformedReply{"0E3#0B040000803F", DecodeError::kNotAReplyId, 0},
        MalformedReply{"0C2#0A3C", DecodeError::kNotAReplyId, 0},
        MalformedReply{"100#0F", DecodeError::kNotAReplyId, 0},
        MalformedReply{"063#0100", DecodeError::kStateMessage, 0},
        MalformedReply{"000000A3#00", DecodeError::kExtendedId, 0},
        MalformedReply{"0A3#R", DecodeError::kRemoteFrame, 0}));

TEST(M5HostCodecTest, NeverReadsPastDlcWhateverTheBytesAfterIt) {
  // A short frame with garbage beyond dlc decodes the same as with zeros there.
  CanFrame f = FrameFromCandump("0A2#0A3C");
  for (int i = 2; i < 8; ++i) f.data[i] = 0xFF;
  EXPECT_EQ(ParseReply(f).error, DecodeError::kWrongDlc);
  // dlc above 8 (an invalid frame from a careless caller) is rejected, not read.
  f.dlc = 9;
  EXPECT_EQ(ParseReply(f).error, DecodeError::kWrongDlc);
}

TEST(M5HostCodecTest, EveryErrorHasAName) {
  for (int e = 0; e <= static_cast<int>(DecodeError::kNotWritable); ++e) {
    EXPECT_STRNE(DecodeErrorName(static_cast<DecodeError>(e)), "?") << e;
  }
}

TEST(M5HostCodecDeathTest, EncodersDemandAValidModuleIdAndFiniteValues) {
  EXPECT_DEATH(EncodeReset(0), "IsValidModuleId");
  EXPECT_DEATH(EncodeFramp(32, 0.0f), "IsValidModuleId");
  EXPECT_DEATH(EncodeFvel(1, std::numeric_limits<float>::quiet_NaN()), "isfinite");
  EXPECT_DEATH(
      EncodeSetExtendedFloat(1, Parameter::kActFmaxVel, std::numeric_limits<float>::infinity()),
      "isfinite");
  // A parameter written with another type than its own, or a read-only one.
  EXPECT_DEATH(EncodeSetExtendedUint32(1, Parameter::kActFmaxVel, 1), "info.type == type");
  EXPECT_DEATH(EncodeSetExtendedFloat(1, Parameter::kActFpos, 1.0f), "Access::kRead");
}

}  // namespace
}  // namespace m5
}  // namespace vsgrasp
