#pragma once

// The path the base has driven in this task, as points of the odometry frame
// (cm), and the way back along it. Pure: no I/O, fixed size, no heap.
//
// Why: the robot has no map. The only floor it knows to be free is the floor
// it has driven over. Turning in place beside the table just grasped from can
// sweep a corner of the base into it, and a straight line to the delivery
// pose can cross furniture. Retracing the path (reversing along it, so there
// is no turn in place until the start, where the survey turn showed there is
// room) only crosses floor already crossed.

#include <Eigen/Core>
#include <array>

namespace vsgrasp {

class Breadcrumbs {
 public:
  static constexpr int kMaxCrumbs = 64;

  /// Starts a path at `p_cm`.
  void Reset(const Eigen::Vector2d& p_cm);
  /// Adds the base's position: a crumb every spacing_cm. Coming back within
  /// spacing_cm of an older crumb cuts the loop in between (the way back
  /// does not go round it again). A full path keeps every other crumb.
  void Add(const Eigen::Vector2d& p_cm, double spacing_cm = 10.0);

  /// The way back from `from_cm` to the first crumb, simplified: each leg
  /// stays within tolerance_cm of every crumb it skips (so a straight stretch
  /// is one leg). Writes at most `max_points` waypoints (the first crumb
  /// last; `from_cm` itself not included) and returns how many; 0 if the path
  /// is empty or the first crumb is within tolerance_cm of from_cm.
  int PlanRetrace(const Eigen::Vector2d& from_cm, double tolerance_cm, Eigen::Vector2d* out,
                  int max_points) const;

  int size() const { return count_; }
  const Eigen::Vector2d& crumb(int i) const { return crumbs_[i]; }

 private:
  std::array<Eigen::Vector2d, kMaxCrumbs> crumbs_{};
  int count_ = 0;
};

}  // namespace vsgrasp
