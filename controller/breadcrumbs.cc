#include "controller/breadcrumbs.h"

#include <algorithm>

namespace vsgrasp {
namespace {

// Distance from p to the segment a-b.
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

void Breadcrumbs::Reset(const Eigen::Vector2d& p_cm) {
  crumbs_[0] = p_cm;
  count_ = 1;
}

void Breadcrumbs::Add(const Eigen::Vector2d& p_cm, double spacing_cm) {
  if (count_ == 0) {
    Reset(p_cm);
    return;
  }
  if ((p_cm - crumbs_[count_ - 1]).norm() < spacing_cm) return;
  // Back near an older crumb (not the last two, which it just left): the
  // loop since then is cut.
  for (int i = 0; i + 2 < count_; ++i) {
    if ((p_cm - crumbs_[i]).norm() < spacing_cm) {
      count_ = i + 1;
      if ((p_cm - crumbs_[i]).norm() > 0.5 * spacing_cm) break;  // keep the new point too
      return;
    }
  }
  if (count_ == kMaxCrumbs) {
    // Full: every other crumb, the first and the newest kept.
    int kept = 1;
    for (int i = 2; i < count_; i += 2) crumbs_[kept++] = crumbs_[i];
    count_ = kept;
  }
  crumbs_[count_++] = p_cm;
}

int Breadcrumbs::PlanRetrace(const Eigen::Vector2d& from_cm, double tolerance_cm,
                             Eigen::Vector2d* out, int max_points) const {
  if (count_ == 0 || max_points <= 0) return 0;
  // The sequence to simplify: from_cm, then the crumbs newest first.
  const int n = count_ + 1;
  auto at = [&](int k) -> const Eigen::Vector2d& { return k == 0 ? from_cm : crumbs_[count_ - k]; };
  int written = 0;
  int i = 0;
  while (i < n - 1 && written < max_points) {
    // The farthest point reachable in one leg that passes within tolerance
    // of every point it skips.
    int best = i + 1;
    for (int j = n - 1; j > i + 1; --j) {
      bool ok = true;
      for (int k = i + 1; k < j && ok; ++k)
        ok = SegmentDistance(at(k), at(i), at(j)) <= tolerance_cm;
      if (ok) {
        best = j;
        break;
      }
    }
    out[written++] = at(best);
    i = best;
  }
  if (written == 1 && (out[0] - from_cm).norm() < tolerance_cm) return 0;
  // Out of room: the last waypoint must be the start all the same.
  if (i < n - 1 && written > 0) out[written - 1] = at(n - 1);
  return written;
}

}  // namespace vsgrasp
