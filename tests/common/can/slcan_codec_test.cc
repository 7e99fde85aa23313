#include "common/can/slcan_codec.h"

#include <gtest/gtest.h>

#include <string>

#include "common/can/candump.h"

namespace vsgrasp {
namespace {

CanFrame Frame(const char* candump) {
  const CandumpParse r = ParseCandumpFrame(candump);
  EXPECT_TRUE(r.ok) << r.error;
  return r.frame;
}

std::string Encode(const CanFrame& f) {
  char buf[kSlcanMaxFrameChars + 1];
  return std::string(buf, EncodeSlcanFrame(f, buf, sizeof(buf)));
}

TEST(SlcanCodecTest, EncodesEachFrameType) {
  // docs/hardware.md §2's two examples.
  EXPECT_EQ(Encode(Frame("0C2#0A3C")), "t0C220A3C\r");
  EXPECT_EQ(Encode(Frame("0E2#0B040000003F")), "t0E260B040000003F\r");
  EXPECT_EQ(Encode(Frame("100#")), "t1000\r");
  EXPECT_EQ(Encode(Frame("7FF#0102030405060708")), "t7FF80102030405060708\r");
  EXPECT_EQ(Encode(Frame("1ABCDEF0#FF")), "T1ABCDEF01FF\r");
  EXPECT_EQ(Encode(Frame("0C2#R2")), "r0C22\r");
  EXPECT_EQ(Encode(Frame("00000123#R")), "R000001230\r");
  // The longest line fits the bound exactly.
  EXPECT_EQ(Encode(Frame("1FFFFFFF#0102030405060708")).size(), kSlcanMaxFrameChars + 1);
}

TEST(SlcanCodecTest, ParsesWhatItEncodes) {
  for (const char* text : {"0C2#0A3C", "0E2#0B040000003F", "100#", "7FF#0102030405060708",
                           "1ABCDEF0#FF", "0C2#R2", "00000123#R", "1FFFFFFF#0102030405060708"}) {
    const CanFrame f = Frame(text);
    std::string line = Encode(f);
    line.pop_back();  // the '\r'
    const SlcanFrameParse r = ParseSlcanFrame(line);
    ASSERT_TRUE(r.ok()) << line << ": " << SlcanLineErrorName(r.error);
    EXPECT_EQ(r.frame, f) << line;
  }
}

TEST(SlcanCodecTest, AcceptsLowercaseHexAndATimestamp) {
  SlcanFrameParse r = ParseSlcanFrame("t0c220a3c");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.frame, Frame("0C2#0A3C"));
  r = ParseSlcanFrame("t0C220A3C1F2E");  // + timestamp 1F2E
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.frame, Frame("0C2#0A3C"));
  r = ParseSlcanFrame("r0C22ABCD");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.frame.rtr);
}

TEST(SlcanCodecTest, RejectsMalformedLinesWithTheReason) {
  struct Case {
    const char* line;
    SlcanLineError error;
  };
  const Case cases[] = {
      {"", SlcanLineError::kEmpty},
      {"x0C220A3C", SlcanLineError::kNotAFrame},
      {"z", SlcanLineError::kNotAFrame},
      {"t0C", SlcanLineError::kBadLength},
      {"t0C22", SlcanLineError::kBadLength},        // dlc 2, no data
      {"t0C220A3C0", SlcanLineError::kBadLength},   // one digit too many
      {"t0C220A3C12", SlcanLineError::kBadLength},  // not a 4-digit timestamp
      {"t0G220A3C", SlcanLineError::kBadHex},
      {"t0C220A3X", SlcanLineError::kBadHex},
      {"t0C2X", SlcanLineError::kBadHex},
      {"t0C290102030405060708", SlcanLineError::kBadDlc},
      {"t0C2F", SlcanLineError::kBadDlc},
      {"t8001FF", SlcanLineError::kIdOutOfRange},
      {"T200000001FF", SlcanLineError::kIdOutOfRange},
      {"t0C220A3C0A3C0A3C0A3C0A3C0A3C0A3C", SlcanLineError::kOverlong},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(ParseSlcanFrame(c.line).error, c.error)
        << c.line << ": " << SlcanLineErrorName(ParseSlcanFrame(c.line).error);
  }
}

TEST(SlcanCodecTest, BitrateCodes) {
  EXPECT_EQ(SlcanBitrateCode(125000), '4');
  EXPECT_EQ(SlcanBitrateCode(250000), '5');
  EXPECT_EQ(SlcanBitrateCode(500000), '6');
  EXPECT_EQ(SlcanBitrateCode(1000000), '8');
  EXPECT_EQ(SlcanBitrateCode(10000), '0');
  EXPECT_EQ(SlcanBitrateCode(123456), 0);
  EXPECT_EQ(SlcanBitrateFromCode('8'), 1000000);
  EXPECT_EQ(SlcanBitrateFromCode('7'), 800000);
  EXPECT_EQ(SlcanBitrateFromCode('9'), 0);
  EXPECT_EQ(SlcanBitrateFromCode('x'), 0);
}

}  // namespace
}  // namespace vsgrasp
