#pragma once

// Bits of the driver messages the controller reads, copied from the LCM
// protocol so that the controller library needs no generated header;
// tests/controller/lcm_convert_test.cc checks that they agree.

#include <array>
#include <cstdint>

namespace vsgrasp {

/// M5 module state bits (arm_module_status_t.STATE_*; the gripper's too).
inline constexpr std::int32_t kModuleStateError = 0x1;
inline constexpr std::int32_t kModuleStateHome = 0x2;
inline constexpr std::int32_t kModuleStateHalt = 0x4;
inline constexpr std::int32_t kModuleStateMotion = 0x800;

/// The M5 ids of theta4, theta5, theta6.
inline constexpr std::array<int, 3> kArmModuleIds = {2, 3, 4};

/// mark_detection_t.FLAG_BORDER_CUT: the ring is cut by the image border.
inline constexpr std::int32_t kMarkFlagBorderCut = 0x1;

}  // namespace vsgrasp
