#pragma once

// Golden frames for the M5 tests are written as candump -L text ("0E3#0B040000803F"),
// so a test reads like a bus log and its bytes can be checked against
// docs/hardware.md §1 by eye.

#include <gtest/gtest.h>

#include <string>

#include "common/can/candump.h"

namespace vsgrasp {

inline CanFrame FrameFromCandump(const std::string& text) {
  const CandumpParse r = ParseCandumpFrame(text);
  EXPECT_TRUE(r.ok) << r.error;
  return r.frame;
}

inline std::string Candump(const CanFrame& frame) { return FormatCandumpFrame(frame); }

}  // namespace vsgrasp
