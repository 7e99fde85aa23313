#include "common/io/camera_file.h"

#include <cmath>
#include <opencv2/core/persistence.hpp>

namespace vsgrasp {

CameraModel ReferenceCamera() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.K = cv::Matx33d(816.09924, 0, 391.05409, 0, 800.56461, 221.07601, 0, 0, 1);
  c.distortion = cv::Mat::zeros(1, 5, CV_64F);
  return c;
}

namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& why) {
  throw std::runtime_error("camera file " + path + ": " + why);
}

bool AllFinite(const cv::Mat& m) { return cv::checkRange(m, true, nullptr, -1e12, 1e12); }

}  // namespace

CameraModel LoadCameraFile(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) Fail(path, "cannot open or parse it");
  } catch (const cv::Exception& e) {
    Fail(path, std::string("cannot parse it: ") + e.what());
  }
  CameraModel c;
  cv::Mat K, dist;
  try {
    if (fs["image_width"].empty() || fs["image_height"].empty()) {
      Fail(path, "missing image_width or image_height");
    }
    fs["image_width"] >> c.width;
    fs["image_height"] >> c.height;
    if (fs["camera_matrix"].empty()) Fail(path, "missing camera_matrix");
    fs["camera_matrix"] >> K;
    if (!fs["distortion_coefficients"].empty()) fs["distortion_coefficients"] >> dist;
  } catch (const cv::Exception& e) {
    Fail(path, std::string("bad value: ") + e.what());
  }
  if (c.width <= 0 || c.height <= 0) Fail(path, "image_width and image_height must be > 0");
  if (K.rows != 3 || K.cols != 3) Fail(path, "camera_matrix must be 3x3");
  K.convertTo(K, CV_64F);
  if (!AllFinite(K)) Fail(path, "camera_matrix has a non-finite entry");
  c.K = cv::Matx33d(K);
  if (!(c.K(0, 0) > 0 && c.K(1, 1) > 0) || c.K(1, 0) != 0 || c.K(2, 0) != 0 || c.K(2, 1) != 0 ||
      c.K(2, 2) != 1) {
    Fail(path, "camera_matrix must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  if (dist.empty()) {
    c.distortion = cv::Mat::zeros(1, 5, CV_64F);
  } else {
    dist = dist.reshape(1, 1);
    const int n = dist.cols;
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
      Fail(path, "distortion_coefficients must have 4, 5, 8, 12 or 14 entries");
    }
    dist.convertTo(c.distortion, CV_64F);
    if (!AllFinite(c.distortion)) Fail(path, "distortion_coefficients has a non-finite entry");
  }
  return c;
}

void SaveCameraFile(const std::string& path, const CameraModel& camera) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error("cannot write camera file " + path);
  fs << "image_width" << camera.width << "image_height" << camera.height;
  fs << "camera_matrix" << cv::Mat(camera.K);
  fs << "distortion_coefficients" << camera.distortion;
}

}  // namespace vsgrasp
