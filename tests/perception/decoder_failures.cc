// Why marks >= 125 px fail to decode (the target is 98 %): for each such
// mark of the decoder benchmark's scenes (tests/perception/decoder_benchmark.cc,
// same seeds) that the default CodeReader does not read, one line with the
// scene's conditions and what the grid decoding saw against the truth:
//   - the reader's grid (as sampled through its own homography) against the
//     mark's true modules: wrong modules, codewords with a wrong module that
//     were erasure candidates (reliability < 0.35) and that were not (errors);
//   - the same grid sampled through the true homography (is it the geometry or
//     the damage?), and whether that one decodes;
//   - the largest code-corner distance (px) between the reader's homography and
//     the truth.
//
//   build/benchmarks/decoder_failures [scenes=300] [first_seed=7000]

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "common/mark/mark.h"
#include "perception/code_reader.h"
#include "perception/mark_detector.h"
#include "perception/qr_decode.h"
#include "perception/ring_detector.h"
#include "tests/perception/detector_evaluation.h"
#include "tests/perception/qr_codeword_map.h"
#include "tests/perception/scene_generator.h"

namespace {

using namespace vsgrasp;
using vsgrasp::test::CodewordMap21;

cv::Point2d Apply(const cv::Matx33d& H, double x, double y) {
  const cv::Vec3d p = H * cv::Vec3d(x, y, 1);
  return {p[0] / p[2], p[1] / p[2]};
}

struct GridStats {
  int wrong_modules = 0, erased_cw = 0, wrong_cw_erased = 0, wrong_cw_not_erased = 0;
};

GridStats Compare(const cv::Mat& values, const cv::Mat& rel, const cv::Mat& truth,
                  const cv::Mat& cw_map) {
  GridStats s;
  std::vector<int> wrong(26, 0), erased(26, 0);
  for (int r = 0; r < 21; ++r)
    for (int c = 0; c < 21; ++c) {
      const bool w = (values.at<uchar>(r, c) != 0) != (truth.at<uchar>(r, c) != 0);
      s.wrong_modules += w;
      const int k = cw_map.at<int>(r, c);
      if (k < 0) continue;
      wrong[k] |= w;
      erased[k] |= rel.at<float>(r, c) < 0.35f;
    }
  for (int k = 0; k < 26; ++k) {
    s.erased_cw += erased[k];
    s.wrong_cw_erased += wrong[k] && erased[k];
    s.wrong_cw_not_erased += wrong[k] && !erased[k];
  }
  return s;
}

// The grid sampled through image_H_mark as CodeReader::DecodeGrid does (mean of
// five samples, threshold midway between the 5th/95th percentiles of the code
// square, chroma erasures).
void SampleGrid(const cv::Mat& bgr, const cv::Matx33d& image_H_mark, cv::Mat* values,
                cv::Mat* rel) {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const int N = 21;
  const double half = 0.25, m = 2 * half / N, d = 0.2 * m;
  std::vector<double> v(N * N);
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) {
      double sum = 0;
      const double x = -half + (c + 0.5) * m, y = -half + (r + 0.5) * m;
      const double offs[5][2] = {{0, 0}, {d, 0}, {-d, 0}, {0, d}, {0, -d}};
      for (const auto& o : offs) {
        const cv::Point2d p = Apply(image_H_mark, x + o[0], y + o[1]);
        const int px = std::clamp(int(std::lround(p.x)), 0, grey.cols - 1);
        const int py = std::clamp(int(std::lround(p.y)), 0, grey.rows - 1);
        sum += grey.at<uchar>(py, px);
      }
      v[r * N + c] = sum / 5;
    }
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  const double dark = sorted[size_t(0.05 * sorted.size())],
               light = sorted[size_t(0.95 * sorted.size())];
  const double thr = 0.5 * (dark + light), hc = std::max(1.0, 0.5 * (light - dark));
  values->create(N, N, CV_8U);
  rel->create(N, N, CV_32F);
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) {
      values->at<uchar>(r, c) = v[r * N + c] < thr;
      float q = float(std::min(1.0, std::abs(v[r * N + c] - thr) / hc));
      const cv::Point2d p = Apply(image_H_mark, -half + (c + 0.5) * m, -half + (r + 0.5) * m);
      const int px = std::clamp(int(std::lround(p.x)), 0, bgr.cols - 1);
      const int py = std::clamp(int(std::lround(p.y)), 0, bgr.rows - 1);
      const cv::Vec3b b = bgr.at<cv::Vec3b>(py, px);
      const int chroma = std::max({b[0], b[1], b[2]}) - std::min({b[0], b[1], b[2]});
      if (chroma > 0.3 * 2 * hc) q = 0;
      rel->at<float>(r, c) = q;
    }
}

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(1);
  const int n = argc > 1 ? std::atoi(argv[1]) : 300;
  const int first_seed = argc > 2 ? std::atoi(argv[2]) : 7000;
  const std::string dump_dir = argc > 3 ? argv[3] : "";  // crops of the failures, if given
  if (argc > 4) {
    // Profiling mode (e.g. under callgrind): only MarkDetector::Detect, every
    // ring decoded, with the reader's defaults ("default") or without the
    // occluder mask and payload-aware decoding ("plain").
    MarkDetectorConfig c;
    c.cache_codes = false;
    if (std::string(argv[4]) == "plain") {
      c.code.mask_occluders = false;
      c.code.payload_aware_decoding = false;
    }
    MarkDetector detector(c);
    std::vector<MarkDetection> marks;
    size_t found = 0;
    for (int i = 0; i < n; ++i) {
      const test::Scene s = test::GenerateScene(test::SceneOptions(), first_seed + i);
      detector.Detect(s.image, &marks);
      found += marks.size();
    }
    std::printf("%zu marks\n", found);
    return 0;
  }
  RingDetector ring_detector;
  CodeReaderConfig config;
  config.read_apriltag = false;
  config.module_grid_stride = 0;
  CodeReader reader(config);
  const cv::Mat cw_map = CodewordMap21();
  std::vector<RingDetection> rings;
  CodeReading reading;
  int large = 0, failed = 0, masked_clear = 0, clear = 0, masked_covered = 0;
  std::printf(
      "seed D_px tilt_deg blur noise jpeg ring_occ code_occ status | reader grid: wrong_mod "
      "erased_cw "
      "wrong_cw_erased wrong_cw_not_erased corner_err_px | true-H grid: wrong_mod erased_cw "
      "wrong_erased "
      "wrong_not_erased decodes\n");
  for (int i = 0; i < n; ++i) {
    const test::Scene s = test::GenerateScene(test::SceneOptions(), first_seed + i);
    ring_detector.Detect(s.image, &rings);
    for (const test::SceneMark& m : s.marks) {
      if (m.border_cut || m.apparent_diameter_px < 125) continue;
      ++large;
      const int ri = test::MatchRing(m, rings);
      const CodeReadStatus st =
          ri >= 0 ? reader.Read(s.image, rings[ri], &reading) : CodeReadStatus::kBadInput;
      if (ri >= 0) {
        const bool code_clear = m.code_occluded_fraction == 0;
        masked_clear += code_clear && reader.last_had_occluder();
        clear += code_clear;
        masked_covered += !code_clear && reader.last_had_occluder();
      }
      if (st == CodeReadStatus::kDecoded && reading.text == m.payload_text) continue;
      ++failed;
      cv::Matx33d true_H;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          true_H(r, c) = m.image_H_plane(r, c) * (c < 2 ? m.diameter_mm : 1.0);
      const cv::Mat truth = QrModules(m.payload_text);
      std::printf("%d %.0f %.0f %.2f %.1f %d %.3f %.3f %s |", first_seed + i,
                  m.apparent_diameter_px, m.tilt_rad * 180 / M_PI, s.blur_sigma, s.noise_sigma,
                  s.jpeg_quality, m.occluded_fraction, m.code_occluded_fraction,
                  ri < 0 ? "no_ring" : CodeReadStatusName(st));
      if (ri >= 0 && reader.last_grid_values().rows == 21) {
        const GridStats g =
            Compare(reader.last_grid_values(), reader.last_grid_reliability(), truth, cw_map);
        double corner = 0;
        for (int k = 0; k < 4; ++k) {
          const double x = (k == 1 || k == 2) ? 0.25 : -0.25, y = k >= 2 ? 0.25 : -0.25;
          const cv::Point2d a = Apply(reader.last_grid_image_H_mark(), x, y),
                            b = Apply(true_H, x, y);
          corner = std::max(corner, std::hypot(a.x - b.x, a.y - b.y));
        }
        std::printf(" %d %d %d %d %.2f |", g.wrong_modules, g.erased_cw, g.wrong_cw_erased,
                    g.wrong_cw_not_erased, corner);
      } else {
        std::printf(" (no grid) |");
      }
      if (!dump_dir.empty()) {
        // Truth in green, the detected ring in red, 4x enlarged.
        const double r = 0.6 * m.apparent_diameter_px;
        const cv::Rect box =
            cv::Rect(int(m.center_px.x - r), int(m.center_px.y - r), int(2 * r), int(2 * r)) &
            cv::Rect(0, 0, s.image.cols, s.image.rows);
        cv::Mat crop;
        const double k = 3;
        cv::resize(s.image(box), crop, cv::Size(), k, k, cv::INTER_NEAREST);
        auto draw = [&](const Ellipse& e, const cv::Scalar& colour) {
          Ellipse f = e;
          f.center = (f.center - cv::Point2d(box.x - 0.5, box.y - 0.5)) * k;
          f.semi_major *= k;
          f.semi_minor *= k;
          cv::ellipse(crop, RotatedRectFromEllipse(f), colour, 1, cv::LINE_AA);
        };
        draw(m.outer, {0, 255, 0});
        draw(m.inner, {0, 255, 0});
        if (ri >= 0) {
          draw(rings[ri].outer, {0, 0, 255});
          draw(rings[ri].inner, {0, 0, 255});
        }
        cv::imwrite(dump_dir + "/fail_" + std::to_string(first_seed + i) + ".png", crop);
      }
      cv::Mat v, rel;
      SampleGrid(s.image, true_H, &v, &rel);
      const GridStats g = Compare(v, rel, truth, cw_map);
      const QrDecodeResult dr = DecodeQrModules(v, rel);
      std::printf(" %d %d %d %d %s\n", g.wrong_modules, g.erased_cw, g.wrong_cw_erased,
                  g.wrong_cw_not_erased,
                  dr.ok ? (dr.text == m.payload_text ? "yes" : "WRONG") : dr.error.c_str());
    }
  }
  {
    // Thread CPU per Read, four configurations interleaved per mark (all marks
    // whose ring is found): mask x payload-aware decoding.
    auto cpu_ms = []() {
      timespec ts;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
    };
    std::vector<std::unique_ptr<CodeReader>> variants;
    for (int v = 0; v < 4; ++v) {
      CodeReaderConfig c = config;
      c.mask_occluders = v & 1;
      c.payload_aware_decoding = v & 2;
      variants.push_back(std::make_unique<CodeReader>(c));
    }
    std::vector<double> sums(4, 0.0);
    std::vector<std::vector<double>> per(4);
    int ring_count = 0, masked_rings = 0;
    for (int i = 0; i < n; ++i) {
      const test::Scene s = test::GenerateScene(test::SceneOptions(), first_seed + i);
      ring_detector.Detect(s.image, &rings);
      for (const RingDetection& ring : rings) {
        ++ring_count;
        for (int k = 0; k < 4; ++k) {
          const int v = (k + ring_count) % 4;  // the order rotated: no variant always first
          const double c0 = cpu_ms();
          variants[size_t(v)]->Read(s.image, ring, &reading);
          per[size_t(v)].push_back(cpu_ms() - c0);
          if (v == 1) masked_rings += variants[1]->last_had_occluder();
          sums[size_t(v)] += per[size_t(v)].back();
        }
      }
    }
    {
      // DecodeQrModules alone on the grids the default reader failed on.
      QrDecodeOptions aware;
      aware.assumed_byte_counts = {15, 23};
      aware.accept_text = [](const std::string& t) { return t.size() >= 15; };
      double t_plain = 0, t_aware = 0;
      int grids = 0;
      for (int i = 0; i < n; ++i) {
        const test::Scene s = test::GenerateScene(test::SceneOptions(), first_seed + i);
        ring_detector.Detect(s.image, &rings);
        for (const RingDetection& ring : rings) {
          if (reader.Read(s.image, ring, &reading) == CodeReadStatus::kDecoded) continue;
          if (reader.last_grid_values().empty()) continue;
          ++grids;
          double c0 = cpu_ms();
          for (int k = 0; k < 20; ++k)
            DecodeQrModules(reader.last_grid_values(), reader.last_grid_reliability());
          t_plain += cpu_ms() - c0;
          c0 = cpu_ms();
          for (int k = 0; k < 20; ++k)
            DecodeQrModules(reader.last_grid_values(), reader.last_grid_reliability(), aware);
          t_aware += cpu_ms() - c0;
        }
      }
      std::printf(
          "DecodeQrModules on %d failed grids: %.4f ms plain, %.4f ms payload-aware (mean)\n",
          grids, t_plain / 20 / grids, t_aware / 20 / grids);
    }
    std::printf("occluder mask found on %d of %d rings\n", masked_rings, ring_count);
    const char* names[4] = {"plain", "mask", "payload-aware", "mask + payload-aware"};
    for (int v = 0; v < 4; ++v) {
      std::vector<double> x = per[size_t(v)];
      std::sort(x.begin(), x.end());
      std::printf("Read thread CPU, %s: median %.3f ms, mean %.3f ms (%zu rings)\n", names[v],
                  x[x.size() / 2], sums[size_t(v)] / x.size(), x.size());
    }
  }
  std::printf(
      "\noccluder mask found: %d of %d codes clear of the occluder, %d of %d covered ones\n",
      masked_clear, clear, masked_covered, large - clear);
  std::printf("%d of %d marks >= 125 px not read (%.1f %% read)\n", failed, large,
              100.0 * (large - failed) / large);
  return 0;
}
