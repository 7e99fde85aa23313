#pragma once

// Converting between camera frames (cv::Mat) and image_t messages, with full
// validation of incoming messages: a consumer must survive a malformed image
// (wrong size, bad stride, unknown format) with a clear error, never a crash.

#include <opencv2/core.hpp>
#include <string>

#include "vsgrasp_lcm/image_t.hpp"

namespace vsgrasp {

/// Largest accepted image side, pixels; anything bigger is treated as malformed.
inline constexpr int kMaxImageSide = 8192;

/// Fills `msg` from an 8-bit BGR (CV_8UC3) or grey (CV_8UC1) image, rows
/// tightly packed (stride = width * channels). `msg` keeps its data capacity,
/// so a publisher that reuses one message does not allocate per frame.
/// Returns false (with *error set) for any other image type.
bool ToImageMessage(const cv::Mat& image, int64_t capture_utime, int64_t seq,
                    const std::string& camera_id, vsgrasp_lcm::image_t* msg, std::string* error);

/// Decodes `msg` into an 8-bit BGR image (grey sources are expanded). Returns
/// false with *error naming the problem for a malformed message: dimensions
/// not in 1..kMaxImageSide, a stride too small for the row, size not matching
/// the data, data too short for the rows, an unknown pixel format, or an MJPEG
/// payload that does not decode to the stated size.
bool FromImageMessage(const vsgrasp_lcm::image_t& msg, cv::Mat* bgr, std::string* error);

}  // namespace vsgrasp
