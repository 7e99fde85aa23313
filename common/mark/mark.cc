#include "common/mark/mark.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <stdexcept>

namespace vsgrasp {
namespace {

// Dark module bounding box of an encoder output: the QR symbol proper, whatever
// quiet zone OpenCV's encoder added (2 modules in 4.6). The three finder patterns
// sit in three corners, so the dark bounding box is exactly the symbol.
cv::Mat CropToDarkBoundingBox(const cv::Mat& dark) {
  cv::Mat nz;
  cv::findNonZero(dark, nz);
  const cv::Rect box = cv::boundingRect(nz);
  return dark(box).clone();
}

}  // namespace

const char* QrEcLevelName(QrEcLevel level) {
  switch (level) {
    case QrEcLevel::kL:
      return "L";
    case QrEcLevel::kM:
      return "M";
    case QrEcLevel::kQ:
      return "Q";
    case QrEcLevel::kH:
      return "H";
  }
  return "?";
}

cv::Mat QrModules(const std::string& text, QrEcLevel level) {
  if (text.empty()) throw std::invalid_argument("QR payload text is empty");
  cv::QRCodeEncoder::Params params;
  switch (level) {
    case QrEcLevel::kL:
      params.correction_level = cv::QRCodeEncoder::CORRECT_LEVEL_L;
      break;
    case QrEcLevel::kM:
      params.correction_level = cv::QRCodeEncoder::CORRECT_LEVEL_M;
      break;
    case QrEcLevel::kQ:
      params.correction_level = cv::QRCodeEncoder::CORRECT_LEVEL_Q;
      break;
    case QrEcLevel::kH:
      params.correction_level = cv::QRCodeEncoder::CORRECT_LEVEL_H;
      break;
  }
  params.mode = cv::QRCodeEncoder::MODE_BYTE;
  params.version = 0;  // smallest that fits
  // A fresh encoder per text: OpenCV 4.6's encoder remembers the version it chose
  // for the previous text and then refuses a longer one.
  cv::Ptr<cv::QRCodeEncoder> encoder = cv::QRCodeEncoder::create(params);
  cv::Mat light;  // 255 = light module
  try {
    encoder->encode(text, light);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument("QR encoding of \"" + text + "\" failed: " + e.err);
  }
  if (light.empty() || light.type() != CV_8UC1) {
    throw std::invalid_argument("QR encoding of \"" + text + "\" returned no symbol");
  }
  cv::Mat dark = light == 0;
  dark = CropToDarkBoundingBox(dark);
  dark.setTo(1, dark);  // 255 -> 1
  // A QR symbol has 17 + 4 v modules per side.
  if (dark.rows != dark.cols || (dark.rows - 17) % 4 != 0 || dark.rows < 21) {
    throw std::invalid_argument("QR encoding produced a " + std::to_string(dark.cols) + "x" +
                                std::to_string(dark.rows) + " grid, not a QR symbol");
  }
  return dark;
}

cv::Mat AprilTagModules(int id) {
  apriltag_family_t* family = tag36h11_create();
  if (id < 0 || static_cast<std::uint32_t>(id) >= family->ncodes) {
    const std::uint32_t n = family->ncodes;
    tag36h11_destroy(family);
    throw std::invalid_argument("AprilTag id " + std::to_string(id) + " is outside tag36h11 (0.." +
                                std::to_string(n - 1) + ")");
  }
  image_u8_t* im = apriltag_to_image(family, id);
  // tag36h11: total_width 10 = a 1-module white border around the 8-module black
  // border that holds the 6 x 6 data bits. Keep the 8 x 8 (no quiet zone).
  const int total = family->total_width;
  const int inner = family->width_at_border;
  const int start = (total - inner) / 2;
  cv::Mat dark(inner, inner, CV_8UC1);
  for (int r = 0; r < inner; ++r)
    for (int c = 0; c < inner; ++c)
      dark.at<std::uint8_t>(r, c) = im->buf[(r + start) * im->stride + (c + start)] < 128 ? 1 : 0;
  image_u8_destroy(im);
  tag36h11_destroy(family);
  return dark;
}

cv::Mat CodeModules(const MarkSpec& spec) {
  return spec.code == MarkCode::kQr ? QrModules(spec.payload_text, spec.qr_level)
                                    : AprilTagModules(spec.apriltag_id);
}

void ValidateMarkSpec(const MarkSpec& spec) {
  if (!(spec.diameter_mm > 0.0 && spec.diameter_mm <= 10000.0)) {
    throw std::invalid_argument("mark diameter must be in (0, 10000] mm");
  }
  if (!(spec.margin_mm >= 0.0 && spec.margin_mm <= 10000.0)) {
    throw std::invalid_argument("mark margin must be in [0, 10000] mm");
  }
  CodeModules(spec);  // throws if the code cannot be made
}

double MarkLabelSideMm(const MarkSpec& spec) { return spec.diameter_mm + 2.0 * spec.margin_mm; }

MarkVectorShapes MarkShapes(const MarkSpec& spec) {
  ValidateMarkSpec(spec);
  MarkVectorShapes s;
  s.label_side_mm = MarkLabelSideMm(spec);
  s.center_mm = s.label_side_mm / 2.0;
  s.outer_radius_mm = spec.diameter_mm / 2.0;
  s.inner_radius_mm = kMarkInnerToOuterDiameter * spec.diameter_mm / 2.0;
  const cv::Mat modules = CodeModules(spec);
  const double side = kMarkCodeSideToOuterDiameter * spec.diameter_mm;
  const double module = side / modules.cols;
  const double x0 = s.center_mm - side / 2.0;
  for (int r = 0; r < modules.rows; ++r) {
    int c = 0;
    while (c < modules.cols) {
      if (!modules.at<std::uint8_t>(r, c)) {
        ++c;
        continue;
      }
      int end = c;
      while (end < modules.cols && modules.at<std::uint8_t>(r, end)) ++end;
      s.dark_rects_mm.emplace_back(x0 + c * module, x0 + r * module, (end - c) * module, module);
      c = end;
    }
  }
  return s;
}

std::string MarkToSvg(const MarkSpec& spec) {
  const MarkVectorShapes s = MarkShapes(spec);
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" "
                "width=\"%.4fmm\" height=\"%.4fmm\" viewBox=\"0 0 %.4f %.4f\">\n"
                "<!-- vsgrasp mark: outer ring diameter %.4f mm; print at 100%% scale -->\n"
                "<rect x=\"0\" y=\"0\" width=\"%.4f\" height=\"%.4f\" fill=\"#ffffff\"/>\n",
                s.label_side_mm, s.label_side_mm, s.label_side_mm, s.label_side_mm,
                spec.diameter_mm, s.label_side_mm, s.label_side_mm);
  out += buf;
  // Each circle as two half arcs; evenodd makes the inner circle a hole.
  const double c = s.center_mm;
  std::snprintf(buf, sizeof(buf),
                "<path fill=\"rgb(%d,%d,%d)\" fill-rule=\"evenodd\" d=\""
                "M %.4f %.4f A %.4f %.4f 0 1 0 %.4f %.4f A %.4f %.4f 0 1 0 %.4f %.4f Z "
                "M %.4f %.4f A %.4f %.4f 0 1 0 %.4f %.4f A %.4f %.4f 0 1 0 %.4f %.4f Z\"/>\n",
                kMarkRingSrgb[0], kMarkRingSrgb[1], kMarkRingSrgb[2], c - s.outer_radius_mm, c,
                s.outer_radius_mm, s.outer_radius_mm, c + s.outer_radius_mm, c, s.outer_radius_mm,
                s.outer_radius_mm, c - s.outer_radius_mm, c, c - s.inner_radius_mm, c,
                s.inner_radius_mm, s.inner_radius_mm, c + s.inner_radius_mm, c, s.inner_radius_mm,
                s.inner_radius_mm, c - s.inner_radius_mm, c);
  out += buf;
  // crispEdges: no anti-aliasing seams between adjacent module rectangles.
  out += "<g fill=\"#000000\" shape-rendering=\"crispEdges\">\n";
  for (const cv::Rect2d& r : s.dark_rects_mm) {
    std::snprintf(buf, sizeof(buf),
                  "<rect x=\"%.4f\" y=\"%.4f\" width=\"%.4f\" height=\"%.4f\"/>\n", r.x, r.y,
                  r.width, r.height);
    out += buf;
  }
  out += "</g>\n</svg>\n";
  return out;
}

cv::Matx33d MarkPlaneToRenderPixels(const MarkSpec& spec, double px_per_mm) {
  const double side_px = std::round(MarkLabelSideMm(spec) * px_per_mm);
  // Pixel centres at integers: u = x * ppm + side_px / 2 - 0.5.
  return cv::Matx33d(px_per_mm, 0, side_px / 2.0 - 0.5, 0, px_per_mm, side_px / 2.0 - 0.5, 0, 0, 1);
}

cv::Mat RenderMark(const MarkSpec& spec, double px_per_mm, int supersample) {
  if (!(px_per_mm > 0.0) || supersample < 1 || supersample > 16) {
    throw std::invalid_argument("RenderMark: px_per_mm must be > 0 and supersample in 1..16");
  }
  ValidateMarkSpec(spec);
  const int side_px = static_cast<int>(std::round(MarkLabelSideMm(spec) * px_per_mm));
  if (side_px < 1 || side_px > 20000) {
    throw std::invalid_argument("RenderMark: image side " + std::to_string(side_px) +
                                " px is out of range 1..20000");
  }
  const cv::Mat modules = CodeModules(spec);
  const double r_out = spec.diameter_mm / 2.0;
  const double r_in = kMarkInnerToOuterDiameter * r_out;
  const double r_out2 = r_out * r_out, r_in2 = r_in * r_in;
  const double code_half = kMarkCodeSideToOuterDiameter * spec.diameter_mm / 2.0;
  const double module_mm = 2.0 * code_half / modules.cols;
  const double half_px = side_px / 2.0;
  // BGR of the three materials.
  const double ring_bgr[3] = {double(kMarkRingSrgb[2]), double(kMarkRingSrgb[1]),
                              double(kMarkRingSrgb[0])};
  cv::Mat image(side_px, side_px, CV_8UC3);
  const int n = supersample;
  const double inv_samples = 1.0 / (n * n);
  for (int row = 0; row < side_px; ++row) {
    auto* out = image.ptr<cv::Vec3b>(row);
    for (int col = 0; col < side_px; ++col) {
      double acc[3] = {0, 0, 0};
      for (int sy = 0; sy < n; ++sy) {
        const double y = (row + (sy + 0.5) / n - half_px) / px_per_mm;
        for (int sx = 0; sx < n; ++sx) {
          const double x = (col + (sx + 0.5) / n - half_px) / px_per_mm;
          const double rr = x * x + y * y;
          if (rr <= r_out2 && rr >= r_in2) {
            for (int k = 0; k < 3; ++k) acc[k] += ring_bgr[k];
            continue;
          }
          bool dark = false;
          if (std::abs(x) < code_half && std::abs(y) < code_half) {
            const int mc = std::min(modules.cols - 1, int((x + code_half) / module_mm));
            const int mr = std::min(modules.rows - 1, int((y + code_half) / module_mm));
            dark = modules.at<std::uint8_t>(mr, mc) != 0;
          }
          if (!dark) {
            for (int k = 0; k < 3; ++k) acc[k] += 255.0;
          }
        }
      }
      out[col] = cv::Vec3b(cv::saturate_cast<std::uint8_t>(acc[0] * inv_samples),
                           cv::saturate_cast<std::uint8_t>(acc[1] * inv_samples),
                           cv::saturate_cast<std::uint8_t>(acc[2] * inv_samples));
    }
  }
  return image;
}

namespace {

void PutBigEndian32(std::uint32_t v, std::uint8_t* p) {
  p[0] = std::uint8_t(v >> 24);
  p[1] = std::uint8_t(v >> 16);
  p[2] = std::uint8_t(v >> 8);
  p[3] = std::uint8_t(v);
}

std::uint32_t GetBigEndian32(const std::uint8_t* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) |
         std::uint32_t(p[3]);
}

constexpr size_t kPngSignatureBytes = 8;

}  // namespace

std::vector<std::uint8_t> EncodePngWithDpi(const cv::Mat& image, double dpi) {
  if (!(dpi > 0.0 && dpi < 1e6)) throw std::invalid_argument("PNG dpi must be in (0, 1e6)");
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error("PNG encoding failed");
  // Layout: signature (8) | IHDR: length (4) type (4) data (13) crc (4) | ...
  const size_t ihdr_end = kPngSignatureBytes + 4 + 4 + 13 + 4;
  if (png.size() < ihdr_end || std::string(png.begin() + 12, png.begin() + 16) != "IHDR") {
    throw std::runtime_error("unexpected PNG layout from the encoder");
  }
  const std::uint32_t ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
  std::uint8_t chunk[4 + 4 + 9 + 4];
  PutBigEndian32(9, chunk);
  chunk[4] = 'p';
  chunk[5] = 'H';
  chunk[6] = 'Y';
  chunk[7] = 's';
  PutBigEndian32(ppm, chunk + 8);
  PutBigEndian32(ppm, chunk + 12);
  chunk[16] = 1;  // unit: metre
  // The CRC covers the chunk type and data, not the length.
  const std::uint32_t crc = static_cast<std::uint32_t>(crc32(0L, chunk + 4, 4 + 9));
  PutBigEndian32(crc, chunk + 17);
  png.insert(png.begin() + ihdr_end, chunk, chunk + sizeof(chunk));
  return png;
}

std::uint32_t PngPixelsPerMetre(const std::vector<std::uint8_t>& png) {
  size_t at = kPngSignatureBytes;
  while (at + 12 <= png.size()) {
    const std::uint32_t length = GetBigEndian32(&png[at]);
    const std::string type(png.begin() + at + 4, png.begin() + at + 8);
    if (type == "pHYs" && length == 9 && at + 8 + 9 <= png.size()) {
      if (png[at + 16] != 1) return 0;  // unit unknown: aspect ratio only
      return GetBigEndian32(&png[at + 8]);
    }
    if (type == "IDAT" || type == "IEND") return 0;
    at += 12 + static_cast<size_t>(length);
  }
  return 0;
}

}  // namespace vsgrasp
