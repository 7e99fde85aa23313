#pragma once

// A snapshot of the mark for docs/method.md §4.2: the target's identified points
// averaged over snapshot_frames frames of a robot at rest, with the base pose
// (odometry frame) and arm joints they were taken at. LOOK takes two (before
// and after the known arm movement), MOVE one per verification.
//
// Pixel noise drops by sqrt(frames); only ids seen in every frame are kept,
// so each point is an average over the same frames. Allocation-free.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "controller/controller_context.h"

namespace vsgrasp {

struct Snapshot {
  /// Capture time of the newest frame added.
  std::int64_t image_utime = -1;
  /// Frames added so far (0: empty; a new snapshot starts when this is 0).
  int frames = 0;
  int count = 0;
  std::array<int, kMaxMarkPoints> hits{};
  std::array<std::int32_t, kMaxMarkPoints> ids{};
  /// Normalized image coordinates, and the point's place on the print (mm;
  /// zero when the payload gives no printed size).
  std::array<Eigen::Vector2d, kMaxMarkPoints> normalized{};
  std::array<Eigen::Vector2d, kMaxMarkPoints> mark_mm{};
  Transform odom_T_base = Transform::Identity();
  Eigen::Vector3d arm_rad = Eigen::Vector3d::Zero();
};

/// Adds the target's points (FindTarget) of the newest frame to *snap when
/// the frame was captured after not_before_utime and is newer than the last
/// one added; follows the ring (TrackedMark::last_center). True once it holds
/// snapshot_frames frames, then averaged.
bool TakeSnapshot(ControllerContext& ctx, const ControllerInputs& in, std::int64_t not_before_utime,
                  Snapshot* snap);

}  // namespace vsgrasp
