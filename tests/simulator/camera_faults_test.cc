// Camera fault injection (simulator/camera_faults.h): every-nth and random frame
// drops, image noise, publication delay; deterministic from the seed, and one fault
// never changes another's draws.

#include "simulator/camera_faults.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace vsgrasp::sim {
namespace {

std::vector<bool> Drops(const FaultConfig& config, uint64_t seed, int frames) {
  CameraFaults faults(config, seed);
  std::vector<bool> out;
  for (int n = 0; n < frames; ++n) out.push_back(faults.NextFrameDropped(n));
  return out;
}

TEST(CameraFaultsTest, NoFaultsDropNothing) {
  for (bool d : Drops(FaultConfig{}, 3, 500)) EXPECT_FALSE(d);
}

TEST(CameraFaultsTest, EveryNthFrameIsDropped) {
  FaultConfig c;
  c.drop_every_nth_frame = 4;
  const std::vector<bool> d = Drops(c, 3, 40);
  for (int n = 0; n < 40; ++n) EXPECT_EQ(d[n], (n + 1) % 4 == 0) << n;
}

TEST(CameraFaultsTest, RandomFractionIsDroppedDeterministically) {
  FaultConfig c;
  c.drop_frame_fraction = 0.3;
  const int kFrames = 6000;
  const std::vector<bool> a = Drops(c, 11, kFrames), b = Drops(c, 11, kFrames),
                          other = Drops(c, 12, kFrames);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, other);
  int dropped = 0, runs_of_two = 0;
  for (int n = 0; n < kFrames; ++n) {
    dropped += a[n];
    if (n > 0) runs_of_two += a[n] && a[n - 1];
  }
  // Binomial(6000, 0.3): sigma = 35.5 frames; 4 sigma.
  EXPECT_NEAR(dropped, 0.3 * kFrames, 4 * 35.5);
  // Independent frames: consecutive drops at about 0.09 of pairs (not every 3rd).
  EXPECT_NEAR(runs_of_two, 0.09 * kFrames, 4 * std::sqrt(0.09 * 0.91 * kFrames) + 10);
  CameraFaults counted(c, 11);
  for (int n = 0; n < kFrames; ++n) counted.NextFrameDropped(n);
  EXPECT_EQ(counted.dropped(), dropped);
}

TEST(CameraFaultsTest, OneFaultDoesNotChangeAnothersDraws) {
  FaultConfig random_only;
  random_only.drop_frame_fraction = 0.2;
  FaultConfig both = random_only;
  both.drop_every_nth_frame = 5;
  both.image_noise_std = 7;
  const std::vector<bool> r = Drops(random_only, 5, 300), rb = Drops(both, 5, 300);
  for (int n = 0; n < 300; ++n) EXPECT_EQ(rb[n], r[n] || (n + 1) % 5 == 0) << n;
}

cv::Mat Noisy(const FaultConfig& c, uint64_t seed, int frame) {
  CameraFaults faults(c, seed);
  for (int n = 0; n <= frame; ++n) faults.NextFrameDropped(n);
  cv::Mat rgb(480, 640, CV_8UC3, cv::Scalar(128, 100, 60));
  faults.AddNoise(&rgb);
  return rgb;
}

TEST(CameraFaultsTest, NoiseHasTheRequestedStdAndIsSeeded) {
  FaultConfig c;
  c.image_noise_std = 5;
  const cv::Mat a = Noisy(c, 9, 3);
  cv::Mat diff;
  a.convertTo(diff, CV_64FC3);
  diff -= cv::Scalar(128, 100, 60);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff, mean, stddev);
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_NEAR(mean[ch], 0.0, 0.05);
    // Rounding to whole grey levels adds 1/12 to the variance.
    EXPECT_NEAR(stddev[ch], std::sqrt(25.0 + 1.0 / 12), 0.05);
  }
  EXPECT_EQ(cv::norm(a, Noisy(c, 9, 3), cv::NORM_INF), 0.0);   // same seed, same frame
  EXPECT_GT(cv::norm(a, Noisy(c, 9, 4), cv::NORM_INF), 0.0);   // another frame
  EXPECT_GT(cv::norm(a, Noisy(c, 10, 3), cv::NORM_INF), 0.0);  // another seed
  // Saturation, not wrap-around.
  FaultConfig loud;
  loud.image_noise_std = 60;
  CameraFaults faults(loud, 1);
  faults.NextFrameDropped(0);
  cv::Mat white(100, 100, CV_8UC3, cv::Scalar(255, 255, 255));
  faults.AddNoise(&white);
  double lo = 0, hi = 0;
  cv::minMaxLoc(white.reshape(1), &lo, &hi);
  EXPECT_EQ(hi, 255.0);
  EXPECT_GT(cv::mean(white)[0],
            200.0);  // 255 - 60/sqrt(2 pi) = 231; wrapped values would pull it far lower
}

TEST(CameraFaultsTest, ZeroNoiseIsANoOpAndLatencyIsInMicroseconds) {
  FaultConfig c;
  c.added_latency_s = 0.0335;
  CameraFaults faults(c, 1);
  EXPECT_EQ(faults.publish_delay_us(), 33500);
  faults.NextFrameDropped(0);
  cv::Mat rgb(10, 10, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat before = rgb.clone();
  faults.AddNoise(&rgb);
  EXPECT_EQ(cv::norm(rgb, before, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace vsgrasp::sim
