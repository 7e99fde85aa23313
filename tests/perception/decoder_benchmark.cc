// Decoder comparison: on the same generated 640x480 frames, in one
// run, the payload decode rate by apparent ring diameter and the time of
//   - ROI-rectified decoding (perception/code_reader.h) with WeChatQRCode, with
//     zbar, and with WeChat then zbar,
//   - whole-image WeChatQRCode and whole-image zbar (what a user would otherwise
//     pick; Debian's cv::QRCodeDetector cannot decode, see PLATFORM.md),
// with the ratios; then the point accuracy of the located codes against the
// scene's ground truth, and the full MarkDetector per-frame time.
//
//   build/benchmarks/decoder_benchmark [scenes=300] [first_seed=7000]
//
// A mark counts in its bin if it is wholly in the image (not border-cut); the
// ROI decoders need the ring detector to find it first, so a missed ring is a
// failed decode for them. Times: steady clock, one thread, one run each
// (generation is not timed).

#include <zbar.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/wechat_qrcode.hpp>
#include <set>
#include <string>
#include <vector>

#include "perception/code_reader.h"
#include "perception/mark_detector.h"
#include "perception/ring_detector.h"
#include "tests/perception/detector_evaluation.h"
#include "tests/perception/scene_generator.h"

namespace {

using namespace vsgrasp;
using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
// CPU time of this thread: less disturbed than wall time on a shared machine.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const size_t k = std::min(v.size() - 1, size_t(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

int Bin(double d) { return d < 60 ? 0 : (d < 125 ? 1 : 2); }

// Occlusion classes: no occluder; an occluder on the ring that leaves the QR
// symbol's square clear; one covering up to 5 %, 5-15 %, over 15 % of it.
constexpr int kOcclusionClasses = 5;
const char* const kOcclusionClassNames[kOcclusionClasses] = {
    "no occluder", "ring occluded, code clear", "code covered <= 5 %", "code covered 5-15 %",
    "code covered > 15 %"};
int OcclusionClass(const test::SceneMark& m) {
  if (m.occluded_fraction == 0 && m.code_occluded_fraction == 0) return 0;
  if (m.code_occluded_fraction == 0) return 1;
  if (m.code_occluded_fraction <= 0.05) return 2;
  return m.code_occluded_fraction <= 0.15 ? 3 : 4;
}

struct Method {
  explicit Method(std::string n) : name(std::move(n)) {}
  std::string name;
  int decoded[3] = {0, 0, 0};
  int decoded_clear[3] = {0, 0, 0};        // marks with no occluder
  int decoded_split[5] = {0, 0, 0, 0, 0};  // marks >= 125 px by OcclusionClass
  int wrong = 0;                           // decoded text that is not the mark's payload
  std::vector<double> ms;                  // per mark (ROI) or per frame (whole image)
};

}  // namespace

int main(int argc, char** argv) {
  // One core, as the timing targets are stated: OpenCV would otherwise spread the
  // ROI-sized warps and blurs over worker threads that the thread CPU time
  // below does not see.
  cv::setNumThreads(1);
  const int n = argc > 1 ? std::atoi(argv[1]) : 300;
  const int first_seed = argc > 2 ? std::atoi(argv[2]) : 7000;
  std::vector<test::Scene> scenes;
  for (int i = 0; i < n; ++i)
    scenes.push_back(test::GenerateScene(test::SceneOptions(), first_seed + i));

  RingDetector ring_detector;
  constexpr int kWholeWechat = 7, kWholeZbar = 8, kRoi = 7;
  const std::vector<std::vector<QrDecoder>> roi_decoders = {
      {QrDecoder::kGrid},
      {QrDecoder::kZbar},
      {QrDecoder::kWeChat},
      CodeReaderConfig().qr_decoders,
      {QrDecoder::kGrid, QrDecoder::kZbar, QrDecoder::kWeChat}};
  std::vector<std::unique_ptr<CodeReader>> readers;
  std::vector<Method> methods;
  for (const std::vector<QrDecoder>& d : roi_decoders) {
    CodeReaderConfig c;
    c.qr_decoders = d;
    c.read_apriltag = false;
    c.module_grid_stride = 0;
    readers.push_back(std::make_unique<CodeReader>(c));
    std::string name = "ROI-rectified ";
    for (size_t i = 0; i < d.size(); ++i) name += std::string(i ? "+" : "") + QrDecoderName(d[i]);
    if (d == CodeReaderConfig().qr_decoders) name += " (default)";
    methods.emplace_back(name);
  }
  {
    // The default chain without the occluder mask and the payload-aware
    // grid decoding (the plain reader), for the side-by-side rates.
    CodeReaderConfig c;
    c.read_apriltag = false;
    c.module_grid_stride = 0;
    c.mask_occluders = false;
    c.payload_aware_decoding = false;
    readers.push_back(std::make_unique<CodeReader>(c));
    methods.emplace_back("ROI-rectified grid+zbar, no occluder mask nor payload-aware decoding");
  }
  {
    // The default chain without the grid hypotheses tried only after a failed
    // decoding (finder-pattern shift, blur equalisation), side by side.
    CodeReaderConfig c;
    c.read_apriltag = false;
    c.module_grid_stride = 0;
    c.finder_shift_hypothesis = false;
    c.equalise_blur = false;
    readers.push_back(std::make_unique<CodeReader>(c));
    methods.emplace_back("ROI-rectified grid+zbar, no finder-shift nor blur-equalised grid");
  }
  methods.emplace_back("whole-image WeChatQRCode");
  methods.emplace_back("whole-image zbar");
  cv::wechat_qrcode::WeChatQRCode wechat;
  zbar::ImageScanner zbar_scanner;
  zbar_scanner.set_config(zbar::ZBAR_NONE, zbar::ZBAR_CFG_ENABLE, 0);
  zbar_scanner.set_config(zbar::ZBAR_QRCODE, zbar::ZBAR_CFG_ENABLE, 1);

  int in_bin[3] = {0, 0, 0}, ring_found[3] = {0, 0, 0}, in_bin_clear[3] = {0, 0, 0};
  int in_split[kOcclusionClasses] = {0, 0, 0, 0, 0};
  std::vector<double> ring_ms;
  // Point accuracy (px) of the default reader (WeChat+zbar, refined) vs the
  // rectification alone; and the refinement's time per mark.
  CodeReaderConfig points_config;
  CodeReader points_reader(points_config);
  CodeReaderConfig unrefined_config;
  unrefined_config.refine = false;
  CodeReader unrefined_reader(unrefined_config);
  std::vector<double> err_refined, err_unrefined, err_corner_refined, read_full_ms,
      read_norefine_ms;
  int located = 0, refined = 0, decoded_for_points = 0;

  std::vector<RingDetection> rings;
  CodeReading reading;
  for (const test::Scene& s : scenes) {
    auto t0 = Clock::now();
    ring_detector.Detect(s.image, &rings);
    ring_ms.push_back(Ms(t0, Clock::now()));

    // Whole-image decoders, once per frame.
    std::set<std::string> wechat_texts, zbar_texts;
    t0 = Clock::now();
    for (const std::string& t : wechat.detectAndDecode(s.image)) wechat_texts.insert(t);
    methods[kWholeWechat].ms.push_back(Ms(t0, Clock::now()));
    {
      t0 = Clock::now();
      cv::Mat grey;
      cv::cvtColor(s.image, grey, cv::COLOR_BGR2GRAY);
      zbar::Image image(grey.cols, grey.rows, "Y800", grey.data, grey.total());
      zbar_scanner.scan(image);
      for (auto sym = image.symbol_begin(); sym != image.symbol_end(); ++sym)
        zbar_texts.insert(sym->get_data());
      methods[kWholeZbar].ms.push_back(Ms(t0, Clock::now()));
    }
    std::set<std::string> truth;
    for (const test::SceneMark& m : s.marks) truth.insert(m.payload_text);
    for (const std::string& t : wechat_texts) methods[kWholeWechat].wrong += !truth.count(t);
    for (const std::string& t : zbar_texts) methods[kWholeZbar].wrong += !truth.count(t);

    for (const test::SceneMark& m : s.marks) {
      if (m.border_cut) continue;
      const int b = Bin(m.apparent_diameter_px);
      ++in_bin[b];
      const bool clear = m.occluded_fraction == 0;
      in_bin_clear[b] += clear;
      const int oc = b == 2 ? OcclusionClass(m) : -1;
      if (oc >= 0) {
        ++in_split[oc];
        methods[kWholeWechat].decoded_split[oc] += wechat_texts.count(m.payload_text) > 0;
        methods[kWholeZbar].decoded_split[oc] += zbar_texts.count(m.payload_text) > 0;
      }
      methods[kWholeWechat].decoded[b] += wechat_texts.count(m.payload_text) > 0;
      methods[kWholeZbar].decoded[b] += zbar_texts.count(m.payload_text) > 0;
      methods[kWholeWechat].decoded_clear[b] += clear && wechat_texts.count(m.payload_text) > 0;
      methods[kWholeZbar].decoded_clear[b] += clear && zbar_texts.count(m.payload_text) > 0;
      const int ri = test::MatchRing(m, rings);
      if (ri < 0) continue;
      ++ring_found[b];
      for (size_t k = 0; k < readers.size(); ++k) {
        t0 = Clock::now();
        const CodeReadStatus st = readers[k]->Read(s.image, rings[ri], &reading);
        methods[k].ms.push_back(Ms(t0, Clock::now()));
        if (st == CodeReadStatus::kDecoded) {
          if (reading.text == m.payload_text) {
            ++methods[k].decoded[b];
            methods[k].decoded_clear[b] += clear;
            if (oc >= 0) ++methods[k].decoded_split[oc];
          } else {
            ++methods[k].wrong;
          }
        }
      }
      // Points against the truth: image_H_plane maps mm, mark_d is in units of D.
      auto truth_px = [&](const cv::Point2d& d) {
        const Eigen::Vector3d p =
            m.image_H_plane * Eigen::Vector3d(d.x * m.diameter_mm, d.y * m.diameter_mm, 1);
        return cv::Point2d(p.x() / p.z(), p.y() / p.z());
      };
      t0 = Clock::now();
      const CodeReadStatus st = points_reader.Read(s.image, rings[ri], &reading);
      read_full_ms.push_back(Ms(t0, Clock::now()));
      if (st == CodeReadStatus::kDecoded && reading.text == m.payload_text) {
        ++decoded_for_points;
        if (reading.located) {
          ++located;
          refined += reading.refined;
          for (const MarkPoint& p : reading.points) {
            const cv::Point2d t = truth_px(p.mark_d);
            const double e = std::hypot(p.px.x - t.x, p.px.y - t.y);
            err_refined.push_back(e);
            if (p.id < 4) err_corner_refined.push_back(e);
          }
        }
      }
      t0 = Clock::now();
      const CodeReadStatus st2 = unrefined_reader.Read(s.image, rings[ri], &reading);
      read_norefine_ms.push_back(Ms(t0, Clock::now()));
      if (st2 == CodeReadStatus::kDecoded && reading.text == m.payload_text && reading.located) {
        for (const MarkPoint& p : reading.points) {
          const cv::Point2d t = truth_px(p.mark_d);
          err_unrefined.push_back(std::hypot(p.px.x - t.x, p.px.y - t.y));
        }
      }
    }
  }

  std::printf(
      "decoder comparison on %d generated 640x480 scenes (seeds %d..%d), one run, same frames\n\n",
      n, first_seed, first_seed + n - 1);
  std::printf(
      "marks wholly in view: %d (40-60), %d (60-125), %d (125-400); ring found: %d, %d, %d\n\n",
      in_bin[0], in_bin[1], in_bin[2], ring_found[0], ring_found[1], ring_found[2]);
  std::printf("| method | 40-60 px | 60-125 px | 125-400 px | wrong texts | median ms | unit |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  for (size_t k = 0; k < methods.size(); ++k) {
    const Method& m = methods[k];
    std::printf("| %s |", m.name.c_str());
    for (int b = 0; b < 3; ++b)
      std::printf(" %.1f %% |", 100.0 * m.decoded[b] / std::max(1, in_bin[b]));
    std::printf(" %d | %.3f | %s |\n", m.wrong, Median(m.ms),
                int(k) < kRoi ? "per mark (after the ring)" : "per frame");
  }
  std::printf("\nthe same, marks without an occluder only (%d, %d, %d marks)\n\n", in_bin_clear[0],
              in_bin_clear[1], in_bin_clear[2]);
  std::printf("| method | 40-60 px | 60-125 px | 125-400 px |\n| --- | --- | --- | --- |\n");
  for (const Method& m : methods) {
    std::printf("| %s |", m.name.c_str());
    for (int b = 0; b < 3; ++b)
      std::printf(" %.1f %% |", 100.0 * m.decoded_clear[b] / std::max(1, in_bin_clear[b]));
    std::printf("\n");
  }
  std::printf(
      "\nmarks >= 125 px by occlusion (the canonical payload is a version 1-L QR: 7 of its 26\n"
      "codewords are error correction, 3 of them reserved against misdecoding (ISO p), so an\n"
      "errors-only decoder (zbar, WeChat) corrects 2 wrong codewords of 8 modules each; the grid\n"
      "decoder erases up to 4 codewords it knows are unsure or covered)\n\n");
  std::printf("| method |");
  for (int c = 0; c < kOcclusionClasses; ++c)
    std::printf(" %s (%d) |", kOcclusionClassNames[c], in_split[c]);
  std::printf("\n| --- |");
  for (int c = 0; c < kOcclusionClasses; ++c) std::printf(" --- |");
  std::printf("\n");
  for (const Method& m : methods) {
    std::printf("| %s |", m.name.c_str());
    for (int c = 0; c < kOcclusionClasses; ++c)
      std::printf(" %.1f %% |", 100.0 * m.decoded_split[c] / std::max(1, in_split[c]));
    std::printf("\n");
  }
  std::printf(
      "\nratios, ROI-rectified / whole-image (decode rate per bin; time per mark / per frame)\n\n");
  std::printf(
      "| ROI method | vs | 40-60 | 60-125 | 125-400 | time |\n| --- | --- | --- | --- | --- | --- "
      "|\n");
  for (int k = 0; k < kRoi; ++k)
    for (int w = kWholeWechat; w <= kWholeZbar; ++w) {
      std::printf("| %s | %s |", methods[k].name.c_str(), methods[w].name.c_str());
      for (int b = 0; b < 3; ++b) {
        if (methods[w].decoded[b] == 0) {
          std::printf(" %d vs 0 |", methods[k].decoded[b]);
        } else {
          std::printf(" %.2fx |", double(methods[k].decoded[b]) / methods[w].decoded[b]);
        }
      }
      std::printf(" %.3fx |\n", Median(methods[k].ms) / Median(methods[w].ms));
    }
  std::printf("\nring detector: median %.3f ms per frame\n", Median(ring_ms));
  std::printf("\npoint accuracy (%s reader, decoded %d, located %d, refined %d)\n\n",
              "default chain", decoded_for_points, located, refined);
  std::printf("| points | n | median px | p90 px | p99 px |\n| --- | --- | --- | --- | --- |\n");
  std::printf("| all, refined | %zu | %.3f | %.3f | %.3f |\n", err_refined.size(),
              Median(err_refined), Quantile(err_refined, 0.9), Quantile(err_refined, 0.99));
  std::printf("| code corners, refined | %zu | %.3f | %.3f | %.3f |\n", err_corner_refined.size(),
              Median(err_corner_refined), Quantile(err_corner_refined, 0.9),
              Quantile(err_corner_refined, 0.99));
  std::printf("| all, rectification only | %zu | %.3f | %.3f | %.3f |\n", err_unrefined.size(),
              Median(err_unrefined), Quantile(err_unrefined, 0.9), Quantile(err_unrefined, 0.99));
  std::printf("\nreader time per mark: %.3f ms with refinement, %.3f ms without (median)\n",
              Median(read_full_ms), Median(read_norefine_ms));

  // Full pipeline per frame: every frame fresh (cache off: every ring decoded),
  // and each frame run a second time with the cache warm (a tracked mark that
  // did not move: decoding skipped, grid check + refinement + points done).
  MarkDetectorConfig cold_config;
  cold_config.cache_codes = false;
  MarkDetector cold(cold_config);
  // The same with the occluder mask and the payload-aware decoding off (the
  // plain reader), interleaved frame by frame for a side-by-side ratio.
  MarkDetectorConfig plain_config = cold_config;
  plain_config.code.mask_occluders = false;
  plain_config.code.payload_aware_decoding = false;
  MarkDetector plain(plain_config);
  // And without the failure-only grid hypotheses (finder shift, equalised
  // blur), also interleaved, for their cost per frame.
  MarkDetectorConfig nohyp_config = cold_config;
  nohyp_config.code.finder_shift_hypothesis = false;
  nohyp_config.code.equalise_blur = false;
  MarkDetector nohyp(nohyp_config);
  MarkDetector warm;
  std::vector<MarkDetection> marks;
  std::vector<double> cold_ms, warm_ms, cold_cpu, warm_cpu, rings_cpu, plain_cpu, nohyp_cpu;
  for (const test::Scene& s : scenes) {
    // Which of the two runs first alternates (the first one finds the frame
    // out of the cache).
    auto run_plain = [&]() {
      const double c = ThreadCpuMs();
      plain.Detect(s.image, &marks);
      plain_cpu.push_back(ThreadCpuMs() - c);
    };
    auto run_nohyp = [&]() {
      const double c = ThreadCpuMs();
      nohyp.Detect(s.image, &marks);
      nohyp_cpu.push_back(ThreadCpuMs() - c);
    };
    const bool plain_first = plain_cpu.size() % 2 == 0;
    if (plain_first) run_plain();
    if (!plain_first) run_nohyp();
    double c0 = ThreadCpuMs();
    auto t0 = Clock::now();
    cold.Detect(s.image, &marks);
    cold_ms.push_back(Ms(t0, Clock::now()));
    cold_cpu.push_back(ThreadCpuMs() - c0);
    if (!plain_first) run_plain();
    if (plain_first) run_nohyp();
    warm.ResetCache();
    warm.Detect(s.image, &marks);
    c0 = ThreadCpuMs();
    t0 = Clock::now();
    warm.Detect(s.image, &marks);
    warm_ms.push_back(Ms(t0, Clock::now()));
    warm_cpu.push_back(ThreadCpuMs() - c0);
    c0 = ThreadCpuMs();
    ring_detector.Detect(s.image, &rings);
    rings_cpu.push_back(ThreadCpuMs() - c0);
  }
  std::printf("\nfull MarkDetector per 640x480 frame (ring + code + points), one thread\n\n");
  std::printf(
      "| case | median ms | p90 ms | median thread CPU ms | p90 thread CPU ms | target |\n");
  std::printf("| --- | --- | --- | --- | --- | --- |\n");
  std::printf("| first sighting (every ring decoded) | %.3f | %.3f | %.3f | %.3f | <= 3 ms |\n",
              Median(cold_ms), Quantile(cold_ms, 0.9), Median(cold_cpu), Quantile(cold_cpu, 0.9));
  std::printf("| tracked (same frame again, cache warm) | %.3f | %.3f | %.3f | %.3f | <= 3 ms |\n",
              Median(warm_ms), Quantile(warm_ms, 0.9), Median(warm_cpu), Quantile(warm_cpu, 0.9));
  std::printf("| ring detector alone (for reference) | | | %.3f | %.3f | |\n", Median(rings_cpu),
              Quantile(rings_cpu, 0.9));
  std::printf(
      "| first sighting, no occluder mask nor payload-aware decoding | | | %.3f | %.3f | |\n",
      Median(plain_cpu), Quantile(plain_cpu, 0.9));
  std::printf("| first sighting, no finder-shift nor blur-equalised grid | | | %.3f | %.3f | |\n",
              Median(nohyp_cpu), Quantile(nohyp_cpu, 0.9));
  std::vector<double> ratio, ratio_hyp;
  for (size_t i = 0; i < cold_cpu.size(); ++i)
    ratio.push_back(cold_cpu[i] / std::max(1e-6, plain_cpu[i]));
  for (size_t i = 0; i < cold_cpu.size(); ++i)
    ratio_hyp.push_back(cold_cpu[i] / std::max(1e-6, nohyp_cpu[i]));
  std::printf(
      "\nfirst sighting thread CPU, default / without the occluder mask and payload-aware "
      "decoding, "
      "per frame: median %.3f\n",
      Median(ratio));
  std::printf(
      "first sighting thread CPU, default / without the finder-shift and blur-equalised grids, "
      "per frame: median %.3f\n",
      Median(ratio_hyp));
  return 0;
}
