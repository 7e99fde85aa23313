#include "common/can/slcan_adapter.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/can/candump.h"

namespace vsgrasp {
namespace {

// Feeds the host's bytes; returns what the adapter answered, and the frames it put
// on the bus in *frames.
std::string Feed(SlcanAdapter* adapter, const std::string& bytes,
                 std::vector<std::string>* frames = nullptr) {
  std::string replies;
  for (char c : bytes) {
    SlcanAdapterStep step;
    if (!adapter->Push(static_cast<uint8_t>(c), &step)) continue;
    replies.append(step.reply, step.reply_length);
    if (step.command == SlcanHostCommand::kTransmit && step.accepted && frames != nullptr) {
      frames->push_back(FormatCandumpFrame(step.frame));
    }
  }
  return replies;
}

TEST(SlcanAdapterTest, RunsTheOpenSequenceAndTransmitsFrames) {
  SlcanAdapter adapter;
  EXPECT_EQ(Feed(&adapter, "C\r"), "\r");
  EXPECT_EQ(Feed(&adapter, "S6\r"), "\r");
  EXPECT_EQ(adapter.bitrate_bps(), 500000);
  EXPECT_FALSE(adapter.is_open());
  EXPECT_EQ(Feed(&adapter, "O\r"), "\r");
  EXPECT_TRUE(adapter.is_open());
  std::vector<std::string> frames;
  EXPECT_EQ(Feed(&adapter, "t0E260B040000003F\rT1ABCDEF01FF\rr0C22\r", &frames), "z\rZ\rz\r");
  EXPECT_EQ(frames, (std::vector<std::string>{"0E2#0B040000003F", "1ABCDEF0#FF", "0C2#R2"}));
  EXPECT_EQ(Feed(&adapter, "C\r"), "\r");
  EXPECT_FALSE(adapter.is_open());
}

TEST(SlcanAdapterTest, RefusesWithBelWhatTheStateDoesNotAllow) {
  SlcanAdapter adapter;
  EXPECT_EQ(Feed(&adapter, "O\r"), "\x07");          // no bit rate yet
  EXPECT_EQ(Feed(&adapter, "t0C220A3C\r"), "\x07");  // closed
  EXPECT_EQ(Feed(&adapter, "S9\r"), "\x07");         // no such code
  EXPECT_EQ(Feed(&adapter, "S\r"), "\x07");
  EXPECT_EQ(Feed(&adapter, "S8\rO\r"), "\r\r");
  EXPECT_EQ(Feed(&adapter, "S6\r"), "\x07");  // while open
  EXPECT_EQ(adapter.bitrate_bps(), 1000000);
  EXPECT_EQ(Feed(&adapter, "O\r"), "\x07");  // already open
  std::vector<std::string> frames;
  EXPECT_EQ(Feed(&adapter, "t0C2\rQ\r" + std::string(100, '1') + "\r", &frames), "\x07\x07\x07");
  EXPECT_TRUE(frames.empty());
  // A bare '\r' (a host flushing) is answered and harmless; '\n' is ignored.
  EXPECT_EQ(Feed(&adapter, "\r\n"), "\r");
  EXPECT_TRUE(adapter.is_open());
}

TEST(SlcanAdapterTest, EncodesReceivedFramesAsTheHostReadsThem) {
  CanFrame f = ParseCandumpFrame("0A3#0B0E000080BF1001").frame;
  char line[kSlcanMaxFrameChars + 1];
  EXPECT_EQ(std::string(line, SlcanAdapter::EncodeReceived(f, line, sizeof(line))),
            "t0A380B0E000080BF1001\r");
}

}  // namespace
}  // namespace vsgrasp
