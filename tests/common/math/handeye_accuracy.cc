// Accuracy of every hand-eye method against the true ee_T_cam, on synthetic data:
// 10 poses, the base still, the arm tilting the view 10-30 deg about varied axes,
// camera 30-60 cm from the board, noise 0.002 rad and 0.5 cm (1 sigma per axis) on
// the camera's target poses, 100 trials with a fixed seed. Prints median and p90
// of the rotation error (deg) and translation error (cm) of each method.
//
// Run: build/benchmarks/handeye_accuracy [trials] [poses] [rotation_sigma_rad]
// [translation_sigma_cm]
//
// Two more "refined" rows use a camera rotation sigma 10x too large or 10x too
// small (the translation sigma right), to show how much the answer depends on
// knowing the camera noise. RMS columns are added because the refinement is a
// maximum-likelihood estimate, whose advantage shows in mean squared error.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "common/handeye_opencv/handeye_opencv.h"
#include "tests/common/math/handeye_synthetic.h"

namespace {

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(position);
  const size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = position - static_cast<double>(lo);
  return values[lo] * (1.0 - frac) + values[hi] * frac;
}

double Rms(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

struct Errors {
  std::vector<double> rotation_deg, translation_cm;
  int failures = 0;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace vsgrasp;
  const int trials = argc > 1 ? std::atoi(argv[1]) : 100;
  const int num_poses = argc > 2 ? std::atoi(argv[2]) : 10;
  const double rotation_sigma = argc > 3 ? std::atof(argv[3]) : 0.002;
  const double translation_sigma = argc > 4 ? std::atof(argv[4]) : 0.5;
  if (trials < 1 || num_poses < 3 || !(rotation_sigma >= 0) || !(translation_sigma >= 0)) {
    std::fprintf(stderr, "usage: handeye_accuracy [trials>=1] [poses>=3] [rot_sigma] [t_sigma]\n");
    return 2;
  }

  HandEyeOptions options;
  // Weights from the simulated noise (the defaults are the same figures).
  options.camera_rotation_sigma_rad = rotation_sigma > 0 ? rotation_sigma : 0.002;
  options.camera_translation_sigma_cm = translation_sigma > 0 ? translation_sigma : 0.5;
  HandEyeOptions loose_options = options;
  loose_options.camera_rotation_sigma_rad *= 10.0;  // rotations underweighted
  HandEyeOptions tight_options = options;
  tight_options.camera_rotation_sigma_rad /= 10.0;  // rotations overweighted

  std::vector<std::string> names;
  for (HandEyeMethod m : kAllHandEyeMethods) names.push_back(HandEyeMethodName(m));
  const std::string loose_name = "refined, rot sigma x10";
  const std::string tight_name = "refined, rot sigma /10";
  names.push_back(loose_name);
  names.push_back(tight_name);
  const std::string best_name = "best (the project's answer)";
  names.push_back(best_name);
  std::map<std::string, Errors> errors;

  std::mt19937 rng(20240601);
  for (int trial = 0; trial < trials; ++trial) {
    const test::SyntheticHandEye data =
        test::MakeSyntheticHandEye(num_poses, rotation_sigma, translation_sigma, rng);
    HandEyeResult result;
    try {
      result = CalibrateHandEye(data.noisy, options);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trial %d: %s\n", trial, e.what());
      for (const std::string& name : names) ++errors[name].failures;
      continue;
    }
    auto record = [&](const std::string& name, const Transform& X) {
      errors[name].rotation_deg.push_back(test::RotationErrorRad(X, data.ee_T_cam) * 180 / M_PI);
      errors[name].translation_cm.push_back(test::TranslationErrorCm(X, data.ee_T_cam));
    };
    for (const HandEyeSolution& s : result.solutions) {
      if (s.ok) {
        record(HandEyeMethodName(s.method), s.ee_T_cam);
      } else {
        ++errors[HandEyeMethodName(s.method)].failures;
      }
    }
    record(best_name, result.ee_T_cam);
    const Transform start = result.solutions.front().ee_T_cam;  // Kronecker
    record(loose_name, RefineHandEye(data.noisy, start, loose_options));
    record(tight_name, RefineHandEye(data.noisy, start, tight_options));
  }

  std::printf(
      "hand-eye accuracy: %d trials, %d poses, camera noise %.4g rad and %.4g cm "
      "(1 sigma per axis), errors vs. the true ee_T_cam\n\n",
      trials, num_poses, rotation_sigma, translation_sigma);
  std::printf("%-28s %9s %9s %9s %9s %9s %9s %6s\n", "method", "rot med", "rot p90", "rot rms",
              "t med", "t p90", "t rms", "failed");
  std::printf("%-28s %9s %9s %9s %9s %9s %9s %6s\n", "", "deg", "deg", "deg", "cm", "cm", "cm", "");
  for (const std::string& name : names) {
    const Errors& e = errors[name];
    std::printf("%-28s %9.4f %9.4f %9.4f %9.4f %9.4f %9.4f %6d\n", name.c_str(),
                Quantile(e.rotation_deg, 0.5), Quantile(e.rotation_deg, 0.9), Rms(e.rotation_deg),
                Quantile(e.translation_cm, 0.5), Quantile(e.translation_cm, 0.9),
                Rms(e.translation_cm), e.failures);
  }
  return 0;
}
