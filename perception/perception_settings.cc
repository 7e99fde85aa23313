#include "perception/perception_settings.h"

#include <utility>
#include <vector>

namespace vsgrasp {
namespace {

using settings::Range;
using settings::SettingsError;
using settings::SettingsTable;

// The chromaticity model as {mean: [r, g], covariance: [[a, b], [b, c]]}; the
// covariance must be symmetric positive definite (the Mahalanobis test inverts it).
void ReadColour(const settings::Tree& v, RingDetectorConfig* c, const std::string& path) {
  using T = SettingsTable<RingDetectorConfig>;
  if (!v.is_object())
    throw SettingsError(path + ": expected {mean: [r, g], covariance: [[..], [..]]}");
  RingColourModel m = c->colour;
  for (auto it = v.begin(); it != v.end(); ++it) {
    const std::string p = path + "." + it.key();
    if (it.key() == "mean") {
      if (!it->is_array() || it->size() != 2) throw SettingsError(p + ": expected [r, g]");
      for (int i = 0; i < 2; ++i)
        m.mean[i] = T::ReadNumber((*it)[i], {0, 1}, p + "[" + std::to_string(i) + "]");
    } else if (it.key() == "covariance") {
      if (!it->is_array() || it->size() != 2 || !(*it)[0].is_array() || (*it)[0].size() != 2 ||
          !(*it)[1].is_array() || (*it)[1].size() != 2) {
        throw SettingsError(p + ": expected [[a, b], [b, c]]");
      }
      for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) {
          m.covariance(i, j) = T::ReadNumber(
              (*it)[i][j], {-1, 1}, p + "[" + std::to_string(i) + "][" + std::to_string(j) + "]");
        }
      }
      const cv::Matx22d& S = m.covariance;
      if (S(0, 1) != S(1, 0) || !(S(0, 0) > 0) || !(S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0) > 0)) {
        throw SettingsError(p + ": must be symmetric positive definite");
      }
    } else {
      throw SettingsError(p + ": unknown setting (known here: mean, covariance)");
    }
  }
  c->colour = m;
}

settings::Tree WriteColour(const RingDetectorConfig& c) {
  const cv::Matx22d& S = c.colour.covariance;
  return {{"mean", {c.colour.mean[0], c.colour.mean[1]}},
          {"covariance", {{S(0, 0), S(0, 1)}, {S(1, 0), S(1, 1)}}}};
}

SettingsTable<RingDetectorConfig> RingSettings() {
  using C = RingDetectorConfig;
  SettingsTable<C> t;
  t.Custom("colour", ReadColour, WriteColour, "",
           "Gaussian model of the ring's chromaticity (r, g) = (R, G) / (R + G + B)");
  t.Number("max_mahalanobis", &C::max_mahalanobis, {0.5, 20}, "sigma",
           "colour threshold: a pixel within this Mahalanobis distance is ring colour");
  t.Integer("min_intensity_sum", &C::min_intensity_sum, {0, 765}, "grey levels",
            "R+G+B below this is never ring (chromaticity is noise in the dark)");
  t.Flag("coarse_to_fine_segmentation", &C::coarse_to_fine_segmentation,
         "test a quarter of the pixels first, then full resolution around what it found");
  t.Integer("min_component_area_px", &C::min_component_area_px, {1, 1 << 22}, "px",
            "smaller blue blobs are ignored");
  t.Number("min_outer_semi_minor_px", &C::min_outer_semi_minor_px, {1, 10000}, "px",
           "smaller rings are ignored");
  t.Integer("max_candidates", &C::max_candidates, {1, 4096}, "",
            "largest components examined per frame");
  t.Number("min_bounding_box_fill", &C::min_bounding_box_fill, {0, 1}, "",
           "component area / its bounding box area, lower bound");
  t.Number("max_bounding_box_fill", &C::max_bounding_box_fill, {0, 1}, "", "... upper bound");
  t.Integer("max_marks", &C::max_marks, {1, 1024}, "", "rings reported per frame at most");
  t.Number("expected_radius_ratio", &C::expected_radius_ratio, {0.05, 0.99}, "",
           "inner / outer diameter of the printed ring (the mark's geometry)");
  t.Number("max_radius_ratio_error", &C::max_radius_ratio_error, {0, 1}, "",
           "measured ratio's tolerance");
  t.Number("max_concentricity", &C::max_concentricity, {0, 10}, "",
           "centre offset of the two ellipses, relative to the inner semi-minor axis");
  t.Number("min_fill_ratio", &C::min_fill_ratio, {0, 10}, "",
           "m00 / area between the ellipses, lower bound (occlusion lowers it)");
  t.Number("max_fill_ratio", &C::max_fill_ratio, {0, 10}, "", "... upper bound");
  t.Number("max_fit_rms_px", &C::max_fit_rms_px, {0, 100}, "px",
           "ellipse fit residual (plus 2 % of the semi-minor axis)");
  t.Integer("min_outer_coverage_bins", &C::min_outer_coverage_bins, {0, 16}, "of 16",
            "angular sectors the outer boundary must cover");
  t.Integer("min_inner_coverage_bins", &C::min_inner_coverage_bins, {0, 16}, "of 16",
            "... the inner boundary");
  t.Number("min_hole_brightness_ratio", &C::min_hole_brightness_ratio, {0, 100}, "",
           "bright part of the hole vs the ring");
  t.Number("max_hole_blue_fraction", &C::max_hole_blue_fraction, {0, 1}, "",
           "fraction of the hole that may be ring colour");
  t.Number("boundary_offset_px", &C::boundary_offset_px, {0, 5}, "px",
           "from the boundary pixels' centres to the edge");
  return t;
}

void ReadDecoders(const settings::Tree& v, CodeReaderConfig* c, const std::string& path) {
  static const std::vector<std::pair<std::string, QrDecoder>> kNames = {
      {"grid", QrDecoder::kGrid},
      {"wechat", QrDecoder::kWeChat},
      {"zbar", QrDecoder::kZbar},
      {"wechat+zbar", QrDecoder::kWeChatThenZbar}};
  if (!v.is_array())
    throw SettingsError(path + ": expected a list of grid | wechat | zbar | wechat+zbar");
  std::vector<QrDecoder> decoders;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string p = path + "[" + std::to_string(i) + "]";
    bool found = false;
    for (const auto& n : kNames) {
      if (v[i].is_string() && v[i].get<std::string>() == n.first) {
        decoders.push_back(n.second);
        found = true;
      }
    }
    if (!found) {
      throw SettingsError(p + ": expected one of grid | wechat | zbar | wechat+zbar, got " +
                          SettingsTable<CodeReaderConfig>::Shown(v[i]));
    }
  }
  c->qr_decoders = decoders;
}

settings::Tree WriteDecoders(const CodeReaderConfig& c) {
  settings::Tree out = settings::Tree::array();
  for (QrDecoder d : c.qr_decoders) out.push_back(QrDecoderName(d));
  return out;
}

SettingsTable<CodeReaderConfig> CodeSettings() {
  using C = CodeReaderConfig;
  SettingsTable<C> t;
  t.Flag("read_qr", &C::read_qr, "decode QR codes");
  t.Flag("read_apriltag", &C::read_apriltag, "decode tag36h11 tags when no QR is decoded");
  t.Number("qr_agreement_not_tag", &C::qr_agreement_not_tag, {0, 1}, "",
           "QR fixed patterns matched at least this well: not a tag");
  t.Number("min_tag_border_agreement", &C::min_tag_border_agreement, {0, 1}, "",
           "fraction of a tag's border modules that must be dark");
  t.Custom("qr_decoders", ReadDecoders, WriteDecoders, "",
           "decoders tried in order until one reads the code");
  t.Integer("patch_side_px", &C::patch_side_px, {16, 2048}, "px",
            "side of the rectified patch covering the inner disc");
  t.Number("grid_max_chroma", &C::grid_max_chroma, {0, 1}, "of the contrast",
           "a module more coloured than this is taken as covered (an erasure)");
  t.Flag("mask_occluders", &C::mask_occluders, "mask pixels neither ink nor paper colour");
  t.Flag("payload_aware_decoding", &C::payload_aware_decoding,
         "try the payload's stream hypotheses on a grid that does not decode");
  t.Integer("min_spare_with_payload_check", &C::min_spare_with_payload_check, {0, 30}, "",
            "check symbols left unused when the payload grammar checks the text");
  t.Flag("finder_shift_hypothesis", &C::finder_shift_hypothesis,
         "retry a failed grid with the finder patterns matched a module off");
  t.Number("finder_shift_min_gain", &C::finder_shift_min_gain, {0, 1}, "",
           "... when that fits better by this fraction of a pattern's correlation");
  t.Flag("equalise_blur", &C::equalise_blur, "retry a failed grid equalised for the blur");
  t.Number("min_patch_contrast", &C::min_patch_contrast, {0, 255}, "grey levels",
           "below this the disc holds no code worth decoding");
  t.Number("min_orientation_agreement", &C::min_orientation_agreement, {0, 1}, "",
           "agreement with the code's fixed patterns that orients it");
  t.Flag("refine", &C::refine, "Gauss-Newton refinement of the mark's homography");
  t.Integer("refine_iterations", &C::refine_iterations, {0, 100}, "per stage",
            "refinement iterations");
  t.Integer("refine_max_samples", &C::refine_max_samples, {10, 1 << 20}, "",
            "edge samples of the fine stage");
  t.Integer("refine_coarse_max_samples", &C::refine_coarse_max_samples, {10, 1 << 20}, "",
            "edge samples of the coarse stage");
  t.Number("max_refine_shift_modules", &C::max_refine_shift_modules, {0, 100}, "modules",
           "a refinement moving a code corner farther is rejected");
  t.Integer("module_grid_stride", &C::module_grid_stride, {0, 177}, "modules",
            "module-centre points every this many rows and columns (0: none)");
  t.Flag("unordered_corners", &C::unordered_corners,
         "also publish corners inside the disc for RANSAC matching (the reference's way)");
  t.Integer("max_unordered_corners", &C::max_unordered_corners, {0, 10000}, "",
            "... at most this many");
  t.Number("unordered_quality", &C::unordered_quality, {0, 1}, "",
           "... cv::goodFeaturesToTrack's quality level");
  return t;
}

}  // namespace

settings::SettingsTable<MarkDetectorConfig> MarkDetectorSettings() {
  using C = MarkDetectorConfig;
  SettingsTable<C> t;
  t.Section("ring", &C::ring, RingSettings(), "the ring detector (ring_detector.h)");
  t.Section("code", &C::code, CodeSettings(), "the code reader (code_reader.h)");
  t.Flag("read_codes", &C::read_codes, "read codes (false: rings only)");
  t.Flag("cache_codes", &C::cache_codes, "reuse a tracked ring's decoded code");
  t.Number("cache_max_shift", &C::cache_max_shift, {0, 10}, "of the outer semi-major axis",
           "a ring moved more than this between frames is decoded again");
  t.Number("cache_max_size_change", &C::cache_max_size_change, {0, 10}, "relative",
           "... or whose size changed more than this");
  t.Integer("failed_retry_frames", &C::failed_retry_frames, {1, 100000}, "frames",
            "a code that failed is retried with every decoder only this often");
  t.Number("occluded_fill_ratio", &C::occluded_fill_ratio, {0, 10}, "",
           "below this fill ratio a ring is flagged occluded");
  return t;
}

std::string MarkDetectorSettingsYaml(const MarkDetectorConfig& config) {
  const SettingsTable<MarkDetectorConfig> table = MarkDetectorSettings();
  return settings::ToYaml(table.Write(config), table.Docs(),
                          "vsgrasp-perception settings (perception/perception_settings.h)");
}

}  // namespace vsgrasp
