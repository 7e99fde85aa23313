#pragma once

// Odometry from successive SIPs: the robot's x and y counts are 15-bit and wrap
// (a Pioneer's at 32.768 m with 1 mm counts), so the pose is integrated from
// the unwrapped deltas between SIPs, and expressed in the odometry frame fixed
// at the first SIP (lcmtypes/README.md: "fixed where the base driver started").
//
// Unwrapping takes the shorter way round the 2^15 circle: a delta of d counts
// in [-16384, 16383]. It is right as long as the base moves less than half the
// circle between two SIPs (16 m at 1 mm counts; 1.2 m/s for 0.1 s is 120).
//
// The heading is absolute in the robot (THPOS, angle units); the yaw here is
// relative to the first SIP's and wrapped to (-pi, pi], as the simulator's base.
//
// A small pure class: no I/O, no allocation; it owns only its numbers.

#include <cstdint>

namespace vsgrasp::arcos {

/// The shorter signed difference `to - from` of two 15-bit wrapping counts.
int UnwrapPositionDelta(std::uint16_t from, std::uint16_t to);

/// The odometry pose: m and rad, in the frame of the first SIP.
struct OdometryPose {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

class SipOdometry {
 public:
  /// `mm_per_count`: the distance factor; `rad_per_angle_unit`: THPOS's unit.
  SipOdometry(double mm_per_count, double rad_per_angle_unit);

  /// Takes one SIP's raw position and heading; returns the pose after it.
  const OdometryPose& Update(std::uint16_t x_count, std::uint16_t y_count, std::int16_t heading);

  /// Forgets the origin: the next SIP becomes (0, 0, 0).
  void Reset() { started_ = false; }
  bool started() const { return started_; }
  const OdometryPose& pose() const { return pose_; }
  /// The unwrapped position in counts since the first SIP, in the robot's own
  /// axes (before the rotation into the odometry frame).
  std::int64_t x_counts() const { return x_total_; }
  std::int64_t y_counts() const { return y_total_; }

 private:
  double mm_per_count_;
  double rad_per_angle_unit_;
  bool started_ = false;
  std::uint16_t last_x_ = 0, last_y_ = 0;
  std::int64_t x_total_ = 0, y_total_ = 0;
  double heading0_rad_ = 0;
  OdometryPose pose_;
};

}  // namespace vsgrasp::arcos
