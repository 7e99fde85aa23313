#include "simulator/camera_faults.h"

#include <cmath>

namespace vsgrasp::sim {
namespace {

std::mt19937_64 Stream(uint64_t seed, uint32_t id) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), id};
  return std::mt19937_64(seq);
}

}  // namespace

CameraFaults::CameraFaults(const FaultConfig& config, uint64_t seed)
    : config_(config),
      delay_us_(static_cast<int64_t>(std::llround(config.added_latency_s * 1e6))),
      drop_rng_(Stream(seed, 2)),
      noise_rng_(Stream(seed, 3)) {}

bool CameraFaults::NextFrameDropped(int64_t n) {
  // Both draws every frame, so each stream's sequence is fixed by the frame count.
  const double u = Uniform01(drop_rng_());
  frame_noise_seed_ = noise_rng_();
  const bool nth = config_.drop_every_nth_frame > 0 && (n + 1) % config_.drop_every_nth_frame == 0;
  const bool random = u < config_.drop_frame_fraction;
  if (nth || random) ++dropped_;
  return nth || random;
}

void CameraFaults::AddNoise(cv::Mat* rgb) {
  if (config_.image_noise_std <= 0) return;
  // A local cv::RNG (64-bit multiply-with-carry, fixed by OpenCV), not cv::theRNG(),
  // so nothing else in the process shares or disturbs the stream.
  cv::RNG rng(frame_noise_seed_ == 0 ? 1 : frame_noise_seed_);
  noise_.create(rgb->size(), CV_16SC3);
  rng.fill(noise_, cv::RNG::NORMAL, 0.0, config_.image_noise_std);
  rgb->convertTo(wide_, CV_16SC3);
  wide_ += noise_;
  wide_.convertTo(*rgb, CV_8UC3);  // saturates to 0..255
}

}  // namespace vsgrasp::sim
