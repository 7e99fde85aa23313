#include "common/m5/state_word.h"

#include <cstdio>

namespace vsgrasp {
namespace m5 {
namespace {

// Index i names bit 1 << i.
constexpr const char* kStateBitNames[] = {
    "ERROR",        "HOME",         "HALT",         "POWERFAULT",
    "TOW_ERROR",    "COMM_ERROR",   "SWR",          "SW1",
    "SW2",          "BRAKEACTIVE",  "CURLIMIT",     "MOTION",
    "RAMP_ACC",     "RAMP_STEADY",  "RAMP_DEC",     "RAMP_END",
    "INPROGRESS",   "FULLBUFFER",   "POW_VOLT_ERR", "POW_FET_TEMP",
    "POW_WDG_TEMP", "POW_SHORTCUR", "POW_HALLERR",  "POW_INTEGRALERR",
    "CPU_OVERLOAD", "BEYOND_HARD",  "BEYOND_SOFT",  "LOGIC_VOLT",
};
constexpr int kNamedStateBits = sizeof(kStateBitNames) / sizeof(kStateBitNames[0]);

// Short-state bit i and the state-word bit it stands for.
constexpr const char* kShortNames[8] = {"ERROR",  "SWR",      "SW1",        "SW2",
                                        "MOTION", "RAMP_END", "INPROGRESS", "FULLBUFFER"};
constexpr uint32_t kShortToWord[8] = {state::kError,      state::kSwr,       state::kSw1,
                                      state::kSw2,        state::kMotion,    state::kRampEnd,
                                      state::kInProgress, state::kFullBuffer};

void Append(std::string* out, const char* name) {
  if (!out->empty()) *out += '|';
  *out += name;
}

}  // namespace

const char* StateBitName(uint32_t bit) {
  for (int i = 0; i < kNamedStateBits; ++i) {
    if (bit == (uint32_t{1} << i)) return kStateBitNames[i];
  }
  return nullptr;
}

std::string StateWordNames(uint32_t state_word) {
  std::string out;
  for (int i = 0; i < 32; ++i) {
    const uint32_t bit = uint32_t{1} << i;
    if (!(state_word & bit)) continue;
    const char* name = StateBitName(bit);
    if (name != nullptr) {
      Append(&out, name);
    } else {
      char hex[16];
      std::snprintf(hex, sizeof(hex), "0x%08X", static_cast<unsigned>(bit));
      Append(&out, hex);
    }
  }
  return out;
}

std::string ShortStateNames(uint8_t short_state) {
  std::string out;
  for (int i = 0; i < 8; ++i) {
    if (short_state & (1u << i)) Append(&out, kShortNames[i]);
  }
  return out;
}

uint32_t ShortStateToStateWord(uint8_t short_state) {
  uint32_t word = 0;
  for (int i = 0; i < 8; ++i) {
    if (short_state & (1u << i)) word |= kShortToWord[i];
  }
  return word;
}

}  // namespace m5
}  // namespace vsgrasp
