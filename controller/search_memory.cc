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

double RaySegmentMissCm(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                        const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* s_out) {
  // Closest points of o + t d (t >= 0) and a + s e (0 <= s <= 1): the
  // unconstrained s, clamped; t for it, clamped; s again for that t.
  const Eigen::Vector3d e = b - a, w = origin - a;
  const double A = dir.dot(dir), B = dir.dot(e), C = e.dot(e), D = dir.dot(w), E = e.dot(w);
  const double denom = A * C - B * B;
  double s = denom > 1e-12 * A * C ? std::clamp((A * E - B * D) / denom, 0.0, 1.0) : 0.0;
  const double t = std::max(0.0, (s * B - D) / A);
  if (C > 1e-12) s = std::clamp((E + t * B) / C, 0.0, 1.0);
  if (s_out != nullptr) *s_out = s;
  return (w + t * dir - s * e).norm();
}

void SearchMemory::Reset() {
  num_rejected_ = next_rejected_ = 0;
  num_candidates_ = 0;
  num_sightings_ = 0;
}

void SearchMemory::Reject(const Eigen::Vector3d& odom_p_cm, double radius_cm,
                          const Eigen::Vector3d& seen_from_cm, double depth_tolerance) {
  const Eigen::Vector3d ray = odom_p_cm - seen_from_cm;
  const double tol = std::clamp(depth_tolerance, 0.0, 0.9);
  rejected_[next_rejected_] = {seen_from_cm + (1.0 - tol) * ray, seen_from_cm + (1.0 + tol) * ray,
                               1.0 - tol, 1.0 + tol};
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
  for (int i = 0; i < num_rejected_; ++i) {
    const Rejected& r = rejected_[i];
    double s = 0.0;
    const double miss = RaySegmentMissCm(origin_cm, dir, r.near_cm, r.far_cm, &s);
    if (miss < radius_cm * (r.near_scale + s * (r.far_scale - r.near_scale))) return true;
  }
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
  const Sighting s{kind,   raw_yaw, base_p_mark_cm,      base_p_cam_cm,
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
        case SurveySightingKind::kOther: {
          // Its depth from its decoded diameter; the camera's height is not
          // kept, so the segment is taken level at the mark's (the survey's
          // rays rise or fall a few degrees: ~3 cm over the tolerance).
          const Eigen::Vector2d cam = base_xy_cm + Rotate(yaw, s.base_p_cam_cm);
          Reject(p, radius_cm, Eigen::Vector3d(cam.x(), cam.y(), p.z()), kDecodedDepthTolerance);
          break;
        }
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
            rejected = HorizontalRayPassesNear(
                cam, xy, (0.5 * (rejected_[j].near_cm + rejected_[j].far_cm)).head<2>(), radius_cm);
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
