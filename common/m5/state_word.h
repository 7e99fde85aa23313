#pragma once

// The M5 state word (parameter ACT_STATE 0x27, 32 bits) and the short state (one
// byte in the acknowledged motion replies and in ACT_FPOSSTATEDIO), with their names
// for logs (docs/hardware.md §1, "State word"; the bit values are those of the public
// M5 library, and lcmtypes/arm_module_status_t.lcm's STATE_* copy them bit for bit).

#include <cstdint>
#include <string>

namespace vsgrasp {
namespace m5 {

namespace state {
inline constexpr uint32_t kError = 0x00000001;  // halted until RESET
inline constexpr uint32_t kHome = 0x00000002;   // homed since power-up
inline constexpr uint32_t kHalt = 0x00000004;
inline constexpr uint32_t kPowerFault = 0x00000008;
inline constexpr uint32_t kTowError = 0x00000010;  // tracking (following) error
inline constexpr uint32_t kCommError = 0x00000020;
inline constexpr uint32_t kSwr = 0x00000040;  // reference switch
inline constexpr uint32_t kSw1 = 0x00000080;  // limit switch 1
inline constexpr uint32_t kSw2 = 0x00000100;  // limit switch 2
inline constexpr uint32_t kBrakeActive = 0x00000200;
inline constexpr uint32_t kCurLimit = 0x00000400;
inline constexpr uint32_t kMotion = 0x00000800;
inline constexpr uint32_t kRampAcc = 0x00001000;
inline constexpr uint32_t kRampSteady = 0x00002000;
inline constexpr uint32_t kRampDec = 0x00004000;
inline constexpr uint32_t kRampEnd = 0x00008000;     // the last ramp ended
inline constexpr uint32_t kInProgress = 0x00010000;  // motion command buffer
inline constexpr uint32_t kFullBuffer = 0x00020000;
inline constexpr uint32_t kPowVoltErr = 0x00040000;
inline constexpr uint32_t kPowFetTemp = 0x00080000;
inline constexpr uint32_t kPowWdgTemp = 0x00100000;
inline constexpr uint32_t kPowShortCur = 0x00200000;
inline constexpr uint32_t kPowHallErr = 0x00400000;
inline constexpr uint32_t kPowIntegralErr = 0x00800000;
inline constexpr uint32_t kCpuOverload = 0x01000000;
inline constexpr uint32_t kBeyondHard = 0x02000000;  // beyond a hard limit
inline constexpr uint32_t kBeyondSoft = 0x04000000;  // beyond a soft limit
inline constexpr uint32_t kLogicVolt = 0x08000000;
}  // namespace state

namespace short_state {
inline constexpr uint8_t kError = 0x01;
inline constexpr uint8_t kSwr = 0x02;
inline constexpr uint8_t kSw1 = 0x04;
inline constexpr uint8_t kSw2 = 0x08;
inline constexpr uint8_t kMotion = 0x10;
inline constexpr uint8_t kRampEnd = 0x20;
inline constexpr uint8_t kInProgress = 0x40;
inline constexpr uint8_t kFullBuffer = 0x80;
}  // namespace short_state

/// The name of one state-word bit ("ERROR", "BEYOND_SOFT"); nullptr for a bit with
/// no name (0x10000000 and up) or for a value that is not a single bit.
const char* StateBitName(uint32_t bit);

/// The set bits' names joined by '|', lowest bit first: 0x5 -> "ERROR|HALT"; a bit
/// with no name as hex ("0x10000000"); 0 -> "" (no bit set). For logs: allocates.
std::string StateWordNames(uint32_t state_word);

/// The same for a short state byte: 0x11 -> "ERROR|MOTION".
std::string ShortStateNames(uint8_t short_state);

/// The short state's bits as state-word bits (ERROR, SWR, SW1, SW2, MOTION, RAMP_END,
/// INPROGRESS, FULLBUFFER), so a driver publishes one word whichever reply it read.
uint32_t ShortStateToStateWord(uint8_t short_state);

}  // namespace m5
}  // namespace vsgrasp
