#include "common/can/bus_load.h"

#include <gtest/gtest.h>

namespace vsgrasp {
namespace {

TEST(BusLoadTest, StandardFrameIs47Plus8NBitsWithoutStuffing) {
  for (int n = 0; n <= 8; ++n) EXPECT_EQ(CanStandardFrameBits(n, CanStuffing::kNone), 47 + 8 * n);
  EXPECT_EQ(CanExtendedFrameBits(0, CanStuffing::kNone), 67);
  EXPECT_EQ(CanExtendedFrameBits(8, CanStuffing::kNone), 131);
}

TEST(BusLoadTest, WorstCaseStuffingAddsOneBitInFourOfSofToCrc) {
  // floor((34 + 8n - 1) / 4) stuff bits.
  EXPECT_EQ(CanStandardFrameBits(0, CanStuffing::kWorstCase), 47 + 8);
  EXPECT_EQ(CanStandardFrameBits(1, CanStuffing::kWorstCase), 55 + 10);
  EXPECT_EQ(CanStandardFrameBits(2, CanStuffing::kWorstCase), 63 + 12);
  EXPECT_EQ(CanStandardFrameBits(8, CanStuffing::kWorstCase), 111 + 24);
  EXPECT_EQ(CanExtendedFrameBits(8, CanStuffing::kWorstCase), 131 + 29);
}

TEST(BusLoadTest, RemoteFramesCostWhatAnEmptyDataFrameCosts) {
  CanFrame remote;
  remote.id = 0x0C2;
  remote.rtr = true;
  remote.dlc = 8;
  EXPECT_EQ(CanFrameBits(remote, CanStuffing::kNone), 47);
  CanFrame data = remote;
  data.rtr = false;
  EXPECT_EQ(CanFrameBits(data, CanStuffing::kWorstCase), 135);
  data.extended = true;
  EXPECT_EQ(CanFrameBits(data, CanStuffing::kNone), 131);
}

// The arm's velocity cycle as the public ROS driver runs it (docs/hardware.md §1):
// per module an FSTEP_ACK (8 bytes) and its reply (8 bytes), then one START_MOVE
// broadcast (1 byte) and, at most once a cycle, the watchdog refresh (1 byte).
TEST(BusLoadTest, FourModulesAt100HzFitEitherBitRateWithRoomToSpare) {
  const int modules = 4;
  const int bits_min = 2 * modules * CanStandardFrameBits(8, CanStuffing::kNone) +
                       2 * CanStandardFrameBits(1, CanStuffing::kNone);
  const int bits_max = 2 * modules * CanStandardFrameBits(8, CanStuffing::kWorstCase) +
                       2 * CanStandardFrameBits(1, CanStuffing::kWorstCase);
  EXPECT_EQ(bits_min, 998);
  EXPECT_EQ(bits_max, 1210);
  EXPECT_NEAR(CanBitsTime_s(bits_max, 1000000), 1.21e-3, 1e-12);
  EXPECT_NEAR(CanBusLoad(bits_max, 100.0, 1000000), 0.121, 1e-12);
  EXPECT_NEAR(CanBusLoad(bits_max, 100.0, 500000), 0.242, 1e-12);
  // One 8-byte frame at 1 Mbit/s: 0.111 to 0.135 ms (docs: "about 0.12 ms").
  EXPECT_NEAR(CanBitsTime_s(CanStandardFrameBits(8, CanStuffing::kNone), 1000000), 111e-6, 1e-12);
  EXPECT_NEAR(CanBitsTime_s(CanStandardFrameBits(8, CanStuffing::kWorstCase), 1000000), 135e-6,
              1e-12);
}

}  // namespace
}  // namespace vsgrasp
