#pragma once

// Where vsgrasp-camera gets frames: a V4L2 device, a video file, or a folder of
// images (sorted by name). OpenCV's VideoCapture does the device and file work;
// the folder source reads with cv::imread.
//
// Ownership: a FrameSource owns its capture handle and closes it when destroyed.

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

namespace vsgrasp {

class FrameSource {
 public:
  enum class Result { kFrame, kSkipped, kEnd };

  virtual ~FrameSource() = default;
  /// The next frame as 8-bit BGR. kSkipped: this one was unreadable (*error
  /// says why) but the source goes on; kEnd: no more frames (or the device
  /// failed, with *error set).
  virtual Result Next(cv::Mat* bgr, std::string* error) = 0;
  /// True when Next() blocks until the next frame exists (a device); false
  /// when it returns at once and the caller paces (a file or a folder).
  virtual bool SelfPaced() const = 0;
  /// The source's own frame rate (a device's or a file's), or 0 if it has none
  /// (a folder).
  virtual double SuggestedRateHz() const = 0;
  /// A name for image_t.camera_id.
  virtual std::string Id() const = 0;
};

/// Every image file (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm) in `folder`,
/// sorted by name; with `loop`, starts over at the end. Throws
/// std::runtime_error when the folder cannot be read or holds no image file.
std::unique_ptr<FrameSource> OpenFolderSource(const std::string& folder, bool loop);

/// A video file through OpenCV (FFmpeg backend); with `loop`, rewinds at the end.
/// Throws std::runtime_error when it cannot be opened.
std::unique_ptr<FrameSource> OpenVideoFileSource(const std::string& path, bool loop);

/// A V4L2 device (/dev/videoN) at the requested size and rate (the device may
/// choose others; the frames say what it gave). Throws std::runtime_error when
/// the device cannot be opened.
std::unique_ptr<FrameSource> OpenDeviceSource(const std::string& device, int width, int height,
                                              double rate_hz);

}  // namespace vsgrasp
