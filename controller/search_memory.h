#pragma once

// What SEARCH remembers of the rings it has seen, as points of the odometry
// frame (cm): the marks of other objects (rejected: never approached again),
// the undecoded rings still to look at (candidates), and the rings of the
// survey turn, whose yaw is only known once the survey has measured the
// tracks' slip. Pure: no I/O, fixed size, no heap.
//
// Why it exists: an undecoded ring is approached to read its code. When it is
// another object's, the requested mark may stand a table's width from it, and
// from there below the camera's view: turning in place beside that ring finds
// nothing. The rings seen from where
// SEARCH began, the vantage point, say which ring to look at next and from
// where: the controller drives back there and turns toward it.

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace vsgrasp {

/// How far (cm) the ray from `origin` along the unit vector `dir` passes from
/// `p`; huge (1e300) when p is behind the origin.
double RayMissCm(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                 const Eigen::Vector3d& p);

/// Depth tolerances of SearchMemory::Reject: a decoded mark's depth from its
/// printed diameter and area; an undecoded ring's from an assumed diameter
/// (36-64 mm in the scene against 50) and an area shrunk by the cosine of an
/// oblique view.
inline constexpr double kDecodedDepthTolerance = 0.2;
inline constexpr double kUndecodedDepthTolerance = 0.5;

/// The closest approach of the ray from `origin` along the unit vector `dir`
/// (ahead of the origin only) to the segment [a, b]: the distance (cm), and in
/// *s the segment's parameter there (0 at a, 1 at b).
double RaySegmentMissCm(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                        const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* s = nullptr);

/// An undecoded ring, where it is estimated to be and where it was seen from.
struct SearchCandidate {
  Eigen::Vector3d odom_p_cm = Eigen::Vector3d::Zero();     // at the assumed diameter
  Eigen::Vector2d seen_from_cm = Eigen::Vector2d::Zero();  // the camera, x y
  double m00_px = 0.0;                                     // the largest area it was seen with
  bool oblique = false;  // seen far off its normal (ServoConfig::oblique_candidate_rad)
  bool tried = false;    // looked for from its vantage and not found again
  /// Horizontal distance from where it was seen, cm.
  double range_cm() const { return (odom_p_cm.head<2>() - seen_from_cm).norm(); }
};

/// What a ring of the survey turn was.
enum class SurveySightingKind : std::int8_t { kUndecoded, kOther, kTarget };

class SearchMemory {
 public:
  static constexpr int kMaxRejected = 8;
  static constexpr int kMaxCandidates = 8;
  static constexpr int kMaxSurveySightings = 32;

  /// Forgets everything (a new task).
  void Reset();

  // -- Rejected marks (other objects', or rings found unreachable).
  /// Remembers a mark estimated at `odom_p_cm` from a camera at `seen_from_cm`,
  /// its depth known to +-depth_tolerance (a fraction): the mark is somewhere
  /// on the segment of that viewing ray between (1 -+ depth_tolerance) times
  /// the estimated range. A ray passes near it when it passes within
  /// radius_cm, scaled by the range there over the estimated one, of a point of
  /// the segment: a cone about the first view, so that from near where it was
  /// first seen the test is one of direction (rays from one place all meet at
  /// it, and a neighbouring ring's would cross the segment's near end). A
  /// decoded mark's depth comes from its printed diameter (~10-20 %); an
  /// undecoded ring's from an assumed one, and it may be seen obliquely, its
  /// area shrunk by the cosine (~50 %). Compared as a point, an estimate tens
  /// of cm off in depth is missed by a ray from elsewhere that passes a few
  /// cm beside it.
  /// The oldest entry goes once the list is full; every candidate whose
  /// viewing ray passes within `radius_cm` of the estimate is dropped.
  void Reject(const Eigen::Vector3d& odom_p_cm, double radius_cm,
              const Eigen::Vector3d& seen_from_cm, double depth_tolerance);
  /// A point (no depth uncertainty).
  void Reject(const Eigen::Vector3d& odom_p_cm, double radius_cm) {
    Reject(odom_p_cm, radius_cm, odom_p_cm, 0.0);
  }
  /// Whether the ray (odometry frame) passes within radius_cm of a rejected
  /// mark's segment.
  bool IsRejected(const Eigen::Vector3d& origin_cm, const Eigen::Vector3d& dir,
                  double radius_cm) const;
  int num_rejected() const { return num_rejected_; }

  // -- Candidates.
  /// Adds an undecoded ring, or updates the one it is (estimated positions
  /// within max(15 cm, 25 % of the range): the depth of an undecoded ring is
  /// only known to its diameter's spread, 36-64 mm). The newest sighting's
  /// position is kept, the largest area.
  void Remember(const Eigen::Vector3d& odom_p_cm, const Eigen::Vector2d& seen_from_cm,
                double m00_px, bool oblique);
  /// The untried candidate to look at next: face-on before oblique, then the
  /// largest area (the nearest, for marks of one size). -1 if none.
  int Best() const;
  void MarkTried(int i);
  int num_candidates() const { return num_candidates_; }
  const SearchCandidate& candidate(int i) const { return candidates_[i]; }

  // -- The survey turn's sightings.
  /// Starts collecting (forgets an interrupted survey's sightings).
  void StartSurvey();
  /// One ring of a survey frame: its position in the base frame (cm) and the
  /// camera's (x y) there, at the raw unwrapped odometry yaw of the frame's
  /// capture. Sightings of one ring in one pass are merged (the most central,
  /// smallest |centrality|, is kept); a full list drops the new one.
  void AddSurveySighting(SurveySightingKind kind, double raw_yaw,
                         const Eigen::Vector3d& base_p_mark_cm,
                         const Eigen::Vector2d& base_p_cam_cm, double m00_px, bool oblique,
                         double centrality);
  /// Places every sighting in the odometry frame with the yaw the survey
  /// measured, yaw = anchor_yaw + k_yaw (raw - start_raw_yaw), the base at
  /// base_xy_cm (it turned in place), and files it: undecoded rings as
  /// candidates, other objects' marks as rejected (radius_cm), the target's as
  /// *target_odom_cm (returns true then; the nearest-to-centre sighting).
  bool FinishSurvey(double k_yaw, double start_raw_yaw, double anchor_yaw,
                    const Eigen::Vector2d& base_xy_cm, double radius_cm,
                    Eigen::Vector3d* target_odom_cm);
  int num_survey_sightings() const { return num_sightings_; }

 private:
  struct Sighting {
    SurveySightingKind kind = SurveySightingKind::kUndecoded;
    double raw_yaw = 0.0;
    Eigen::Vector3d base_p_mark_cm = Eigen::Vector3d::Zero();
    Eigen::Vector2d base_p_cam_cm = Eigen::Vector2d::Zero();
    double m00_px = 0.0;
    bool oblique = false;
    double centrality = 0.0;
  };

  // Each rejected mark as its segment of possible positions.
  struct Rejected {
    Eigen::Vector3d near_cm = Eigen::Vector3d::Zero();
    Eigen::Vector3d far_cm = Eigen::Vector3d::Zero();
    double near_scale = 1.0;  // range at near_cm over the estimated range
    double far_scale = 1.0;
  };
  std::array<Rejected, kMaxRejected> rejected_{};
  int num_rejected_ = 0;
  int next_rejected_ = 0;
  std::array<SearchCandidate, kMaxCandidates> candidates_{};
  int num_candidates_ = 0;
  std::array<Sighting, kMaxSurveySightings> sightings_{};
  int num_sightings_ = 0;
};

}  // namespace vsgrasp
