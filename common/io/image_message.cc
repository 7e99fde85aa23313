#include "common/io/image_message.h"

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vsgrasp {

bool ToImageMessage(const cv::Mat& image, int64_t capture_utime, int64_t seq,
                    const std::string& camera_id, vsgrasp_lcm::image_t* msg, std::string* error) {
  int8_t format;
  if (image.type() == CV_8UC3) {
    format = vsgrasp_lcm::image_t::FORMAT_BGR8;
  } else if (image.type() == CV_8UC1) {
    format = vsgrasp_lcm::image_t::FORMAT_GRAY8;
  } else {
    *error = "only 8-bit BGR or grey images can be published";
    return false;
  }
  if (image.empty() || image.cols > kMaxImageSide || image.rows > kMaxImageSide) {
    *error = "image size out of range";
    return false;
  }
  const int row_bytes = image.cols * static_cast<int>(image.elemSize());
  msg->utime = capture_utime;
  msg->seq = seq;
  msg->camera_id = camera_id;
  msg->width = image.cols;
  msg->height = image.rows;
  msg->stride = row_bytes;
  msg->pixel_format = format;
  msg->size = row_bytes * image.rows;
  msg->data.resize(static_cast<size_t>(msg->size));
  for (int r = 0; r < image.rows; ++r) {
    std::memcpy(msg->data.data() + static_cast<size_t>(r) * row_bytes, image.ptr(r), row_bytes);
  }
  return true;
}

bool FromImageMessage(const vsgrasp_lcm::image_t& msg, cv::Mat* bgr, std::string* error) {
  if (msg.width <= 0 || msg.height <= 0 || msg.width > kMaxImageSide ||
      msg.height > kMaxImageSide) {
    *error = "image size " + std::to_string(msg.width) + "x" + std::to_string(msg.height) +
             " out of range";
    return false;
  }
  if (msg.size < 0 || static_cast<size_t>(msg.size) != msg.data.size()) {
    *error = "size field " + std::to_string(msg.size) + " does not match " +
             std::to_string(msg.data.size()) + " data bytes";
    return false;
  }
  if (msg.pixel_format == vsgrasp_lcm::image_t::FORMAT_MJPEG) {
    cv::Mat decoded;
    try {
      decoded = cv::imdecode(cv::Mat(1, msg.size, CV_8UC1, const_cast<uint8_t*>(msg.data.data())),
                             cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      decoded.release();
    }
    if (decoded.empty()) {
      *error = "MJPEG data does not decode";
      return false;
    }
    if (decoded.cols != msg.width || decoded.rows != msg.height) {
      *error = "MJPEG decodes to " + std::to_string(decoded.cols) + "x" +
               std::to_string(decoded.rows) + ", message says " + std::to_string(msg.width) + "x" +
               std::to_string(msg.height);
      return false;
    }
    *bgr = decoded;
    return true;
  }
  int bytes_per_pixel, cv_type, conversion;
  switch (msg.pixel_format) {
    case vsgrasp_lcm::image_t::FORMAT_GRAY8:
      bytes_per_pixel = 1, cv_type = CV_8UC1, conversion = cv::COLOR_GRAY2BGR;
      break;
    case vsgrasp_lcm::image_t::FORMAT_RGB8:
      bytes_per_pixel = 3, cv_type = CV_8UC3, conversion = cv::COLOR_RGB2BGR;
      break;
    case vsgrasp_lcm::image_t::FORMAT_BGR8:
      bytes_per_pixel = 3, cv_type = CV_8UC3, conversion = -1;
      break;
    case vsgrasp_lcm::image_t::FORMAT_YUYV:
      if (msg.width % 2 != 0) {
        *error = "YUYV needs an even width";
        return false;
      }
      bytes_per_pixel = 2, cv_type = CV_8UC2, conversion = cv::COLOR_YUV2BGR_YUYV;
      break;
    default:
      *error = "unknown pixel format " + std::to_string(msg.pixel_format);
      return false;
  }
  const int64_t row_bytes = static_cast<int64_t>(msg.width) * bytes_per_pixel;
  if (msg.stride < row_bytes) {
    *error = "stride " + std::to_string(msg.stride) + " is less than a row (" +
             std::to_string(row_bytes) + " bytes)";
    return false;
  }
  const int64_t needed = static_cast<int64_t>(msg.stride) * (msg.height - 1) + row_bytes;
  if (static_cast<int64_t>(msg.size) < needed) {
    *error = "data holds " + std::to_string(msg.size) + " bytes, " + std::to_string(msg.width) +
             "x" + std::to_string(msg.height) + " needs " + std::to_string(needed);
    return false;
  }
  const cv::Mat view(msg.height, msg.width, cv_type, const_cast<uint8_t*>(msg.data.data()),
                     static_cast<size_t>(msg.stride));
  if (conversion < 0) {
    view.copyTo(*bgr);
  } else {
    cv::cvtColor(view, *bgr, conversion);
  }
  return true;
}

}  // namespace vsgrasp
