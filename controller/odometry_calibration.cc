#include "controller/odometry_calibration.h"

#include <algorithm>
#include <cmath>

#include "common/math/rotation.h"

namespace vsgrasp {

void OdometryCorrector::Reset(const PlanarPose& raw, std::int64_t utime) {
  started_ = true;
  raw_ = raw;
  corrected_ = raw;
  corrected_.yaw_rad = WrapAngle(raw.yaw_rad);
  utime_ = utime;
  raw_unwrapped_ = raw.yaw_rad;
  corrected_unwrapped_ = raw.yaw_rad;
  k_yaw_ = 1.0;
  k_long_ = 1.0;
  scaled_ = false;
  hist_utime_[0] = utime;
  hist_yaw_[0] = raw_unwrapped_;
  hist_next_ = 1;
  hist_count_ = 1;
}

void OdometryCorrector::Update(const PlanarPose& raw, std::int64_t utime) {
  if (!started_) {
    Reset(raw, utime);
    return;
  }
  if (utime <= utime_) return;
  if (!std::isfinite(raw.x_cm) || !std::isfinite(raw.y_cm) || !std::isfinite(raw.yaw_rad)) return;
  const double dyaw = WrapAngle(raw.yaw_rad - raw_.yaw_rad);
  // The distance along the raw midpoint heading (a differential-drive base
  // does not move sideways), signed by the direction of travel.
  const double mid_raw = raw_.yaw_rad + 0.5 * dyaw;
  const double dx = raw.x_cm - raw_.x_cm, dy = raw.y_cm - raw_.y_cm;
  const double ds = dx * std::cos(mid_raw) + dy * std::sin(mid_raw);
  raw_unwrapped_ += dyaw;
  if (!scaled_) {
    // Uncalibrated, the corrected pose is the driver's, exactly (integrating
    // its increments again would add the midpoint rule's small error).
    corrected_ = raw;
    corrected_.yaw_rad = WrapAngle(raw.yaw_rad);
    corrected_unwrapped_ = raw_unwrapped_;
  } else {
    const double dyaw_c = k_yaw_ * dyaw;
    const double mid_c = corrected_unwrapped_ + 0.5 * dyaw_c;
    corrected_.x_cm += k_long_ * ds * std::cos(mid_c);
    corrected_.y_cm += k_long_ * ds * std::sin(mid_c);
    corrected_unwrapped_ += dyaw_c;
    corrected_.yaw_rad = WrapAngle(corrected_unwrapped_);
  }
  raw_ = raw;
  utime_ = utime;
  hist_utime_[hist_next_] = utime;
  hist_yaw_[hist_next_] = raw_unwrapped_;
  hist_next_ = (hist_next_ + 1) % kHistory;
  hist_count_ = std::min(hist_count_ + 1, kHistory);
}

void OdometryCorrector::SetYawScale(double k_yaw, double anchor_raw_unwrapped,
                                    double anchor_corrected_yaw) {
  if (!(k_yaw > 0.0) || !std::isfinite(k_yaw) || !std::isfinite(anchor_raw_unwrapped) ||
      !std::isfinite(anchor_corrected_yaw))
    return;
  k_yaw_ = k_yaw;
  scaled_ = true;
  corrected_unwrapped_ = anchor_corrected_yaw + k_yaw * (raw_unwrapped_ - anchor_raw_unwrapped);
  corrected_.yaw_rad = WrapAngle(corrected_unwrapped_);
}

double OdometryCorrector::RawUnwrappedYawAt(std::int64_t utime) const {
  if (hist_count_ == 0) return raw_unwrapped_;
  // Oldest to newest: index (hist_next_ - hist_count_ + j) mod kHistory.
  const int first = (hist_next_ - hist_count_ + kHistory) % kHistory;
  const int last = (hist_next_ - 1 + kHistory) % kHistory;
  if (utime <= hist_utime_[first]) return hist_yaw_[first];
  if (utime >= hist_utime_[last]) {
    if (hist_count_ < 2 || max_extrapolation_us_ == 0) return hist_yaw_[last];
    const int prev = (last - 1 + kHistory) % kHistory;
    const double rate = (hist_yaw_[last] - hist_yaw_[prev]) /
                        static_cast<double>(hist_utime_[last] - hist_utime_[prev]);
    const std::int64_t ahead = std::min(utime - hist_utime_[last], max_extrapolation_us_);
    return hist_yaw_[last] + rate * static_cast<double>(ahead);
  }
  for (int j = 1; j < hist_count_; ++j) {
    const int b = (first + j) % kHistory, a = (first + j - 1) % kHistory;
    if (hist_utime_[b] >= utime) {
      const double t = static_cast<double>(utime - hist_utime_[a]) /
                       static_cast<double>(hist_utime_[b] - hist_utime_[a]);
      return hist_yaw_[a] + t * (hist_yaw_[b] - hist_yaw_[a]);
    }
  }
  return hist_yaw_[last];
}

// ---------------------------------------------------------------------------

void TurnSurvey::Start(double raw_yaw_start) {
  start_ = raw_yaw_start;
  done_ = false;
  k_yaw_ = 1.0;
  num_recent_ = 0;
  num_crossings_ = 0;
  num_hypotheses_ = 0;
}

bool TurnSurvey::AddFrame(double raw_yaw, const SurveyRing* rings, int count) {
  if (done_) return true;
  if (!std::isfinite(raw_yaw)) return false;
  count = std::max(0, std::min(count, kMaxRings));
  if (num_recent_ > 0 && raw_yaw != recent_[0].raw_yaw) {
    for (int i = 0; i < count && !done_; ++i) {
      // The ring in the previous frame, else (the detector missed it there,
      // which can lose both crossings of the only ring that comes round) in
      // the one before.
      for (int back = 0; back < num_recent_; ++back) {
        const Frame& from = recent_[back];
        const int j = MatchRing(rings[i], raw_yaw, from);
        if (j < 0) continue;
        CheckCrossing(from.rings[j], from.raw_yaw, rings[i], raw_yaw);
        break;
      }
    }
  }
  recent_[1] = recent_[0];
  Frame& now = recent_[0];
  now.raw_yaw = raw_yaw;
  now.count = count;
  for (int i = 0; i < count; ++i) now.rings[i] = rings[i];
  num_recent_ = std::min(num_recent_ + 1, static_cast<int>(recent_.size()));
  return done_;
}

int TurnSurvey::MatchRing(const SurveyRing& r, double raw_yaw, const Frame& from) const {
  // Image x grows to the base's right, so a left turn (yaw up) moves the
  // scene toward +x by about fx per radian.
  const double shift = fx_px_ * (raw_yaw - from.raw_yaw);
  int best = -1;
  double best_err = 1e300;
  for (int j = 0; j < from.count; ++j) {
    const SurveyRing& p = from.rings[j];
    if (std::abs(r.y_px - p.y_px) > options_.max_row_step_px) continue;
    const double err = std::abs((r.x_px - p.x_px) - shift);
    if (err > options_.col_shift_tolerance * std::abs(shift) + options_.max_col_slack_px) continue;
    if (err < best_err) {
      best_err = err;
      best = j;
    }
  }
  return best;
}

void TurnSurvey::CheckCrossing(const SurveyRing& p, double p_yaw, const SurveyRing& r,
                               double r_yaw) {
  const double a = p.x_px - cx_px_, b = r.x_px - cx_px_;
  // Crossing in the direction of motion only (a < 0 <= b for a left turn).
  const bool crossed = r_yaw > p_yaw ? (a < 0.0 && b >= 0.0) : (a > 0.0 && b <= 0.0);
  if (!crossed) return;
  const double t = a / (a - b);
  AddCrossing(Crossing{p_yaw + t * (r_yaw - p_yaw), p.y_px + t * (r.y_px - p.y_px),
                       0.5 * (p.m00_px + r.m00_px)});
}

void TurnSurvey::AddCrossing(const Crossing& c) {
  if (num_crossings_ >= kMaxCrossings) return;
  const int self = num_crossings_;
  crossings_[num_crossings_++] = c;
  const double lo = 2.0 * M_PI / options_.max_k, hi = 2.0 * M_PI / options_.min_k;
  // Every earlier crossing alike in row and size, a plausible revolution
  // back, is a hypothesis for the period.
  std::array<double, kMaxCrossings> periods{};
  int n = 0;
  for (int i = 0; i < self; ++i) {
    const Crossing& e = crossings_[i];
    const double period = std::abs(c.raw_yaw - e.raw_yaw);
    if (period < lo || period > hi) continue;
    if (std::abs(c.y_px - e.y_px) > options_.max_row_diff_px) continue;
    const double ratio =
        std::max(c.m00_px, e.m00_px) / std::max(1e-9, std::min(c.m00_px, e.m00_px));
    if (ratio > options_.max_area_ratio) continue;
    periods[n++] = period;
  }
  auto accept = [&](double period) {
    k_yaw_ = 2.0 * M_PI / period;
    done_ = true;
  };
  if (n == 1) {
    accept(periods[0]);
    return;
  }
  // Rings alike in row and size within one window (two 36 mm marks side by
  // side on a table): ambiguous alone. The true period is the one that two
  // crossings share, each ring coming round after the same turn.
  for (int j = 0; j < n; ++j) {
    int support = 0;
    for (int h = 0; h < num_hypotheses_; ++h)
      if (std::abs(hypotheses_[h] - periods[j]) < options_.period_agreement_rad) ++support;
    if (support > 0) {
      accept(periods[j]);
      return;
    }
  }
  for (int j = 0; j < n && num_hypotheses_ < kMaxCrossings; ++j)
    hypotheses_[num_hypotheses_++] = periods[j];
}

}  // namespace vsgrasp
