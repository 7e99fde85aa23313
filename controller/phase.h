#pragma once

// The phases of the switching servo (docs/method.md §4). The numeric values are
// the protocol's servo_status_t.PHASE_* constants, so the shell copies them
// through; tests/controller/lcm_convert_test.cc checks that they agree.

#include <cstdint>

namespace vsgrasp {

enum class Phase : std::int8_t {
  kIdle = 0,      ///< no task: zero commands
  kSearch = 1,    ///< prepare (home, enable), then turn in place until the mark is seen
  kApproach = 2,  ///< docs/method.md §4.1 eye-fixed approach, until m00 >= alpha m00*
  kLook = 3,      ///< the known arm movement q_c -> q_c' and the two snapshots
  kMove = 4,      ///< base turns theta1, drives d2, turns theta3; arm ramps to theta4..6
  kGrasp = 5,     ///< open to the payload's size, insert from the pre-grasp, close
  kLift = 6,      ///< raise the object and hold it
  kDeliver = 7,   ///< drive to the delivery pose, lower, release
  kDone = 8,      ///< the task succeeded (as far as the controller can tell)
  kFailed = 9,    ///< the task ended with a reason (servo status failure_reason)
};

inline constexpr int kNumPhases = 10;

/// "IDLE", "SEARCH", ... exactly as servo_status_t.phase_name documents.
inline const char* PhaseName(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return "IDLE";
    case Phase::kSearch:
      return "SEARCH";
    case Phase::kApproach:
      return "APPROACH";
    case Phase::kLook:
      return "LOOK";
    case Phase::kMove:
      return "MOVE";
    case Phase::kGrasp:
      return "GRASP";
    case Phase::kLift:
      return "LIFT";
    case Phase::kDeliver:
      return "DELIVER";
    case Phase::kDone:
      return "DONE";
    case Phase::kFailed:
      return "FAILED";
  }
  return "UNKNOWN";
}

}  // namespace vsgrasp
