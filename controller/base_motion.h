#pragma once

// The base's share of the generalized manipulator (docs/method.md §2's joints theta1,
// d2, theta3) driven on odometry: route planning (which turn / drive / turn
// reaches an end pose with the least turning) and the goal tracker that MOVE,
// GRASP, DELIVER and SEARCH's back-offs and returns drive with.
//
// Frame: the (corrected) odometry frame of OdometryCorrector
// (odometry_calibration.h); positions in cm, angles in rad, headings wrapped
// to (-pi, pi]. Pure and allocation-free; nothing here throws.

#include <Eigen/Core>
#include <cstdint>

#include "controller/odometry_calibration.h"

namespace vsgrasp {

/// A base motion of the generalized manipulator (docs/method.md §2's theta1, d2,
/// theta3): turn theta1 in place, drive d2 cm (negative: in reverse), turn
/// theta3.
struct BaseMove {
  double theta1_rad = 0.0;
  double d2_cm = 0.0;
  double theta3_rad = 0.0;
};

/// Of `move` and (theta1 -+ pi, -d2, theta3 +- pi), which end at the same
/// pose, the one that turns less in all (|theta1| + |theta3|, wrapped): a
/// goal behind the base is reached by reversing instead of two turns of ~pi.
/// The IK's d2 is never negative, so MOVE asks this of every answer.
BaseMove FewestTurns(const BaseMove& move);

/// MOVE's route to the end pose of `move` (from the base's pose): `first`,
/// then, when then_drive_cm > 0, a straight drive of that length along the
/// final heading. Either `move` as FewestTurns drives it (then_drive_cm 0),
/// or, when that turns at least min_saving_rad less in all, a first leg to the
/// point back_cm behind the end pose on its final heading (in reverse when
/// that point lies behind) and a straight drive into the end pose. A goal a
/// few cm to the side costs ~pi of turning the direct way (a quarter turn,
/// a few cm, a quarter turn back) and 2 atan(offset / back_cm) this way; and
/// what the tracks' slip does to the out-and-back drive cancels, since the
/// controller drives both legs on the same odometry.
struct BaseRoute {
  BaseMove first;
  double then_drive_cm = 0.0;
};
BaseRoute RouteWithFewestTurns(const BaseMove& move, double back_cm, double min_saving_rad);

/// Gains and tolerances of the turn / drive / turn tracking (ServoConfig::motion).
struct BaseMotionConfig {
  double turn_gain_per_s = 2.0;
  double drive_gain_per_s = 1.5;
  /// Steering while driving: w = heading_gain * heading error + cross_gain * cross-track.
  double heading_gain_per_s = 2.0;
  double cross_gain_rad_s_per_cm = 0.05;
  double max_v_cm_s = 15.0;
  double max_w_rad_s = 0.6;
  double yaw_tolerance_rad = 0.002;
  double position_tolerance_cm = 0.2;
  /// "At rest": measured speeds below these.
  double rest_v_cm_s = 0.5;
  double rest_w_rad_s = 0.01;
};

/// A turn / drive / turn goal on odometry and its tracker: turn in place to
/// the path heading, drive along the line through the goal point with that
/// heading (steering on heading and cross-track error), turn in place to the
/// final heading; optionally a second leg (BaseRoute::then_drive_cm) driven
/// once the first is reached. Each leg ends within the tolerances with the
/// base at rest; a coarse goal (a waypoint) ends within 3 cm and 0.05 rad
/// without stopping.
class BaseGoal {
 public:
  enum class Leg : std::int8_t { kTurnToPath, kDrive, kTurnToFinal, kReached };

  /// Turn theta1 from `from`'s heading, drive d2_cm (negative: reverse), turn theta3.
  void Set(const PlanarPose& from, double theta1_rad, double d2_cm, double theta3_rad);
  /// An IK answer's base joints from `from`: as RouteWithFewestTurns(back_cm,
  /// min_saving_rad) drives them when may_reverse, else as given. A second
  /// leg, when the route has one, drives into the end pose of `ik` itself.
  void SetFromIk(const PlanarPose& from, const BaseMove& ik, bool may_reverse, double back_cm,
                 double min_saving_rad);
  /// A goal at xy_cm reached by reversing when it lies behind the base (no
  /// turn in place), else by turning toward it; then turning to
  /// final_heading_rad (NaN: none).
  void SetTo(const PlanarPose& from, const Eigen::Vector2d& xy_cm, double final_heading_rad,
             bool coarse);

  /// One control cycle from `pose` (base_at_rest: its measured speeds are
  /// below BaseMotionConfig's rest speeds): writes the base command (cm/s,
  /// rad/s; zero once reached or between legs) and returns true once the
  /// goal (and its second leg) is reached.
  bool Track(const PlanarPose& pose, bool base_at_rest, const BaseMotionConfig& config,
             double* v_cm_s, double* w_rad_s);

  Leg leg() const { return leg_; }
  bool coarse() const { return coarse_; }
  bool has_second_leg() const { return has_next_; }
  double path_heading_rad() const { return path_heading_rad_; }
  double final_heading_rad() const { return final_heading_rad_; }
  Eigen::Vector2d goal_xy_cm() const { return {x_cm_, y_cm_}; }

 private:
  double path_heading_rad_ = 0.0;
  double x_cm_ = 0.0, y_cm_ = 0.0;
  double final_heading_rad_ = 0.0;
  Leg leg_ = Leg::kTurnToPath;
  bool coarse_ = false;
  bool has_next_ = false;
  Eigen::Vector2d next_xy_cm_ = Eigen::Vector2d::Zero();
  double next_heading_rad_ = 0.0;
};

}  // namespace vsgrasp
