#pragma once

// The code reader: decodes the code inside a detected ring (a QR
// symbol or, in the AprilTag variant, a tag36h11 tag; common/mark/mark.h) after
// rectifying the ring's interior with the ring's own geometry, and returns the
// mark's identified correspondence points (lcmtypes/mark_point_t.lcm ids).
//
// Per ring, in this order:
//  1. rectification (RingRectification): the outer ellipse and the image of the
//     ring centre give the homography image_H_disc from the mark plane (units of
//     D, centre origin) to the image, up to a rotation about the centre;
//  2. the inner disc is warped to a fronto-parallel square patch of
//     `patch_side_px` (grey, outside the white disc filled with white) and the
//     patch is given to the decoder (WeChatQRCode or zbar for QR, libapriltag
//     for tag36h11). A whole-image decoder has to find the code first, which is
//     what fails for small or tilted codes; here the code is found, upright-ish
//     and scaled to a size the decoder likes;
//  3. the leftover rotation: its value modulo 90 degrees from the patch's
//     gradient orientations (the module edges run along the code's axes), the
//     quarter turn from the QR finder patterns (or the tag's known bits),
//     sampled on the module grid;
//  4. sub-pixel refinement: Gauss-Newton fit of the full 8-dof homography so the
//     image matches the code's ideal module grid (see RefineHomography in the .cc);
//  5. points: code corners (ids 0..3 TL, TR, BR, BL as printed), QR finder
//     centres (10..12 TL, TR, BL), module centres (100 + row * modules + col, on a
//     stride), each with its position on the printed mark.
//
// Positions on the mark: `mark_d` is in units of the outer ring diameter D
// (x right, y down from the ring centre as printed; e.g. the code's TL corner is
// (-0.25, -0.25) since the code side is 0.5 D). This is always known, because the
// mark's geometry fixes every point relative to D. Millimetres need D itself,
// which only the payload's long form carries: MarkPoint::mark_mm = D * mark_d
// when the caller knows D (MarkDetector fills it), else (0, 0) as in
// mark_point_t. Correspondences between two views only need the ids.
//
// Ownership: a CodeReader owns its decoders and scratch buffers; it is not
// thread-safe (one per thread). The registry pointer in the config is borrowed
// and must outlive the reader. Read never throws: bad input gives a status.

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/mark/registry.h"
#include "perception/ring_detector.h"

namespace vsgrasp {

enum class QrDecoder {
  /// This project's grid decoding: the module grid is sampled through the
  /// refined homography, thresholded at the fitted dark/light levels and
  /// decoded by perception/qr_decode.h, with the modules it is unsure of (grey
  /// samples, coloured occluders) as Reed-Solomon erasures.
  kGrid,
  kWeChat,          // cv::wechat_qrcode::WeChatQRCode on the rectified patch (no CNN models)
  kZbar,            // zbar (QR only) on the rectified patch
  kWeChatThenZbar,  // WeChat on the patch, and zbar when WeChat finds nothing
};
const char* QrDecoderName(QrDecoder d);

enum class CodeType { kNone, kQr, kAprilTag };

/// Plain knobs, as AprilTag's detector has.
struct CodeReaderConfig {
  bool read_qr = true;
  bool read_apriltag = true;  // tried when no QR is decoded
  /// ... unless the QR fixed patterns matched at least this well (then it is a
  /// QR code that failed to decode; a tag does not show three finder patterns).
  double qr_agreement_not_tag = 0.9;
  /// ... and only if the 8 x 8 grid's border modules (a tag's black border)
  /// are at least this fraction dark (a QR symbol's are about half light).
  double min_tag_border_agreement = 0.8;
  /// Decoders tried in order until one reads the code. The default is chosen
  /// by measurement (tests/perception/decoder_benchmark.cc, 300 scenes, seeds
  /// 7000..): grid decoding, with the occluder mask, the payload-aware
  /// decoding and the failure-only grid hypotheses below (finder shift, blur
  /// equalisation), reads 99.0 % of marks >= 125 px (100 % of unoccluded
  /// ones), 82.8 % at 60-125 px and 24.6 % at 40-60 px (without the two
  /// hypotheses 97.6, 61.1 and 8.8 %), at a fifth of WeChat's time per mark
  /// (load 3-4); with its erasures it reads 100 % of codes up to
  /// 5 % covered by an occluder, 90 % at 5-15 %, 86 % above (zbar and WeChat:
  /// 0 % above 15 %). The remaining misses >= 125 px
  /// (tests/perception/decoder_failures.cc): a near-white occluder that reads
  /// as paper (9 wrong codewords none of them unsure), and blur at 52 deg tilt
  /// with 18 % of the code covered.
  /// zbar on the patch is tried only when the grid could not be oriented or
  /// refined (then the grid decoder had no fair chance); on these scenes it
  /// then reads no mark the grid misses (run after refined grids too, it reads
  /// one more, 0.5 %, at ~7 % of the frame time).
  /// kWeChat is not in the default: added after these it reads no mark more
  /// (the same 24.6 / 82.8 / 99.0 %) for ~5 ms per failing mark; what it reads
  /// at 60-125 px without the blur-equalised grid (57.8 -> 64.4 %) that grid
  /// reads too.
  std::vector<QrDecoder> qr_decoders = {QrDecoder::kGrid, QrDecoder::kZbar};
  /// Side of the rectified patch that covers the inner disc (0.8 D): 136 px
  /// gives a 21-module code about 4 px per module, which both decoders read best
  /// (measured in tests/perception/decoder_benchmark.cc).
  int patch_side_px = 136;
  /// Grid decoding: a module whose colour has a chroma (max - min of B, G, R)
  /// above this fraction of the code's contrast is taken as covered (ink and
  /// paper are neutral) and becomes an erasure.
  double grid_max_chroma = 0.3;
  /// Occluders over the disc (pixels neither ink nor paper colour, by the
  /// chroma test above) are masked: painted as paper for the angle, centring
  /// and refinement, left out of the orientation's fixed-pattern agreement,
  /// and erased in the grid decoding (CodeReader::MaskOccluders).
  bool mask_occluders = true;
  /// Grid decoding knows the mark's payload (common/mark/payload.h): a grid
  /// that does not decode as read is tried under the payload forms' stream
  /// hypotheses (QrDecodeOptions::assumed_byte_counts), then with only
  /// `min_spare_with_payload_check` check symbols left unused, kept only if the
  /// text is a valid payload (QrDecodeOptions::accept_text).
  bool payload_aware_decoding = true;
  int min_spare_with_payload_check = 1;
  /// Grid decoding that failed in every way above is retried once on a second
  /// grid hypothesis: each QR finder pattern matched at whole-module offsets
  /// (-1..1 modules in each axis) around where the homography puts it; if one
  /// fits better elsewhere by at least `finder_shift_min_gain` of the pattern's
  /// full correlation (81 modules at one full contrast each), the homography
  /// is corrected by the affine map taking the finders there and the grid is
  /// resampled and decoded (and, when it reads, refined again from there).
  /// Cost only on failed decodings: the match (~2,200 samples) and at most one
  /// more sampling and decoding.
  bool finder_shift_hypothesis = true;
  double finder_shift_min_gain = 0.1;
  /// ... and then on the grid equalised for the blur (a blurred code at a
  /// steep tilt smears each module into its neighbours): the spread measured
  /// on the code's own fixed patterns and decisions, the data modules solved
  /// for (CodeReader::EqualisedGrid in the .cc). Cost only on failed grids.
  bool equalise_blur = true;
  /// Below this contrast (grey levels between the patch's dark and light
  /// percentiles) the disc holds no code worth decoding.
  double min_patch_contrast = 25;

  /// Orientation: minimum agreement of the sampled module grid with the QR's
  /// fixed patterns (finders, separators, timing) or the tag's bits.
  double min_orientation_agreement = 0.82;

  bool refine = true;         // Gauss-Newton homography refinement (step 4)
  int refine_iterations = 6;  // per stage (two stages: coarse, fine)
  /// Edge samples of the fine stage (evenly thinned above this). The cost is
  /// linear in it. Measured (tests/perception/decoder_benchmark.cc, 300
  /// scenes): 1000 instead of 1500 moves the median point error from 0.030 to
  /// 0.032 px (code corners 0.047 -> 0.053) and brings the first-sighting frame
  /// from 2.87 to 2.72 ms thread CPU (loads 6-8 and 4-5); 600 (0.039 px) makes
  /// single corners miss the 0.2 px of code_reader_test.
  int refine_max_samples = 1000;
  /// The same for the coarse stage, which only has to bring the fit into the
  /// fine stage's basin (its precision is not kept).
  int refine_coarse_max_samples = 500;
  /// Refinement is rejected (points then come from the ring's rectification)
  /// if it moves a code corner farther than this many modules.
  double max_refine_shift_modules = 1.5;

  /// Module-centre points: every `module_grid_stride`-th row and column, plus
  /// the last; 0 = none.
  int module_grid_stride = 4;

  /// The reference's way (docs/method.md §5), optional: corners (cv::goodFeaturesToTrack)
  /// inside the inner ellipse, with id ID_UNORDERED, for matching by RANSAC.
  bool unordered_corners = false;
  int max_unordered_corners = 40;
  double unordered_quality = 0.02;

  /// AprilTag id -> payload (borrowed; may be null: tags then decode to an id
  /// with no payload).
  const TagRegistry* registry = nullptr;
};

/// lcmtypes/mark_point_t.lcm ids.
inline constexpr int kPointIdCodeCorner = 0;
inline constexpr int kPointIdFinderCenter = 10;
inline constexpr int kPointIdModuleGrid = 100;
inline constexpr int kPointIdUnordered = -1;

struct MarkPoint {
  int id = kPointIdUnordered;
  cv::Point2d px;       // image, sub-pixel (pixel centres at integers)
  cv::Point2d mark_d;   // on the printed mark, units of D (see the file comment)
  cv::Point2d mark_mm;  // D * mark_d when D is known, else (0, 0)
};

enum class CodeReadStatus {
  kDecoded,   // a code was decoded (and located, if `located`)
  kNoCode,    // the disc holds nothing like a code (too little contrast)
  kFailed,    // something code-like is there but did not decode
  kBadInput,  // empty/wrong-type image or an unusable ring geometry
};
const char* CodeReadStatusName(CodeReadStatus s);

struct CodeReading {
  CodeReadStatus status = CodeReadStatus::kBadInput;
  CodeType type = CodeType::kNone;
  std::string text;       // QR text, or the registry payload of a tag
  bool has_text = false;  // false for an unregistered tag
  int apriltag_id = -1;
  int modules = 0;  // module grid side (21, 25, ...; 8 for tag36h11)
  /// Located: the printed orientation was found and image_H_mark is valid.
  bool located = false;
  bool refined = false;  // the sub-pixel refinement converged and was kept
  double orientation_agreement = 0;
  /// Mark plane (units of D, x right, y down, as printed) -> image pixels.
  cv::Matx33d image_H_mark = cv::Matx33d::eye();
  std::vector<MarkPoint> points;
};

/// What a caller already knows about a ring's code (from an earlier frame): the
/// reader then skips decoding and only checks the grid matches and locates it.
struct KnownCode {
  CodeType type = CodeType::kNone;
  std::string text;
  bool has_text = false;
  int apriltag_id = -1;
  cv::Mat modules;  // CV_8U, 1 = dark
  /// No code known, but full decoding failed here recently: try only the cheap
  /// grid decoding (type stays kNone).
  bool failed_recently = false;
};

/// Step 1: the homography from the mark plane (units of D, ring centre at the
/// origin, y down) to the image, up to a rotation about the centre, from the
/// ring's outer ellipse and the image of its centre. Orientation-preserving
/// (a mark seen from its printed side). Returns false for a degenerate geometry.
bool RingRectification(const RingDetection& ring, cv::Matx33d* image_H_disc);

class CodeReader {
 public:
  explicit CodeReader(const CodeReaderConfig& config = CodeReaderConfig());
  ~CodeReader();
  CodeReader(const CodeReader&) = delete;
  CodeReader& operator=(const CodeReader&) = delete;

  const CodeReaderConfig& config() const { return config_; }

  /// Decodes and locates the code of `ring` in `bgr` (CV_8UC3). If `known` is
  /// given, decoding is skipped when the sampled grid matches known->modules
  /// (then status kDecoded with the known text); otherwise it decodes. Never
  /// throws.
  CodeReadStatus Read(const cv::Mat& bgr, const RingDetection& ring, CodeReading* out,
                      const KnownCode* known = nullptr);

  /// The module grid used for the last located code (for a caller's cache).
  const cv::Mat& last_modules() const { return modules_; }

  /// The last rectified patch (CV_8U, patch_side_px square), for debugging.
  const cv::Mat& last_patch() const { return patch_; }

  /// The last grid decoding's sampled modules (CV_8U, 1 = dark) and their
  /// reliabilities (CV_32F, 0 = erasure candidate), in the orientation the fixed
  /// patterns chose, and the image_H_mark they were sampled through; for
  /// diagnostics (tests/perception/decoder_benchmark.cc --failures).
  const cv::Mat& last_grid_values() const { return grid_values_; }
  const cv::Mat& last_grid_reliability() const { return grid_reliability_; }
  const cv::Matx33d& last_grid_image_H_mark() const { return grid_image_H_mark_; }
  /// Whether the last Read found occluder pixels over the disc (MaskOccluders).
  bool last_had_occluder() const { return has_occluder_; }

 private:
  struct Decoders;
  bool DecodePatch(QrDecoder decoder, std::string* text);
  bool MaskOccluders(double max_chroma, int white);
  void SampleGrid(int modules, const cv::Matx33d& roi_H_mark, double dark, double light);
  bool FinderCorrection(int modules, const cv::Matx33d& roi_H_mark, double dark, double light,
                        cv::Matx33d* corrected) const;
  bool EqualisedGrid(int modules, const cv::Matx33d& roi_H_mark, double dark, double light);
  bool DecodeGrid(int modules, cv::Matx33d* roi_H_mark, double dark, double light,
                  std::string* text, bool* upright, bool* relocated);
  bool Refine(int modules, cv::Matx33d* roi_H_mark, double* dark, double* light);
  bool DecodeAprilTag(int* id);
  void CentreOnCode(double threshold);
  bool OrientOnce(CodeType type, const cv::Mat* expected, int* modules, int* quarter,
                  double* agreement);
  bool Orient(CodeType type, const cv::Mat* expected, int* modules, int* quarter,
              double* agreement);
  void MakePoints(CodeType type, int modules, const cv::Matx33d& image_H_mark,
                  const cv::Size& image_size, std::vector<MarkPoint>* points) const;

  CodeReaderConfig config_;
  std::unique_ptr<Decoders> decoders_;
  // Scratch, reused across calls.
  cv::Mat colour_roi_;  // a view into the last image read (shares its buffer)
  cv::Mat grid_values_, grid_reliability_;
  cv::Matx33d grid_image_H_mark_ = cv::Matx33d::eye();
  // Occluders over the disc (see MaskOccluders): ROI-sized masks.
  cv::Mat occluder_roi_;
  std::vector<std::array<int, 2>> span_;  // per ROI row: [x0, x1) inside the disc
  bool has_occluder_ = false;
  std::vector<uchar> sample_occluded_;
  std::vector<std::array<int, 2>> patch_spans_;  // per patch row: [c0, c1) inside the white disc
  cv::Mat grey_roi_, blurred_roi_, patch_, patch_radius2_, grid_, modules_, template_,
      template_blur_;
  cv::Rect roi_;
  cv::Matx33d image_H_disc_, roi_H_disc_;
  cv::Matx33d centred_H_;  // roi_H_disc_ corrected by CentreOnCode
  bool has_centred_H_ = false;
  double theta_ = 0;         // code axis angle in the disc frame, modulo 90 degrees
  double qr_agreement_ = 0;  // of the last QR orientation
  std::vector<float> samples_, sorted_;
  std::vector<int> profile_u_, profile_v_;
  // Orient: per known module its sample index for each quarter turn, and its value.
  std::vector<std::array<int, 5>> known_scratch_;
  std::vector<cv::Point2f> corners_;
};

}  // namespace vsgrasp
