#include "tools/camera/frame_source.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace vsgrasp {

namespace {

bool IsImageFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  static const char* kExts[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"};
  return std::any_of(std::begin(kExts), std::end(kExts), [&](const char* e) { return ext == e; });
}

// Grey or BGRA captures become BGR, so consumers see one format.
void ToBgr(cv::Mat* frame) {
  if (frame->channels() == 1) cv::cvtColor(*frame, *frame, cv::COLOR_GRAY2BGR);
  if (frame->channels() == 4) cv::cvtColor(*frame, *frame, cv::COLOR_BGRA2BGR);
  if (frame->depth() != CV_8U) frame->convertTo(*frame, CV_8U);
}

class FolderSource : public FrameSource {
 public:
  FolderSource(std::string folder, std::vector<std::string> files, bool loop)
      : folder_(std::move(folder)), files_(std::move(files)), loop_(loop) {}

  Result Next(cv::Mat* bgr, std::string* error) override {
    if (next_ >= files_.size()) {
      if (!loop_) return Result::kEnd;
      next_ = 0;
    }
    const std::string& file = files_[next_++];
    *bgr = cv::imread(file, cv::IMREAD_COLOR);
    if (bgr->empty()) {
      *error = "cannot read image " + file;
      return Result::kSkipped;
    }
    return Result::kFrame;
  }
  bool SelfPaced() const override { return false; }
  double SuggestedRateHz() const override { return 0; }
  std::string Id() const override { return folder_; }

 private:
  std::string folder_;
  std::vector<std::string> files_;
  bool loop_;
  size_t next_ = 0;
};

class CaptureSource : public FrameSource {
 public:
  CaptureSource(std::string id, cv::VideoCapture capture, bool loop, bool device)
      : id_(std::move(id)), capture_(std::move(capture)), loop_(loop), device_(device) {}

  Result Next(cv::Mat* bgr, std::string* error) override {
    if (capture_.read(*bgr) && !bgr->empty()) {
      ToBgr(bgr);
      return Result::kFrame;
    }
    if (!device_ && loop_ && capture_.set(cv::CAP_PROP_POS_FRAMES, 0) && capture_.read(*bgr) &&
        !bgr->empty()) {
      ToBgr(bgr);
      return Result::kFrame;
    }
    if (device_) *error = "device " + id_ + " stopped delivering frames";
    return Result::kEnd;
  }
  bool SelfPaced() const override { return device_; }
  double SuggestedRateHz() const override {
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    return std::isfinite(fps) && fps > 0 && fps < 1000 ? fps : 0.0;
  }
  std::string Id() const override { return id_; }

 private:
  std::string id_;
  mutable cv::VideoCapture capture_;
  bool loop_;
  bool device_;
};

}  // namespace

std::unique_ptr<FrameSource> OpenFolderSource(const std::string& folder, bool loop) {
  std::error_code ec;
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.is_regular_file() && IsImageFile(entry.path()))
      files.push_back(entry.path().string());
  }
  if (ec) throw std::runtime_error("cannot read folder " + folder + ": " + ec.message());
  if (files.empty()) throw std::runtime_error("folder " + folder + " holds no image file");
  std::sort(files.begin(), files.end());
  return std::make_unique<FolderSource>(folder, std::move(files), loop);
}

std::unique_ptr<FrameSource> OpenVideoFileSource(const std::string& path, bool loop) {
  cv::VideoCapture capture;
  if (!capture.open(path, cv::CAP_ANY) || !capture.isOpened()) {
    throw std::runtime_error("cannot open video file " + path);
  }
  return std::make_unique<CaptureSource>(path, std::move(capture), loop, false);
}

std::unique_ptr<FrameSource> OpenDeviceSource(const std::string& device, int width, int height,
                                              double rate_hz) {
  cv::VideoCapture capture;
  if (!capture.open(device, cv::CAP_V4L2) || !capture.isOpened()) {
    throw std::runtime_error("cannot open V4L2 device " + device);
  }
  capture.set(cv::CAP_PROP_FRAME_WIDTH, width);
  capture.set(cv::CAP_PROP_FRAME_HEIGHT, height);
  capture.set(cv::CAP_PROP_FPS, rate_hz);
  return std::make_unique<CaptureSource>(device, std::move(capture), false, true);
}

}  // namespace vsgrasp
