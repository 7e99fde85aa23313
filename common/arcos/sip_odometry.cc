#include "common/arcos/sip_odometry.h"

#include <cmath>

#include "common/arcos/sip.h"
#include "common/base/assert.h"

namespace vsgrasp::arcos {

namespace {

double WrapPi(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace

int UnwrapPositionDelta(std::uint16_t from, std::uint16_t to) {
  int d = (static_cast<int>(to & 0x7FFF) - static_cast<int>(from & 0x7FFF)) % kPositionModulus;
  if (d >= kPositionModulus / 2) d -= kPositionModulus;
  if (d < -kPositionModulus / 2) d += kPositionModulus;
  return d;
}

SipOdometry::SipOdometry(double mm_per_count, double rad_per_angle_unit)
    : mm_per_count_(mm_per_count), rad_per_angle_unit_(rad_per_angle_unit) {
  VSGRASP_DEMAND(mm_per_count > 0 && rad_per_angle_unit > 0);
}

const OdometryPose& SipOdometry::Update(std::uint16_t x_count, std::uint16_t y_count,
                                        std::int16_t heading) {
  const double heading_rad = heading * rad_per_angle_unit_;
  if (!started_) {
    started_ = true;
    last_x_ = x_count & 0x7FFF;
    last_y_ = y_count & 0x7FFF;
    x_total_ = y_total_ = 0;
    heading0_rad_ = heading_rad;
  }
  x_total_ += UnwrapPositionDelta(last_x_, x_count);
  y_total_ += UnwrapPositionDelta(last_y_, y_count);
  last_x_ = x_count & 0x7FFF;
  last_y_ = y_count & 0x7FFF;
  // The robot's axes turned by the first heading: rotate by its inverse.
  const double xr_m = x_total_ * mm_per_count_ * 1e-3, yr_m = y_total_ * mm_per_count_ * 1e-3;
  const double c = std::cos(heading0_rad_), s = std::sin(heading0_rad_);
  pose_.x_m = c * xr_m + s * yr_m;
  pose_.y_m = -s * xr_m + c * yr_m;
  pose_.yaw_rad = WrapPi(heading_rad - heading0_rad_);
  return pose_;
}

}  // namespace vsgrasp::arcos
