// ARCOS client commands: VEL2's wheel bytes and its reported clamping, and the
// robot side's decoder (every command back from its encoder; clear errors).

#include "common/arcos/commands.h"

#include <gtest/gtest.h>

#include <cstring>
#include <vector>

namespace vsgrasp::arcos {
namespace {

Packet Data(const Frame& f) {
  Packet p;
  EXPECT_EQ(UnframePacket(f.data(), f.size, &p), UnframeError::kOk);
  return p;
}

Packet Raw(std::vector<std::uint8_t> bytes) {
  Packet p;
  for (std::uint8_t b : bytes) p.Push(b);
  return p;
}

TEST(ArcosVel2, GoldenPacketRightInTheLowByte) {
  // Right 10, left -5: 20 3B 0A FB -> 0x203B + 0x0AFB = 0x2B36.
  const Vel2Frame f = EncodeVel2(10, -5);
  const std::vector<std::uint8_t> bytes(f.frame.data(), f.frame.data() + f.frame.size);
  EXPECT_EQ(bytes,
            (std::vector<std::uint8_t>{0xFA, 0xFB, 0x06, 0x20, 0x3B, 0x0A, 0xFB, 0x2B, 0x36}));
  EXPECT_FALSE(f.clamped());
}

TEST(ArcosVel2, ClampingIsReportedPerWheel) {
  const Vel2Frame f = EncodeVel2(200, -127);
  EXPECT_TRUE(f.clamped());
  EXPECT_TRUE(f.right_clamped);
  EXPECT_TRUE(f.left_clamped);
  EXPECT_EQ(f.right_sent, 126);
  EXPECT_EQ(f.left_sent, -126);
  const Vel2Frame edge = EncodeVel2(126, -126);
  EXPECT_FALSE(edge.clamped());
  const Vel2Frame one = EncodeVel2(0, 130);
  EXPECT_FALSE(one.right_clamped);
  EXPECT_TRUE(one.left_clamped);
  ClientCommand c;
  ASSERT_EQ(DecodeCommand(Data(f.frame), &c), CommandError::kOk);
  EXPECT_EQ(c.right_units, 126);
  EXPECT_EQ(c.left_units, -126);
}

TEST(ArcosDecodeCommand, EveryEncoderRoundTrips) {
  ClientCommand c;
  for (int n = 0; n <= 2; ++n) {
    ASSERT_EQ(DecodeCommand(Data(EncodeSync(n)), &c), CommandError::kOk);
    EXPECT_EQ(c.number, n);
    EXPECT_EQ(c.argument, ArgumentKind::kNone);
  }
  ASSERT_EQ(DecodeCommand(Data(EncodeEnable(true)), &c), CommandError::kOk);
  EXPECT_EQ(c.number, command::kEnable);
  EXPECT_EQ(c.value, 1);
  ASSERT_EQ(DecodeCommand(Data(EncodeVel(-1200).frame), &c), CommandError::kOk);
  EXPECT_EQ(c.number, command::kVel);
  EXPECT_EQ(c.argument, ArgumentKind::kInt);
  EXPECT_EQ(c.value, -1200);
  ASSERT_EQ(DecodeCommand(Data(EncodeRvel(45).frame), &c), CommandError::kOk);
  EXPECT_EQ(c.value, 45);
  ASSERT_EQ(DecodeCommand(Data(EncodeRotate(-7).frame), &c), CommandError::kOk);
  EXPECT_EQ(c.number, command::kRotate);
  EXPECT_EQ(c.value, -7);
  ASSERT_EQ(DecodeCommand(Data(EncodeVel2(-3, 100).frame), &c), CommandError::kOk);
  EXPECT_EQ(c.argument, ArgumentKind::kVel2);
  EXPECT_EQ(c.right_units, -3);
  EXPECT_EQ(c.left_units, 100);
  ASSERT_EQ(DecodeCommand(Data(EncodeStop()), &c), CommandError::kOk);
  EXPECT_EQ(c.number, command::kStop);
  ASSERT_EQ(DecodeCommand(Data(EncodeEStop()), &c), CommandError::kOk);
  EXPECT_EQ(c.number, command::kEStop);
  EXPECT_STREQ(CommandName(command::kVel2), "VEL2");
}

TEST(ArcosDecodeCommand, ClearErrors) {
  ClientCommand c;
  EXPECT_EQ(DecodeCommand(Packet{}, &c), CommandError::kEmpty);
  EXPECT_EQ(DecodeCommand(Raw({0x63}), &c), CommandError::kUnknownCommand);
  EXPECT_EQ(DecodeCommand(Raw({command::kVel}), &c), CommandError::kMissingArgument);
  EXPECT_EQ(DecodeCommand(Raw({command::kStop, 0x3B, 0, 0}), &c),
            CommandError::kUnexpectedArgument);
  EXPECT_EQ(DecodeCommand(Raw({command::kVel, 0x4B, 0, 0}), &c), CommandError::kBadArgumentType);
  EXPECT_EQ(DecodeCommand(Raw({command::kVel, 0x2B, 1, 'a'}), &c), CommandError::kBadArgumentType);
  EXPECT_EQ(DecodeCommand(Raw({command::kVel, 0x3B, 1}), &c), CommandError::kTruncatedArgument);
  EXPECT_EQ(DecodeCommand(Raw({command::kVel, 0x3B, 1, 0, 9}), &c), CommandError::kTrailingBytes);
  EXPECT_EQ(DecodeCommand(Raw({command::kEnable, 0x3B, 2, 0}), &c), CommandError::kBadValue);
  // VEL2's bytes are signed bytes under 0x3B; 0x1B makes no sense for it.
  EXPECT_EQ(DecodeCommand(Raw({command::kVel2, 0x1B, 1, 1}), &c), CommandError::kBadArgumentType);
  // -127 (0x81) is beyond VEL2's +-126.
  EXPECT_EQ(DecodeCommand(Raw({command::kVel2, 0x3B, 0x81, 0}), &c), CommandError::kBadValue);
  EXPECT_STRNE(ToString(CommandError::kBadValue), "");
}

TEST(ArcosStringCommand, RoundTripsAndRefusesTooLong) {
  Frame f;
  ASSERT_TRUE(EncodeStringCommand(15, "hello", 5, &f));
  char text[kMaxDataBytes];
  std::size_t n = 0;
  ASSERT_EQ(DecodeStringCommand(Data(f), text, sizeof text, &n), CommandError::kOk);
  EXPECT_EQ(n, 5u);
  EXPECT_STREQ(text, "hello");
  EXPECT_EQ(f.bytes[4], kArgString);
  const std::string long_text(193, 'x');
  EXPECT_FALSE(EncodeStringCommand(15, long_text.data(), long_text.size(), &f));
  EXPECT_TRUE(EncodeStringCommand(15, long_text.data(), 192, &f));
  EXPECT_EQ(DecodeStringCommand(Raw({15, 0x2B, 4, 'a'}), text, sizeof text, &n),
            CommandError::kTruncatedArgument);
}

}  // namespace
}  // namespace vsgrasp::arcos
