#pragma once

// Test-side reference for QR version 1: which data codeword each module
// carries, written out independently of perception/qr_decode (so the tests that
// damage chosen codewords, and the decoder_failures diagnostic, check the
// decoder against the standard rather than against itself).

#include <opencv2/core.hpp>

namespace vsgrasp::test {

/// Version 1 codeword index of each module (-1: function module or remainder
/// bit), in the placement order of ISO/IEC 18004 §7.7.3 (one block, so stream
/// order): two-module columns from the right, up and down alternately,
/// skipping the timing column.
inline cv::Mat CodewordMap21() {
  const int N = 21;
  cv::Mat map(N, N, CV_32S, cv::Scalar(-1));
  auto is_function = [&](int r, int c) {
    return (r < 9 && c < 9) || (r < 9 && c >= N - 8) || (r >= N - 8 && c < 9) || r == 6 || c == 6;
  };
  int bit = 0;
  bool up = true;
  for (int j = N - 1; j > 0; j -= 2) {
    if (j == 6) --j;
    for (int count = 0; count < N; ++count) {
      const int i = up ? N - 1 - count : count;
      for (int col = 0; col < 2; ++col) {
        const int c = j - col;
        if (is_function(i, c)) continue;
        if (bit / 8 < 26) map.at<int>(i, c) = bit / 8;
        ++bit;
      }
    }
    up = !up;
  }
  return map;
}

}  // namespace vsgrasp::test
