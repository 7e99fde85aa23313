#include "common/can/candump.h"

#include <gtest/gtest.h>

#include <string>

namespace vsgrasp {
namespace {

CanFrame Data(uint32_t id, std::initializer_list<uint8_t> bytes, bool extended = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  for (uint8_t b : bytes) f.data[f.dlc++] = b;
  return f;
}

TEST(CandumpTest, FormatsStandardExtendedEmptyAndRemoteFrames) {
  EXPECT_EQ(FormatCandumpFrame(Data(0x0E3, {0x0B, 0x04, 0x00, 0x00, 0x80, 0x3F})),
            "0E3#0B040000803F");
  EXPECT_EQ(FormatCandumpFrame(Data(0x100, {})), "100#");
  EXPECT_EQ(FormatCandumpFrame(Data(0x1ABCDEF0, {0xFF}, true)), "1ABCDEF0#FF");
  EXPECT_EQ(FormatCandumpFrame(Data(0x00000005, {}, true)), "00000005#");
  CanFrame remote = Data(0x0C2, {});
  remote.rtr = true;
  EXPECT_EQ(FormatCandumpFrame(remote), "0C2#R");
  remote.dlc = 2;
  EXPECT_EQ(FormatCandumpFrame(remote), "0C2#R2");
}

TEST(CandumpTest, FormatsAWholeLogLine) {
  EXPECT_EQ(FormatCandumpLine(0.0, "can0", Data(0x0E3, {0x0B, 0x04, 0x00, 0x00, 0x40, 0x40})),
            "(0.000000) can0 0E3#0B0400004040");
  EXPECT_EQ(FormatCandumpLine(12.5, "vcan1", Data(0x100, {0x0F})), "(12.500000) vcan1 100#0F");
}

TEST(CandumpTest, ParsesWhatItFormats) {
  const CanFrame frames[] = {Data(0x0E3, {0x0B, 0x04, 0x00, 0x00, 0x80, 0x3F}),
                             Data(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8}), Data(0x000, {}),
                             Data(0x1FFFFFFF, {0xAA}, true)};
  for (const CanFrame& f : frames) {
    const CandumpParse r = ParseCandumpFrame(FormatCandumpFrame(f));
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.frame, f) << FormatCandumpFrame(f);
  }
  const CandumpParse remote = ParseCandumpFrame("0C2#R2");
  ASSERT_TRUE(remote.ok) << remote.error;
  EXPECT_TRUE(remote.frame.rtr);
  EXPECT_EQ(remote.frame.dlc, 2);
  EXPECT_EQ(remote.frame.id, 0x0C2u);
}

TEST(CandumpTest, ParsesLowercaseAndDotSeparatedData) {
  const CandumpParse r = ParseCandumpFrame("0e3#0b.04.00.00.80.3f");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.frame, Data(0x0E3, {0x0B, 0x04, 0x00, 0x00, 0x80, 0x3F}));
}

TEST(CandumpTest, ParsesALogLineWithTimeAndInterface) {
  const CandumpParse r = ParseCandumpLine("(1703210000.123456) can0 0A3#0B0E000080BF1001\n");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_DOUBLE_EQ(r.time_s, 1703210000.123456);
  EXPECT_EQ(r.interface, "can0");
  EXPECT_EQ(r.frame.id, 0x0A3u);
  EXPECT_EQ(r.frame.dlc, 8);
}

TEST(CandumpTest, RejectsMalformedFramesWithAMessageQuotingTheInput) {
  const char* bad[] = {
      "0E3",                     // no '#'
      "E3#00",                   // 2-digit id
      "0E33#00",                 // 4-digit id
      "800#00",                  // standard id above 7FF
      "20000000#00",             // extended id above 1FFFFFFF
      "0G3#00",                  // id not hex
      "0E3#0",                   // odd digits
      "0E3#0X",                  // data not hex
      "0E3#000102030405060708",  // 9 bytes
      "0E3#R9",                  // remote dlc above 8
      "0E3#RR",
  };
  for (const char* text : bad) {
    const CandumpParse r = ParseCandumpFrame(text);
    EXPECT_FALSE(r.ok) << text;
    EXPECT_NE(r.error.find(text), std::string::npos) << r.error;
  }
  EXPECT_FALSE(ParseCandumpLine("0E3#00").ok);
  EXPECT_FALSE(ParseCandumpLine("(abc) can0 0E3#00").ok);
  EXPECT_FALSE(ParseCandumpLine("(1.0) 0E3#00").ok);
  EXPECT_FALSE(ParseCandumpLine("(1.0)can0 0E3#00").ok);
  EXPECT_FALSE(ParseCandumpLine("(1.0 can0 0E3#00").ok);
}

}  // namespace
}  // namespace vsgrasp
