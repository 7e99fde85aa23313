#pragma once

// Online calibration of a skid-steer base's track odometry against what the
// camera sees. Pure: no LCM, no I/O, no heap (fixed-size buffers).
//
// Why: a tracked base turns less than its tracks say (the tracks skid
// sideways in a turn: 2-10 % on the simulated floor, more on carpet), and its
// driver integrates the tracks. Every turn on odometry then falls short by
// that fraction: a 180 degree turn by 5 % is 9 degrees, and 2 m driven on the
// wrong heading ends 30 cm beside the delivery pose; the MOVE of docs/method.md §4.2
// (turn theta1, drive d2, turn theta3 on odometry) leaves the camera 3-8 cm
// from c*. A gyro would fix it; the Grandar AS-RF has none documented
// (HARDWARE.md), so the controller measures the yaw scale itself:
//
//   TurnSurvey      one revolution in place at the start of SEARCH. Every ring
//                   that crosses the image's centre column is a crossing event
//                   (the odometry yaw at that instant, interpolated between
//                   frames). A turn of exactly 2 pi brings the camera back to
//                   the same place and the same ring back to the same column,
//                   whatever its distance (no parallax), so the odometric yaw
//                   between two crossings of one ring is 2 pi / k_yaw, with
//                   k_yaw = true turn / odometric turn.
//   OdometryCorrector integrates the driver's pose increments with the scales
//                   (k_yaw on the yaw increments, k_long on the distance), so
//                   the controller plans and tracks on the corrected pose, in
//                   the driver's odometry frame (the frame the task's delivery
//                   pose is given in).

#include <array>
#include <cmath>
#include <cstdint>

namespace vsgrasp {

/// The driver's pose, corrected: x, y in cm, yaw in rad (wrapped to (-pi, pi]).
struct PlanarPose {
  double x_cm = 0.0;
  double y_cm = 0.0;
  double yaw_rad = 0.0;
};

class OdometryCorrector {
 public:
  /// Starts over: the corrected pose is the raw one, the scales 1.
  void Reset(const PlanarPose& raw, std::int64_t utime);

  /// Integrates the increment from the previous raw pose (the midpoint heading
  /// for the distance). A status with an older or equal utime is ignored.
  /// The first call after construction behaves like Reset.
  void Update(const PlanarPose& raw, std::int64_t utime);

  /// Sets the yaw scale from now on and re-bases the corrected yaw on an
  /// in-place turn: yaw = anchor_yaw + k_yaw (raw unwrapped yaw - anchor_raw).
  /// (TurnSurvey measures k_yaw over such a turn; the position does not move
  /// in it, so only the yaw is re-based.)
  void SetYawScale(double k_yaw, double anchor_raw_unwrapped, double anchor_corrected_yaw);
  void set_longitudinal_scale(double k_long) {
    if (k_long > 0.0 && k_long < 10.0) {
      k_long_ = k_long;
      scaled_ = true;
    }
  }

  const PlanarPose& corrected() const { return corrected_; }
  /// The raw yaw summed over every increment (not wrapped), rad.
  double raw_unwrapped_yaw() const { return raw_unwrapped_; }
  /// The raw unwrapped yaw at `utime`, interpolated over the last statuses
  /// (the oldest held before them). After the newest, for at most
  /// max_extrapolation_s, the yaw goes on at the rate of the last two statuses,
  /// and is held beyond: a base that reports every 100 ms (an ARCOS SIP) would
  /// otherwise give up to three frames in a row the same yaw, and a survey
  /// turning at 0.5 rad/s would see its rings move 2 deg in frames whose yaw
  /// stood still.
  double RawUnwrappedYawAt(std::int64_t utime) const;
  /// 0 (the default): the newest status is held after it.
  void set_max_extrapolation_s(double s) {
    max_extrapolation_us_ = s > 0.0 && std::isfinite(s) ? static_cast<std::int64_t>(s * 1e6) : 0;
  }
  double yaw_scale() const { return k_yaw_; }
  double longitudinal_scale() const { return k_long_; }
  bool started() const { return started_; }

 private:
  bool started_ = false;
  bool scaled_ = false;  // a scale was set: integrate, else mirror the raw pose
  PlanarPose raw_;
  PlanarPose corrected_;
  std::int64_t utime_ = -1;
  double raw_unwrapped_ = 0.0;
  double corrected_unwrapped_ = 0.0;
  double k_yaw_ = 1.0;
  double k_long_ = 1.0;
  std::int64_t max_extrapolation_us_ = 0;
  // (utime, raw unwrapped yaw) of the last statuses, for RawUnwrappedYawAt.
  static constexpr int kHistory = 64;
  std::array<std::int64_t, kHistory> hist_utime_{};
  std::array<double, kHistory> hist_yaw_{};
  int hist_next_ = 0;
  int hist_count_ = 0;
};

/// A ring seen in one frame of the survey (image px).
struct SurveyRing {
  double x_px = 0.0;
  double y_px = 0.0;
  double m00_px = 0.0;
};

struct TurnSurveyOptions {
  /// k_yaw = true / odometric turn is searched in [min_k, max_k]: slip only
  /// loses turn (k <= 1), a little above 1 covers calibration error.
  double min_k = 0.7;
  double max_k = 1.02;
  /// A crossing matches an earlier one when its row and area agree this well.
  double max_row_diff_px = 4.0;
  double max_area_ratio = 1.35;
  /// Two ambiguous crossings confirm a period when theirs agree this well.
  double period_agreement_rad = 0.01;
  /// Frame-to-frame tracking: a ring's row moves at most this much, and its
  /// column by the predicted shift within this fraction plus max_col_slack_px.
  double max_row_step_px = 6.0;
  double col_shift_tolerance = 0.6;
  double max_col_slack_px = 12.0;
};

/// Measures k_yaw from one turn in place (see the file comment). Feed it every
/// detection frame of the turn with the raw unwrapped odometry yaw at the
/// frame's capture time (OdometryCorrector::RawUnwrappedYawAt).
class TurnSurvey {
 public:
  static constexpr int kMaxRings = 8;
  static constexpr int kMaxCrossings = 48;

  struct Crossing {
    double raw_yaw = 0.0;  ///< raw unwrapped yaw when the ring was on cx
    double y_px = 0.0;
    double m00_px = 0.0;
  };

  /// cx_px: the image column the crossings are taken at (the principal
  /// point's); fx_px: to predict how far a ring moves per frame.
  TurnSurvey(const TurnSurveyOptions& options, double cx_px, double fx_px)
      : options_(options), cx_px_(cx_px), fx_px_(fx_px) {}

  /// Starts a survey at raw unwrapped yaw `raw_yaw_start`.
  void Start(double raw_yaw_start);
  /// One frame; returns true once k_yaw is measured (then done()).
  bool AddFrame(double raw_yaw, const SurveyRing* rings, int count);

  bool done() const { return done_; }
  double k_yaw() const { return k_yaw_; }
  /// The raw unwrapped yaw the survey started at.
  double start_raw_yaw() const { return start_; }
  /// Odometric turn since Start, rad.
  double turned(double raw_yaw) const { return std::abs(raw_yaw - start_); }
  /// Nothing more to expect: no ring has crossed the centre column in a turn
  /// that is a full revolution for any k_yaw >= min_k (none will come round
  /// twice), or the first ring that crossed came round and, with a quarter
  /// turn more for its neighbours, no crossing matched.
  bool exhausted(double raw_yaw) const {
    const double revolution = 2.0 * M_PI / options_.min_k;
    if (num_crossings_ == 0) return turned(raw_yaw) > revolution;
    return std::abs(raw_yaw - crossings_[0].raw_yaw) > revolution + 0.5 * M_PI;
  }
  int num_crossings() const { return num_crossings_; }

 private:
  struct Frame {
    double raw_yaw = 0.0;
    int count = 0;
    std::array<SurveyRing, kMaxRings> rings{};
  };

  void AddCrossing(const Crossing& c);
  /// The ring of the earlier frame `from` that r (at raw_yaw) continues, or -1.
  int MatchRing(const SurveyRing& r, double raw_yaw, const Frame& from) const;
  /// Adds a crossing when the ring went over the centre column from p to r.
  void CheckCrossing(const SurveyRing& p, double p_yaw, const SurveyRing& r, double r_yaw);

  TurnSurveyOptions options_;
  double cx_px_ = 0.0, fx_px_ = 0.0;
  double start_ = 0.0;
  bool done_ = false;
  double k_yaw_ = 1.0;
  // The last two frames, newest first, num_recent_ of them held: a ring the
  // detector missed for one frame is tracked across the gap.
  std::array<Frame, 2> recent_{};
  int num_recent_ = 0;
  std::array<Crossing, kMaxCrossings> crossings_{};
  int num_crossings_ = 0;
  // Periods of ambiguous crossings, waiting for a second crossing to agree.
  std::array<double, kMaxCrossings> hypotheses_{};
  int num_hypotheses_ = 0;
};

}  // namespace vsgrasp
