// ARCOS framing: golden packets worked out by hand from the protocol's
// definition (docs/hardware.md §4), the checksum on odd and even lengths, and
// UnframePacket's refusals.

#include "common/arcos/packet.h"

#include <gtest/gtest.h>

#include <vector>

#include "common/arcos/commands.h"

namespace vsgrasp::arcos {
namespace {

std::vector<std::uint8_t> Bytes(const Frame& f) { return {f.data(), f.data() + f.size}; }
using V = std::vector<std::uint8_t>;

TEST(ArcosChecksum, EvenLengthAddsBigEndianWords) {
  const std::uint8_t enable[] = {0x04, 0x3B, 0x01, 0x00};  // 0x043B + 0x0100
  EXPECT_EQ(Checksum(enable, 4), 0x053B);
}

TEST(ArcosChecksum, OddLengthXorsTheLastByte) {
  const std::uint8_t three[] = {0x01, 0x02, 0x03};  // 0x0102 ^ 0x03
  EXPECT_EQ(Checksum(three, 3), 0x0101);
  const std::uint8_t five[] = {0x12, 0x34, 0x56, 0x78, 0x9A};  // (0x1234 + 0x5678) ^ 0x9A
  EXPECT_EQ(Checksum(five, 5), 0x6836);
  const std::uint8_t one[] = {0x1D};  // no words: 0 ^ 0x1D
  EXPECT_EQ(Checksum(one, 1), 0x001D);
}

TEST(ArcosChecksum, SumIsKeptTo16Bits) {
  const std::uint8_t a[] = {0xFF, 0xFF, 0xFF, 0xFF};  // 0x1FFFE
  EXPECT_EQ(Checksum(a, 4), 0xFFFE);
  const std::uint8_t b[] = {0xFF, 0xFF, 0x00, 0x02};  // 0x10001
  EXPECT_EQ(Checksum(b, 4), 0x0001);
}

TEST(ArcosFrame, GoldenPackets) {
  EXPECT_EQ(Bytes(EncodeSync(0)), (V{0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00}));
  EXPECT_EQ(Bytes(EncodeSync(1)), (V{0xFA, 0xFB, 0x03, 0x01, 0x00, 0x01}));
  EXPECT_EQ(Bytes(EncodeSync(2)), (V{0xFA, 0xFB, 0x03, 0x02, 0x00, 0x02}));
  EXPECT_EQ(Bytes(EncodePulse()), (V{0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00}));
  EXPECT_EQ(Bytes(EncodeOpen()), (V{0xFA, 0xFB, 0x03, 0x01, 0x00, 0x01}));
  EXPECT_EQ(Bytes(EncodeClose()), (V{0xFA, 0xFB, 0x03, 0x02, 0x00, 0x02}));
  EXPECT_EQ(Bytes(EncodeEnable(true)), (V{0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x01, 0x00, 0x05, 0x3B}));
  EXPECT_EQ(Bytes(EncodeEnable(false)), (V{0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x00, 0x00, 0x04, 0x3B}));
  EXPECT_EQ(Bytes(EncodeStop()), (V{0xFA, 0xFB, 0x03, 0x1D, 0x00, 0x1D}));
  EXPECT_EQ(Bytes(EncodeEStop()), (V{0xFA, 0xFB, 0x03, 0x37, 0x00, 0x37}));
  // VEL 300 mm/s: 0B 3B 2C 01 -> 0x0B3B + 0x2C01 = 0x373C.
  EXPECT_EQ(Bytes(EncodeVel(300).frame), (V{0xFA, 0xFB, 0x06, 0x0B, 0x3B, 0x2C, 0x01, 0x37, 0x3C}));
}

TEST(ArcosFrame, NegativeArgumentsSendTheirMagnitude) {
  // VEL -100 mm/s: 0B 1B 64 00 -> 0x0B1B + 0x6400 = 0x6F1B.
  EXPECT_EQ(Bytes(EncodeVel(-100).frame),
            (V{0xFA, 0xFB, 0x06, 0x0B, 0x1B, 0x64, 0x00, 0x6F, 0x1B}));
  // RVEL -30 deg/s: 15 1B 1E 00 -> 0x151B + 0x1E00 = 0x331B.
  EXPECT_EQ(Bytes(EncodeRvel(-30).frame),
            (V{0xFA, 0xFB, 0x06, 0x15, 0x1B, 0x1E, 0x00, 0x33, 0x1B}));
  // ROTATE -1000: E8 03 little-endian.
  const IntCommandFrame rotate = EncodeRotate(-1000);
  EXPECT_EQ(rotate.frame.bytes[4], kArgNegativeInt);
  EXPECT_EQ(rotate.frame.bytes[5], 0xE8);
  EXPECT_EQ(rotate.frame.bytes[6], 0x03);
  EXPECT_FALSE(rotate.clamped);
}

TEST(ArcosFrame, AnIntegerBeyondTwoBytesIsClampedAndSaysSo) {
  const IntCommandFrame big = EncodeVel(40000);
  EXPECT_TRUE(big.clamped);
  EXPECT_EQ(big.sent, kMaxIntArgument);
  const IntCommandFrame small = EncodeVel(-40000);
  EXPECT_TRUE(small.clamped);
  EXPECT_EQ(small.sent, -kMaxIntArgument);
}

TEST(ArcosUnframe, AcceptsWhatFramePacketMakes) {
  const Frame f = EncodeEnable(true);
  Packet p;
  ASSERT_EQ(UnframePacket(f.data(), f.size, &p), UnframeError::kOk);
  EXPECT_EQ(p.size, 4u);
  EXPECT_EQ(p.type(), command::kEnable);
}

TEST(ArcosUnframe, RefusesEachKindOfBadPacket) {
  Packet p;
  Frame f = EncodeEnable(true);
  // The low checksum byte changed (p2os's check would pass this one).
  f.bytes[f.size - 1] ^= 0x01;
  EXPECT_EQ(UnframePacket(f.data(), f.size, &p), UnframeError::kBadChecksum);
  f = EncodeEnable(true);
  f.bytes[f.size - 2] ^= 0x80;  // the high byte
  EXPECT_EQ(UnframePacket(f.data(), f.size, &p), UnframeError::kBadChecksum);
  f = EncodeEnable(true);
  EXPECT_EQ(UnframePacket(f.data(), f.size - 1, &p), UnframeError::kTooShort);
  const std::uint8_t header[] = {0xFA, 0xFC, 0x03, 0x00, 0x00, 0x00};
  EXPECT_EQ(UnframePacket(header, 6, &p), UnframeError::kBadHeader);
  const std::uint8_t count[] = {0xFA, 0xFB, 0x02, 0x00, 0x00};
  EXPECT_EQ(UnframePacket(count, 5, &p), UnframeError::kBadCount);
  const std::uint8_t big[] = {0xFA, 0xFB, 198, 0x00};
  EXPECT_EQ(UnframePacket(big, 4, &p), UnframeError::kBadCount);
  const std::uint8_t trailing[] = {0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00, 0x00};
  EXPECT_EQ(UnframePacket(trailing, 7, &p), UnframeError::kTrailing);
}

TEST(ArcosFrame, TheLargestPacketIs200Bytes) {
  Packet p;
  while (p.Push(0x55)) {
  }
  EXPECT_EQ(p.size, kMaxDataBytes);
  const Frame f = FramePacket(p);
  EXPECT_EQ(f.size, kMaxPacketBytes);
  EXPECT_EQ(f.bytes[2], kMaxCount);
  Packet back;
  EXPECT_EQ(UnframePacket(f.data(), f.size, &back), UnframeError::kOk);
  EXPECT_EQ(back.size, kMaxDataBytes);
}

}  // namespace
}  // namespace vsgrasp::arcos
