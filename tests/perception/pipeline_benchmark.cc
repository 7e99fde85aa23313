// Full-pipeline time per frame (target: a median of at most 3 ms per frame on
// one core) and where it goes: on the generated 640x480 scenes of
// decoder_benchmark (seeds 7000..), per frame the thread CPU time of
//   - MarkDetector::Detect, first sighting (cache off: every ring decoded),
//   - RingDetector::Detect alone, split into its stages (RingDetector's
//     last_stage_ms: colour segmentation, components, candidate fits),
//   - CodeReader::Read on the found rings (sum per frame),
//   - RingDetector::Detect with every pixel's colour tested (the full-frame
//     segmentation, coarse_to_fine_segmentation off), interleaved,
// each stage's median and its share of the median frame (the frames within
// 10 % of the median total).
//
//   build/benchmarks/pipeline_benchmark [scenes=300] [first_seed=7000] [repeats=1]
//
// `repeats` runs every frame that many times (for a profiler); times are the
// minimum over the repeats (the run least disturbed on a shared machine).

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <opencv2/core/utility.hpp>
#include <vector>

#include "perception/code_reader.h"
#include "perception/mark_detector.h"
#include "perception/ring_detector.h"
#include "tests/perception/scene_generator.h"

namespace {

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vsgrasp;
  cv::setNumThreads(1);
  const int n = argc > 1 ? std::atoi(argv[1]) : 300;
  const int first_seed = argc > 2 ? std::atoi(argv[2]) : 7000;
  const int repeats = argc > 3 ? std::max(1, std::atoi(argv[3])) : 1;
  std::vector<test::Scene> scenes;
  for (int i = 0; i < n; ++i)
    scenes.push_back(test::GenerateScene(test::SceneOptions(), first_seed + i));

  MarkDetectorConfig cold_config;
  cold_config.cache_codes = false;
  MarkDetector detector(cold_config);
  RingDetector rings;
  RingDetectorConfig full_config;
  full_config.coarse_to_fine_segmentation = false;
  RingDetector rings_full(full_config);
  CodeReader reader(cold_config.code);
  std::vector<MarkDetection> marks;
  std::vector<RingDetection> found;
  CodeReading reading;
  std::vector<double> total, ring, segment, components, candidates, read, ring_full, segment_full;
  for (const test::Scene& s : scenes) {
    double t_total = 1e30, t_ring = 1e30, t_read = 1e30, t_full = 1e30;
    RingDetector::StageMs best_stage, best_full_stage;
    for (int k = 0; k < repeats; ++k) {
      double c0 = ThreadCpuMs();
      detector.Detect(s.image, &marks);
      t_total = std::min(t_total, ThreadCpuMs() - c0);
      c0 = ThreadCpuMs();
      rings.Detect(s.image, &found);
      const double tr = ThreadCpuMs() - c0;
      if (tr < t_ring) {
        t_ring = tr;
        best_stage = rings.last_stage_ms();
      }
      c0 = ThreadCpuMs();
      rings_full.Detect(s.image, &found);
      const double tf = ThreadCpuMs() - c0;
      if (tf < t_full) {
        t_full = tf;
        best_full_stage = rings_full.last_stage_ms();
      }
      c0 = ThreadCpuMs();
      for (const RingDetection& r : found) reader.Read(s.image, r, &reading);
      t_read = std::min(t_read, ThreadCpuMs() - c0);
    }
    total.push_back(t_total);
    ring.push_back(t_ring);
    segment.push_back(best_stage.segment);
    components.push_back(best_stage.components);
    candidates.push_back(best_stage.candidates);
    read.push_back(t_read);
    ring_full.push_back(t_full);
    segment_full.push_back(best_full_stage.segment);
  }
  // The frames around the median total: what the median frame is made of.
  const double med = Quantile(total, 0.5);
  double m_ring = 0, m_seg = 0, m_comp = 0, m_cand = 0, m_read = 0, m_total = 0, m_full = 0,
         m_seg_full = 0;
  int m_n = 0;
  for (size_t i = 0; i < total.size(); ++i) {
    if (std::abs(total[i] - med) > 0.1 * med) continue;
    ++m_n;
    m_total += total[i];
    m_ring += ring[i];
    m_seg += segment[i];
    m_comp += components[i];
    m_cand += candidates[i];
    m_read += read[i];
    m_full += ring_full[i];
    m_seg_full += segment_full[i];
  }
  m_n = std::max(1, m_n);
  std::printf(
      "full pipeline on %d generated 640x480 scenes (seeds %d..%d), one thread, thread CPU ms, "
      "min of %d run(s) per frame\n\n",
      n, first_seed, first_seed + n - 1, repeats);
  std::printf(
      "| stage | median | p90 | mean over the %d frames within 10 %% of the median total |\n", m_n);
  std::printf("| --- | --- | --- | --- |\n");
  auto row = [&](const char* name, const std::vector<double>& v, double m) {
    std::printf("| %s | %.3f | %.3f | %.3f |\n", name, Quantile(v, 0.5), Quantile(v, 0.9), m / m_n);
  };
  row("MarkDetector::Detect, first sighting (target <= 3 ms)", total, m_total);
  row("RingDetector::Detect", ring, m_ring);
  row("  colour segmentation", segment, m_seg);
  row("  connected components", components, m_comp);
  row("  candidates (contours, ellipse fits, checks)", candidates, m_cand);
  row("CodeReader::Read, all rings of the frame", read, m_read);
  row("RingDetector::Detect, every pixel tested (coarse_to_fine_segmentation off)", ring_full,
      m_full);
  row("  colour segmentation, every pixel", segment_full, m_seg_full);
  return 0;
}
