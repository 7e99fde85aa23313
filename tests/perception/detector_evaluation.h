#pragma once

// Scores ring detections against a generated scene's ground truth: shared by
// the detector test (fixed thresholds) and the benchmark (table).

#include <algorithm>
#include <cmath>
#include <vector>

#include "perception/ring_detector.h"
#include "tests/perception/scene_generator.h"

namespace vsgrasp::test {

struct DetectionTally {
  int marks = 0;
  int large = 0, found_large = 0;  // apparent D >= 60 px, wholly in the image
  int small = 0, found_small = 0;  // 40 <= D < 60 px, wholly in the image
  int cut = 0, found_cut = 0, flagged_cut = 0;
  int false_marks = 0, scenes_with_false = 0;
  int wrongly_flagged_whole = 0;         // found whole marks wrongly flagged as cut
  std::vector<double> centre_errors_px;  // found marks wholly in view

  double CentreErrorQuantile(double q) const {
    if (centre_errors_px.empty()) return NAN;
    std::vector<double> e = centre_errors_px;
    const size_t k = std::min(e.size() - 1, size_t(q * e.size()));
    std::nth_element(e.begin(), e.begin() + k, e.end());
    return e[k];
  }
  double MedianCentreError() const { return CentreErrorQuantile(0.5); }
};

// The index of the ring detection that matches true mark `m` (-1: none): the
// nearest whose centre is within max(3 px, 15 % of the mark's apparent
// diameter) of the true centre.
inline int MatchRing(const SceneMark& m, const std::vector<RingDetection>& found) {
  int best = -1;
  double best_d = std::max(3.0, 0.15 * m.apparent_diameter_px);
  for (size_t i = 0; i < found.size(); ++i) {
    const double d =
        std::hypot(found[i].center_px.x - m.center_px.x, found[i].center_px.y - m.center_px.y);
    if (d < best_d) {
      best_d = d;
      best = int(i);
    }
  }
  return best;
}

inline void Score(const Scene& scene, const std::vector<RingDetection>& found, DetectionTally* t) {
  std::vector<bool> used(found.size(), false);
  for (const SceneMark& m : scene.marks) {
    ++t->marks;
    const int best = MatchRing(m, found);
    if (best >= 0) used[best] = true;
    if (m.border_cut) {
      ++t->cut;
      if (best >= 0) {
        ++t->found_cut;
        t->flagged_cut += found[best].border_cut;
      }
      continue;
    }
    if (m.apparent_diameter_px >= 60) {
      ++t->large;
      t->found_large += best >= 0;
    } else {
      ++t->small;
      t->found_small += best >= 0;
    }
    if (best >= 0) {
      t->centre_errors_px.push_back(std::hypot(found[best].center_px.x - m.center_px.x,
                                               found[best].center_px.y - m.center_px.y));
      t->wrongly_flagged_whole += found[best].border_cut;
    }
  }
  int false_here = 0;
  for (bool u : used) false_here += !u;
  t->false_marks += false_here;
  t->scenes_with_false += false_here > 0;
}

}  // namespace vsgrasp::test
