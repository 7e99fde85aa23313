#include "common/m5/state_word.h"

#include <gtest/gtest.h>

#include "vsgrasp_lcm/arm_module_status_t.hpp"

namespace vsgrasp {
namespace m5 {
namespace {

TEST(M5StateWordTest, NamesTheSetBitsLowestFirst) {
  EXPECT_EQ(StateWordNames(state::kError | state::kHalt), "ERROR|HALT");
  EXPECT_EQ(StateWordNames(0), "");
  EXPECT_EQ(StateWordNames(state::kHome | state::kRampEnd | state::kBrakeActive),
            "HOME|BRAKEACTIVE|RAMP_END");
  EXPECT_EQ(StateWordNames(state::kBeyondSoft | state::kError), "ERROR|BEYOND_SOFT");
  EXPECT_EQ(StateWordNames(state::kLogicVolt), "LOGIC_VOLT");
  // Bits with no name are shown, not dropped.
  EXPECT_EQ(StateWordNames(0x80000000u | state::kMotion), "MOTION|0x80000000");
}

TEST(M5StateWordTest, EveryNamedBitHasItsOwnName) {
  const uint32_t all = 0x0FFFFFFF;  // ERROR .. LOGIC_VOLT
  std::string names = StateWordNames(all);
  int count = 1;
  for (char c : names) count += c == '|';
  EXPECT_EQ(count, 28) << names;
  EXPECT_EQ(names.find("0x"), std::string::npos) << names;
  EXPECT_STREQ(StateBitName(state::kTowError), "TOW_ERROR");
  EXPECT_STREQ(StateBitName(state::kPowIntegralErr), "POW_INTEGRALERR");
  EXPECT_EQ(StateBitName(0x3), nullptr);  // not a single bit
  EXPECT_EQ(StateBitName(0x10000000), nullptr);
}

// The LCM protocol copies the state word bit for bit (docs/hardware.md §1).
TEST(M5StateWordTest, AgreesWithTheLcmStatusConstants) {
  using S = vsgrasp_lcm::arm_module_status_t;
  EXPECT_EQ(state::kError, static_cast<uint32_t>(S::STATE_ERROR));
  EXPECT_EQ(state::kHome, static_cast<uint32_t>(S::STATE_HOME));
  EXPECT_EQ(state::kHalt, static_cast<uint32_t>(S::STATE_HALT));
  EXPECT_EQ(state::kPowerFault, static_cast<uint32_t>(S::STATE_POWERFAULT));
  EXPECT_EQ(state::kTowError, static_cast<uint32_t>(S::STATE_TOW_ERROR));
  EXPECT_EQ(state::kCommError, static_cast<uint32_t>(S::STATE_COMM_ERROR));
  EXPECT_EQ(state::kBrakeActive, static_cast<uint32_t>(S::STATE_BRAKEACTIVE));
  EXPECT_EQ(state::kCurLimit, static_cast<uint32_t>(S::STATE_CURLIMIT));
  EXPECT_EQ(state::kMotion, static_cast<uint32_t>(S::STATE_MOTION));
  EXPECT_EQ(state::kRampAcc, static_cast<uint32_t>(S::STATE_RAMP_ACC));
  EXPECT_EQ(state::kRampSteady, static_cast<uint32_t>(S::STATE_RAMP_STEADY));
  EXPECT_EQ(state::kRampDec, static_cast<uint32_t>(S::STATE_RAMP_DEC));
  EXPECT_EQ(state::kRampEnd, static_cast<uint32_t>(S::STATE_RAMP_END));
  EXPECT_EQ(state::kBeyondHard, static_cast<uint32_t>(S::STATE_BEYOND_HARD));
  EXPECT_EQ(state::kBeyondSoft, static_cast<uint32_t>(S::STATE_BEYOND_SOFT));
}

TEST(M5StateWordTest, ShortStateNamesAndItsStateWordBits) {
  EXPECT_EQ(ShortStateNames(0x11), "ERROR|MOTION");
  EXPECT_EQ(ShortStateNames(0xFF), "ERROR|SWR|SW1|SW2|MOTION|RAMP_END|INPROGRESS|FULLBUFFER");
  EXPECT_EQ(ShortStateNames(0), "");
  EXPECT_EQ(ShortStateToStateWord(short_state::kError | short_state::kRampEnd),
            state::kError | state::kRampEnd);
  EXPECT_EQ(ShortStateToStateWord(0xFF), state::kError | state::kSwr | state::kSw1 | state::kSw2 |
                                             state::kMotion | state::kRampEnd | state::kInProgress |
                                             state::kFullBuffer);
  EXPECT_EQ(StateWordNames(ShortStateToStateWord(0xFF)),
            "ERROR|SWR|SW1|SW2|MOTION|RAMP_END|INPROGRESS|FULLBUFFER");
}

}  // namespace
}  // namespace m5
}  // namespace vsgrasp
