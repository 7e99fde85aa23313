#include "controller/search_memory.h"

#include <algorithm>
#include <cmath>

namespace vsgrasp {
namespace {

// Two estimates of an undecoded ring's position are one ring within this
// distance (see Remember).
double SameRingCm(double range_cm) { return std::max(15.0, 0.25 * range_cm); }

Eigen::Vector2d Rotate(double yaw, const Eigen::Vector2d& v) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

// Whether the horizontal ray from `from` through `through` passes within
// radius_cm of p, ahead of `from` (the height of an undecoded ring is as
// uncertain as its depth, so rays are compared in the floor plane).
bool HorizontalRayPassesNear(const Eigen::Vector2d& from, const Eigen::Vector2d& through,
                             const Eigen::Vector2d& p, double radius_cm) {
  const Eigen::Vector2d u = (through - from).normalized();
  const Eigen::Vector2d v = p - from;
  return v.dot(u) > 0.0 && std::abs(u.x() * v.y() - u.y() * v.x()) < radius_cm;
}

}  // namespace

double RayMissCm(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                 const Eigen::Vector3d& p) {
  const Eigen::Vector3d v = p - origin;
  const double along = v.dot(dir);
  return along > 0.0 ? (v - along * dir).norm() : 1e300;
}

void SearchMemory::Reset() {
  num_rejected_ = next_rejected_ = 0;
  num_candidates_ = 0;
  num_sightings_ = 0;
}

void SearchMemory::Reject(const Eigen::Vector3d& odom_p_cm, double radius_cm) {
  rejected_[next_rejected_] = odom_p_cm;
  next_rejected_ = (next_rejected_ + 1) % kMaxRejected;
  num_rejected_ = std::min(num_rejected_ + 1, kMaxRejected);
  // A candidate is that mark when its viewing ray passes near it.
  int kept = 0;
  for (int i = 0; i < num_candidates_; ++i) {
    const SearchCandidate& c = candidates_[i];
    if (!HorizontalRayPassesNear(c.seen_from_cm, c.odom_p_cm.head<2>(), odom_p_cm.head<2>(),
                                 radius_cm))
      candidates_[kept++] = c;
  }
  num_candidates_ = kept;
}

bool SearchMemory::IsRejected(const Eigen::Vector3d& origin_cm, const Eigen::Vector3d& dir,
                              double radius_cm) const {
  for (int i = 0; i < num_rejected_; ++i)
    if (RayMissCm(origin_cm, dir, rejected_[i]) < radius_cm) return true;
  return false;
}

void SearchMemory::Remember(const Eigen::Vector3d& odom_p_cm, const Eigen::Vector2d& seen_from_cm,
                            double m00_px, bool oblique) {
  SearchCandidate fresh{odom_p_cm, seen_from_cm, m00_px, oblique, false};
  for (int i = 0; i < num_candidates_; ++i) {
    SearchCandidate& c = candidates_[i];
    if ((c.odom_p_cm.head<2>() - odom_p_cm.head<2>()).norm() <
        SameRingCm(std::max(c.range_cm(), fresh.range_cm()))) {
      fresh.m00_px = std::max(c.m00_px, m00_px);
      fresh.tried = c.tried;
      c = fresh;
      return;
    }
  }
  if (num_candidates_ == kMaxCandidates) {
    // Full: drop the oldest.
    for (int i = 1; i < num_candidates_; ++i) candidates_[i - 1] = candidates_[i];
    --num_candidates_;
  }
  candidates_[num_candidates_++] = fresh;
}

int SearchMemory::Best() const {
  int best = -1;
  for (int i = 0; i < num_candidates_; ++i) {
    const SearchCandidate& c = candidates_[i];
    if (c.tried) continue;
    if (best < 0) {
      best = i;
      continue;
    }
    const SearchCandidate& b = candidates_[best];
    if (c.oblique != b.oblique ? !c.oblique : c.m00_px > b.m00_px) best = i;
  }
  return best;
}

void SearchMemory::MarkTried(int i) {
  if (i >= 0 && i < num_candidates_) candidates_[i].tried = true;
}

void SearchMemory::StartSurvey() { num_sightings_ = 0; }

void SearchMemory::AddSurveySighting(SurveySightingKind kind, double raw_yaw,
                                     const Eigen::Vector3d& base_p_mark_cm,
                                     const Eigen::Vector2d& base_p_cam_cm, double m00_px,
                                     bool oblique, double centrality) {
  const Sighting s{kind,   raw_yaw, base_p_mark_cm, base_p_cam_cm,
                   m00_px, oblique, std::abs(centrality)};
  // Within one pass the raw yaw is a consistent frame (the slip scales it the
  // same way for every sighting): the same ring lands in the same place. A
  // second pass lands (1 - k_yaw) 2 pi away and stays apart until FinishSurvey.
  const Eigen::Vector2d p = Rotate(raw_yaw, base_p_mark_cm.head<2>());
  const double range = (base_p_mark_cm.head<2>() - base_p_cam_cm).norm();
  for (int i = 0; i < num_sightings_; ++i) {
    Sighting& o = sightings_[i];
    if (o.kind != kind || std::abs(o.raw_yaw - raw_yaw) > M_PI) continue;
    const Eigen::Vector2d q = Rotate(o.raw_yaw, o.base_p_mark_cm.head<2>());
    if ((p - q).norm() < SameRingCm(range)) {
      const double m00 = std::max(o.m00_px, m00_px);
      if (s.centrality < o.centrality) o = s;
      o.m00_px = m00;
      return;
    }
  }
  if (num_sightings_ < kMaxSurveySightings) sightings_[num_sightings_++] = s;
}

bool SearchMemory::FinishSurvey(double k_yaw, double start_raw_yaw, double anchor_yaw,
                                const Eigen::Vector2d& base_xy_cm, double radius_cm,
                                Eigen::Vector3d* target_odom_cm) {
  bool have_target = false;
  double target_centrality = 1e300;
  // Other objects' marks first, so that candidates on their rays are dropped
  // whatever the order they were seen in.
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < num_sightings_; ++i) {
      const Sighting& s = sightings_[i];
      if ((s.kind == SurveySightingKind::kOther) != (pass == 0)) continue;
      const double yaw = anchor_yaw + k_yaw * (s.raw_yaw - start_raw_yaw);
      const Eigen::Vector2d xy = base_xy_cm + Rotate(yaw, s.base_p_mark_cm.head<2>());
      const Eigen::Vector3d p(xy.x(), xy.y(), s.base_p_mark_cm.z());
      switch (s.kind) {
        case SurveySightingKind::kOther:
          Reject(p, radius_cm);
          break;
        case SurveySightingKind::kTarget:
          if (s.centrality < target_centrality) {
            target_centrality = s.centrality;
            *target_odom_cm = p;
            have_target = true;
          }
          break;
        case SurveySightingKind::kUndecoded: {
          const Eigen::Vector2d cam = base_xy_cm + Rotate(yaw, s.base_p_cam_cm);
          // A ring on the ray of a rejected mark is that mark, seen too small
          // to decode in another frame.
          bool rejected = false;
          for (int j = 0; j < num_rejected_ && !rejected; ++j)
            rejected = HorizontalRayPassesNear(cam, xy, rejected_[j].head<2>(), radius_cm);
          if (!rejected) Remember(p, cam, s.m00_px, s.oblique);
          break;
        }
      }
    }
  }
  num_sightings_ = 0;
  return have_target;
}

}  // namespace vsgrasp
