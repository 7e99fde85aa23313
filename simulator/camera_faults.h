#pragma once

// Camera fault injection of a scenario (scenario.h FaultConfig): which frames are
// dropped, the image noise, and the publication delay. Deterministic from --seed:
// the drop draws and the noise come from their own streams (ids 2 and 3; the scene
// randomization uses 1), one draw per captured frame whatever happens to it, so
// turning one fault on never changes the draws of another.

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>

#include "simulator/scenario.h"

namespace vsgrasp::sim {

class CameraFaults {
 public:
  CameraFaults(const FaultConfig& config, uint64_t seed);

  /// Decides the fate of captured frame `n` (0, 1, 2, ... in order; call once per
  /// frame): dropped if (n + 1) % drop_every_nth_frame == 0, or with probability
  /// drop_frame_fraction. Also prepares this frame's noise draw.
  bool NextFrameDropped(int64_t n);

  /// Adds zero-mean Gaussian noise of image_noise_std grey levels to every channel
  /// of the current frame (saturating); a no-op when the std is 0.
  void AddNoise(cv::Mat* rgb);

  /// How long after capture a frame is published (simulated us).
  int64_t publish_delay_us() const { return delay_us_; }

  int64_t dropped() const { return dropped_; }

 private:
  FaultConfig config_;
  int64_t delay_us_ = 0;
  std::mt19937_64 drop_rng_;
  std::mt19937_64 noise_rng_;
  uint64_t frame_noise_seed_ = 0;
  int64_t dropped_ = 0;
  cv::Mat noise_, wide_;
};

}  // namespace vsgrasp::sim
