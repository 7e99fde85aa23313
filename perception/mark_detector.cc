#include "perception/mark_detector.h"

#include <cmath>
#include <utility>

namespace vsgrasp {

MarkDetector::MarkDetector(const MarkDetectorConfig& config)
    : config_(config), rings_(config.ring), reader_(config.code) {}

MarkDetectStatus MarkDetector::Detect(const cv::Mat& bgr, std::vector<MarkDetection>* marks) {
  marks->clear();
  if (bgr.empty() || bgr.type() != CV_8UC3 || bgr.dims != 2) {
    cache_.clear();
    return MarkDetectStatus::kBadImage;
  }
  try {
    if (rings_.Detect(bgr, &found_) != RingDetectStatus::kOk) {
      cache_.clear();
      return MarkDetectStatus::kBadImage;
    }
    next_cache_.clear();
    marks->resize(found_.size());
    for (size_t i = 0; i < found_.size(); ++i) {
      MarkDetection& m = (*marks)[i];
      m.ring = found_[i];
      if (m.ring.border_cut) m.flags |= kMarkFlagBorderCut;
      if (m.ring.fill_ratio < config_.occluded_fill_ratio) m.flags |= kMarkFlagOccluded;
      if (!config_.read_codes) continue;

      const CacheEntry* hit = nullptr;
      if (config_.cache_codes) {
        for (const CacheEntry& e : cache_) {
          const double shift =
              std::hypot(e.center_px.x - m.ring.center_px.x, e.center_px.y - m.ring.center_px.y);
          const double size_change = std::abs(m.ring.outer.semi_major / e.semi_major - 1);
          if (shift <= config_.cache_max_shift * e.semi_major &&
              size_change <= config_.cache_max_size_change) {
            hit = &e;
            break;
          }
        }
      }
      const bool retry_cheap = hit && hit->code.failed_recently &&
                               hit->frames_since_full_try + 1 < config_.failed_retry_frames;
      const KnownCode* known =
          hit && (!hit->code.failed_recently || retry_cheap) ? &hit->code : nullptr;
      const CodeReadStatus status = reader_.Read(bgr, m.ring, &reading_, known);
      if (status == CodeReadStatus::kFailed) {
        m.flags |= kMarkFlagCodeFailed;
        if (config_.cache_codes) {
          CacheEntry e;
          e.center_px = m.ring.center_px;
          e.semi_major = m.ring.outer.semi_major;
          e.code.failed_recently = true;
          e.frames_since_full_try = retry_cheap ? hit->frames_since_full_try + 1 : 0;
          next_cache_.push_back(std::move(e));
        }
      }
      if (status != CodeReadStatus::kDecoded) continue;
      m.code_type = reading_.type;
      m.apriltag_id = reading_.apriltag_id;
      m.code_from_cache = known != nullptr && reading_.located && reading_.text == known->text &&
                          reading_.type == known->type &&
                          reading_.apriltag_id == known->apriltag_id;
      if (reading_.has_text) {
        m.payload_raw = reading_.text;
        m.payload = DecodePayload(reading_.text);
      } else if (reading_.type == CodeType::kAprilTag) {
        m.payload.field = "registry";
        m.payload.error =
            "registry: tag36h11 id " + std::to_string(reading_.apriltag_id) + " is not registered";
      }
      m.located = reading_.located;
      m.refined = reading_.refined;
      m.image_H_mark = reading_.image_H_mark;
      m.points = std::move(reading_.points);
      const double d_mm =
          m.payload.ok && m.payload.payload.diameter_mm ? *m.payload.payload.diameter_mm : 0.0;
      if (d_mm > 0) {
        for (MarkPoint& p : m.points)
          if (p.id != kPointIdUnordered) p.mark_mm = p.mark_d * d_mm;
      }
      if (config_.cache_codes && reading_.located) {
        CacheEntry e;
        e.center_px = m.ring.center_px;
        e.semi_major = m.ring.outer.semi_major;
        e.code.type = reading_.type;
        e.code.text = reading_.text;
        e.code.has_text = reading_.has_text;
        e.code.apriltag_id = reading_.apriltag_id;
        e.code.modules = reader_.last_modules().clone();
        next_cache_.push_back(std::move(e));
      }
    }
    std::swap(cache_, next_cache_);
    return MarkDetectStatus::kOk;
  } catch (const std::exception&) {
    // Defensive: the parts do not throw on images, but a per-frame function must
    // never take the process down.
    marks->clear();
    cache_.clear();
    return MarkDetectStatus::kBadImage;
  }
}

}  // namespace vsgrasp
