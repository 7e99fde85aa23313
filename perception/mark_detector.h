#pragma once

// The full mark detector: RingDetector (perception/ring_detector.h)
// + CodeReader (perception/code_reader.h) + the payload codec
// (common/mark/payload.h). Per mark: both ellipses, m00, the image of the true
// centre and its normalized coordinates, flags, the code type, the raw payload
// text and its decoded Payload (or the validation error), and the identified
// correspondence points. The perception process and vsgrasp-detect are thin
// shells over Detect.
//
// Decoding only when needed: a QR decode costs far more than everything else
// (see tests/perception/decoder_benchmark.cc), so by default a ring found where
// a decoded ring was in the previous frame (centre within `cache_max_shift` of
// its outer semi-major axis, size within `cache_max_size_change`) is not
// re-decoded: the reader samples its module grid and keeps the cached payload
// only if that grid still matches the cached one (the same test that finds the
// orientation, so a different code moved into the same place is decoded anew).
// Points are located and refined every frame. A ring whose code failed is
// retried with the slow fallback decoders only every `failed_retry_frames`
// frames. The first sighting always gets every decoder; `cache_codes = false` turns the cache off
// (each frame independent, as for still images).
//
// Ownership: the detector owns its RingDetector, CodeReader and cache; one per
// thread. config.code.registry is borrowed (must outlive the detector). Detect
// never throws; a bad image gives kBadImage and no marks. Scratch buffers are
// kept across frames; the output vector is reused by the caller.

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/mark/payload.h"
#include "perception/code_reader.h"
#include "perception/ring_detector.h"

namespace vsgrasp {

/// Same bits as lcmtypes/mark_detection_t.lcm.
inline constexpr int kMarkFlagBorderCut = 1;
inline constexpr int kMarkFlagOccluded = 2;
inline constexpr int kMarkFlagCodeFailed = 4;

struct MarkDetectorConfig {
  RingDetectorConfig ring;
  CodeReaderConfig code;
  bool read_codes = true;  // false: rings only (no payload, no points)
  bool cache_codes = true;
  double cache_max_shift = 0.3;         // of the outer semi-major axis, frame to frame
  double cache_max_size_change = 0.25;  // relative change of the outer semi-major axis
  /// A ring whose code failed to decode is retried with every decoder only
  /// every this many frames (in between: the cheap grid decoding only), so an
  /// unreadable far mark does not cost the slow fallbacks every frame.
  int failed_retry_frames = 8;
  /// Below this fill ratio (m00 / area between the ellipses) the ring is flagged
  /// occluded. Unoccluded rings measure 0.97-1.05 on generated scenes.
  double occluded_fill_ratio = 0.93;
};

struct MarkDetection {
  RingDetection ring;  // outer, inner, m00, center_px, center_normalized, border_cut, ...
  int flags = 0;       // kMarkFlag* bits
  CodeType code_type = CodeType::kNone;
  int apriltag_id = -1;
  std::optional<std::string> payload_raw;  // the decoded text (or a tag's registry text)
  /// The payload: ok when payload_raw decoded; otherwise `error` says why (empty
  /// when there was no text at all).
  PayloadDecodeResult payload;
  bool located = false;  // printed orientation found: image_H_mark and points valid
  bool refined = false;  // sub-pixel refinement kept
  bool code_from_cache = false;
  cv::Matx33d image_H_mark = cv::Matx33d::eye();  // mark plane, units of D -> pixels
  std::vector<MarkPoint> points;
};

enum class MarkDetectStatus { kOk, kBadImage };

class MarkDetector {
 public:
  explicit MarkDetector(const MarkDetectorConfig& config = MarkDetectorConfig());

  const MarkDetectorConfig& config() const { return config_; }

  /// Finds every mark in a CV_8UC3 BGR image, largest first. Never throws.
  MarkDetectStatus Detect(const cv::Mat& bgr, std::vector<MarkDetection>* marks);

  /// Forgets the decoded codes of the previous frame (e.g. after a camera jump).
  void ResetCache() { cache_.clear(); }

 private:
  struct CacheEntry {
    cv::Point2d center_px;
    double semi_major = 0;
    KnownCode code;
    int frames_since_full_try = 0;  // for failed codes
  };

  MarkDetectorConfig config_;
  RingDetector rings_;
  CodeReader reader_;
  std::vector<RingDetection> found_;
  std::vector<CacheEntry> cache_, next_cache_;
  CodeReading reading_;
};

}  // namespace vsgrasp
