#include "controller/base_motion.h"

#include <algorithm>
#include <cmath>

#include "common/math/rotation.h"

namespace vsgrasp {

namespace {

double Clamp(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

BaseGoal::Leg NextLeg(BaseGoal::Leg leg) {
  switch (leg) {
    case BaseGoal::Leg::kTurnToPath:
      return BaseGoal::Leg::kDrive;
    case BaseGoal::Leg::kDrive:
      return BaseGoal::Leg::kTurnToFinal;
    default:
      return BaseGoal::Leg::kReached;
  }
}

}  // namespace

BaseMove FewestTurns(const BaseMove& move) {
  BaseMove a{WrapAngle(move.theta1_rad), move.d2_cm, WrapAngle(move.theta3_rad)};
  // u(h -+ pi) = -u(h): -d2 along the flipped heading is +d2 along theta1's.
  const double flip = a.theta1_rad > 0.0 ? -M_PI : M_PI;
  const BaseMove b{WrapAngle(a.theta1_rad + flip), -a.d2_cm, WrapAngle(a.theta3_rad - flip)};
  const double turn_a = std::abs(a.theta1_rad) + std::abs(a.theta3_rad);
  const double turn_b = std::abs(b.theta1_rad) + std::abs(b.theta3_rad);
  return turn_b < turn_a - 1e-9 ? b : a;
}

BaseRoute RouteWithFewestTurns(const BaseMove& move, double back_cm, double min_saving_rad) {
  BaseRoute direct;
  direct.first = FewestTurns(move);
  if (!(back_cm > 0.0)) return direct;
  // In the start frame (base at the origin, heading 0): the end pose G and its
  // heading, and the point W back_cm behind G on that heading.
  const double end_heading = WrapAngle(move.theta1_rad + move.theta3_rad);
  const Eigen::Vector2d g =
      move.d2_cm * Eigen::Vector2d(std::cos(move.theta1_rad), std::sin(move.theta1_rad));
  const Eigen::Vector2d w =
      g - back_cm * Eigen::Vector2d(std::cos(end_heading), std::sin(end_heading));
  BaseRoute via;
  via.then_drive_cm = back_cm;
  const double dist = w.norm();
  double heading1 = 0.0;
  if (dist > 1e-6) {
    const double toward = std::atan2(w.y(), w.x());
    const double away = WrapAngle(toward + M_PI);
    const bool reverse = std::abs(away) < std::abs(toward);
    heading1 = reverse ? away : toward;
    via.first.d2_cm = reverse ? -dist : dist;
  }
  via.first.theta1_rad = heading1;
  via.first.theta3_rad = WrapAngle(end_heading - heading1);
  const double turn_direct = std::abs(direct.first.theta1_rad) + std::abs(direct.first.theta3_rad);
  const double turn_via = std::abs(via.first.theta1_rad) + std::abs(via.first.theta3_rad);
  return turn_via + min_saving_rad <= turn_direct ? via : direct;
}

void BaseGoal::Set(const PlanarPose& from, double theta1_rad, double d2_cm, double theta3_rad) {
  path_heading_rad_ = WrapAngle(from.yaw_rad + theta1_rad);
  x_cm_ = from.x_cm + d2_cm * std::cos(path_heading_rad_);
  y_cm_ = from.y_cm + d2_cm * std::sin(path_heading_rad_);
  final_heading_rad_ = WrapAngle(path_heading_rad_ + theta3_rad);
  leg_ = Leg::kTurnToPath;
  coarse_ = false;
  has_next_ = false;
}

void BaseGoal::SetFromIk(const PlanarPose& from, const BaseMove& ik, bool may_reverse,
                         double back_cm, double min_saving_rad) {
  if (!may_reverse) {
    Set(from, ik.theta1_rad, ik.d2_cm, ik.theta3_rad);
    return;
  }
  const BaseRoute r = RouteWithFewestTurns(ik, back_cm, min_saving_rad);
  // The end pose, from the move as the IK gave it: the second leg drives to
  // it on odometry, whatever the first leg's stop left.
  const double end_heading = WrapAngle(from.yaw_rad + ik.theta1_rad + ik.theta3_rad);
  const double h1 = from.yaw_rad + ik.theta1_rad;
  const Eigen::Vector2d end_xy_cm(from.x_cm + ik.d2_cm * std::cos(h1),
                                  from.y_cm + ik.d2_cm * std::sin(h1));
  Set(from, r.first.theta1_rad, r.first.d2_cm, r.first.theta3_rad);
  if (r.then_drive_cm > 0.0) {
    has_next_ = true;
    next_xy_cm_ = end_xy_cm;
    next_heading_rad_ = end_heading;
  }
}

void BaseGoal::SetTo(const PlanarPose& from, const Eigen::Vector2d& xy_cm, double final_heading_rad,
                     bool coarse) {
  const Eigen::Vector2d d = xy_cm - Eigen::Vector2d(from.x_cm, from.y_cm);
  const double dist = d.norm();
  double heading1 = from.yaw_rad;
  bool reverse = false;
  if (dist > 1.0) {
    const double toward = std::atan2(d.y(), d.x());
    const double away = WrapAngle(toward + M_PI);
    reverse = std::abs(WrapAngle(away - from.yaw_rad)) < 0.5 * M_PI;
    heading1 = reverse ? away : toward;
  }
  const double heading3 = std::isfinite(final_heading_rad) ? final_heading_rad : heading1;
  Set(from, WrapAngle(heading1 - from.yaw_rad), dist > 1.0 ? (reverse ? -dist : dist) : 0.0,
      WrapAngle(heading3 - heading1));
  coarse_ = coarse;
}

bool BaseGoal::Track(const PlanarPose& pose, bool base_at_rest, const BaseMotionConfig& c,
                     double* v_cm_s, double* w_rad_s) {
  const double yaw_tolerance = coarse_ ? 0.05 : c.yaw_tolerance_rad;
  const double position_tolerance = coarse_ ? 3.0 : c.position_tolerance_cm;
  // At most one leg ends per cycle and kind: turn, drive, turn.
  for (int guard = 0; guard < 3 && leg_ != Leg::kReached; ++guard) {
    if (leg_ == Leg::kTurnToPath || leg_ == Leg::kTurnToFinal) {
      const double target = leg_ == Leg::kTurnToPath ? path_heading_rad_ : final_heading_rad_;
      const double e = WrapAngle(target - pose.yaw_rad);
      if (std::abs(e) < yaw_tolerance && (coarse_ || base_at_rest)) {
        leg_ = NextLeg(leg_);
        continue;
      }
      *v_cm_s = 0.0;
      *w_rad_s = Clamp(c.turn_gain_per_s * e, -c.max_w_rad_s, c.max_w_rad_s);
      return false;
    }
    // Drive along the line through the goal with the path heading.
    const double hx = std::cos(path_heading_rad_), hy = std::sin(path_heading_rad_);
    const double dx = x_cm_ - pose.x_cm, dy = y_cm_ - pose.y_cm;
    const double along = hx * dx + hy * dy;
    const double cross = -hy * dx + hx * dy;  // > 0: goal line to the left
    if (std::abs(along) < position_tolerance && (coarse_ || base_at_rest)) {
      leg_ = NextLeg(leg_);
      continue;
    }
    const double v = Clamp(c.drive_gain_per_s * along, -c.max_v_cm_s, c.max_v_cm_s);
    const double dir = v >= 0.0 ? 1.0 : -1.0;
    const double w = c.heading_gain_per_s * WrapAngle(path_heading_rad_ - pose.yaw_rad) +
                     dir * c.cross_gain_rad_s_per_cm * cross;
    *v_cm_s = v;
    *w_rad_s = Clamp(w, -c.max_w_rad_s, c.max_w_rad_s);
    return false;
  }
  *v_cm_s = 0.0;
  *w_rad_s = 0.0;
  if (leg_ == Leg::kReached && has_next_) {
    // The route's second leg: straight on into the end pose.
    const Eigen::Vector2d xy = next_xy_cm_;
    const double heading = next_heading_rad_;
    SetTo(pose, xy, heading, false);
    return false;
  }
  return leg_ == Leg::kReached;
}

}  // namespace vsgrasp
