#include "common/mark/mark.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/wechat_qrcode.hpp>
#include <string>

#include "common/mark/registry.h"

namespace vsgrasp {
namespace {

constexpr const char* kExample = "Cu108*08*12gMmf";

MarkSpec QrSpec(const std::string& text, double d_mm = 80.0) {
  MarkSpec s;
  s.diameter_mm = d_mm;
  s.payload_text = text;
  return s;
}

// The 7x7 finder pattern: dark ring, light ring, dark 3x3 core.
bool IsFinderAt(const cv::Mat& m, int r0, int c0) {
  for (int r = 0; r < 7; ++r)
    for (int c = 0; c < 7; ++c) {
      const int ring = std::max(std::abs(r - 3), std::abs(c - 3));
      const bool dark = ring != 2;
      if ((m.at<std::uint8_t>(r0 + r, c0 + c) != 0) != dark) return false;
    }
  return true;
}

TEST(MarkTest, CanonicalPayloadIsAVersion1QrWithoutQuietZone) {
  const cv::Mat m = QrModules(kExample);
  ASSERT_EQ(m.rows, 21);
  ASSERT_EQ(m.cols, 21);
  EXPECT_TRUE(IsFinderAt(m, 0, 0));
  EXPECT_TRUE(IsFinderAt(m, 0, 14));
  EXPECT_TRUE(IsFinderAt(m, 14, 0));
  EXPECT_FALSE(IsFinderAt(m, 14, 14));
  // The versioned form needs version 2 (25 modules), also after an earlier call
  // (OpenCV's encoder must not carry the previous version over).
  EXPECT_EQ(QrModules("Cu108*08*12gMmf;v1;D080").rows, 25);
  EXPECT_EQ(QrModules(kExample).rows, 21);
  EXPECT_THROW(QrModules(""), std::invalid_argument);
}

TEST(MarkTest, RenderedQrMarkDecodesWithAnIndependentDecoder) {
  for (const std::string& text : {std::string(kExample), std::string("Cu108*08*12gMmf;v1;D080")}) {
    const cv::Mat image = RenderMark(QrSpec(text), 4.0);  // 320 px
    cv::wechat_qrcode::WeChatQRCode decoder;
    const std::vector<std::string> found = decoder.detectAndDecode(image);
    ASSERT_EQ(found.size(), 1u) << text;
    EXPECT_EQ(found[0], text);
  }
}

TEST(MarkTest, RenderedGeometryMatchesTheSpecification) {
  const double ppm = 5.0;
  const MarkSpec spec = QrSpec(kExample, 80.0);
  const cv::Mat image = RenderMark(spec, ppm, 1);
  ASSERT_EQ(image.rows, 400);
  ASSERT_EQ(image.cols, 400);
  const cv::Matx33d H = MarkPlaneToRenderPixels(spec, ppm);
  auto pixel_at_mm = [&](double x, double y) {
    const cv::Vec3d p = H * cv::Vec3d(x, y, 1);
    return image.at<cv::Vec3b>(int(std::lround(p[1] / p[2])), int(std::lround(p[0] / p[2])));
  };
  const cv::Vec3b blue(kMarkRingSrgb[2], kMarkRingSrgb[1], kMarkRingSrgb[0]);
  const cv::Vec3b white(255, 255, 255);
  for (double angle = 0; angle < 6.28; angle += 0.3) {
    const double c = std::cos(angle), s = std::sin(angle);
    EXPECT_EQ(pixel_at_mm(36 * c, 36 * s), blue);  // ring middle: radius 0.45 D
    EXPECT_EQ(pixel_at_mm(39.2 * c, 39.2 * s), blue);
    EXPECT_EQ(pixel_at_mm(32.8 * c, 32.8 * s), blue);
    EXPECT_EQ(pixel_at_mm(31.0 * c, 31.0 * s), white);  // inside the inner edge 0.4 D
    EXPECT_EQ(pixel_at_mm(29.0 * c, 29.0 * s), white);  // beyond the code corner 0.354 D
  }
  // Code side 0.5 D = 40 mm: the top-left finder's dark corner is at (-20, -20).
  EXPECT_EQ(pixel_at_mm(-19.5, -19.5), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(pixel_at_mm(-20.5, -19.5), white);
  EXPECT_EQ(pixel_at_mm(19.5, -19.5), cv::Vec3b(0, 0, 0));  // top-right finder
  EXPECT_EQ(pixel_at_mm(-19.5, 19.5), cv::Vec3b(0, 0, 0));  // bottom-left finder
  // Outside the ring, the label (here without margin: only the corners) is white.
  EXPECT_EQ(image.at<cv::Vec3b>(0, 0), white);
}

TEST(MarkTest, MarginWidensTheLabelOnly) {
  MarkSpec spec = QrSpec(kExample, 60.0);
  spec.margin_mm = 5.0;
  EXPECT_DOUBLE_EQ(MarkLabelSideMm(spec), 70.0);
  const cv::Mat image = RenderMark(spec, 2.0, 2);
  EXPECT_EQ(image.cols, 140);
  const cv::Matx33d H = MarkPlaneToRenderPixels(spec, 2.0);
  EXPECT_NEAR(H(0, 2), 69.5, 1e-12);
}

TEST(MarkTest, AprilTagVariantIsDetectedWithItsId) {
  MarkSpec spec;
  spec.diameter_mm = 80.0;
  spec.code = MarkCode::kAprilTag36h11;
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  for (int id : {0, 7, 123, 586}) {
    spec.apriltag_id = id;
    const cv::Mat modules = AprilTagModules(id);
    ASSERT_EQ(modules.rows, 8);
    // The border is all dark.
    EXPECT_EQ(cv::countNonZero(modules.row(0)), 8);
    EXPECT_EQ(cv::countNonZero(modules.col(7)), 8);
    cv::Mat gray;
    cv::cvtColor(RenderMark(spec, 3.0), gray, cv::COLOR_BGR2GRAY);
    image_u8_t im{gray.cols, gray.rows, static_cast<int32_t>(gray.step), gray.data};
    zarray_t* detections = apriltag_detector_detect(detector, &im);
    ASSERT_EQ(zarray_size(detections), 1) << "id " << id;
    apriltag_detection_t* det;
    zarray_get(detections, 0, &det);
    EXPECT_EQ(det->id, id);
    // Tag centre at the ring centre (image centre, pixel-centre convention).
    EXPECT_NEAR(det->c[0], 119.5, 0.5);
    EXPECT_NEAR(det->c[1], 119.5, 0.5);
    apriltag_detections_destroy(detections);
  }
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
  EXPECT_THROW(AprilTagModules(587), std::invalid_argument);
  EXPECT_THROW(AprilTagModules(-1), std::invalid_argument);
}

TEST(MarkTest, SvgIsTrueScaleAndCoversExactlyTheDarkModules) {
  const MarkSpec spec = QrSpec(kExample, 80.0);
  const std::string svg = MarkToSvg(spec);
  EXPECT_NE(svg.find("width=\"80.0000mm\""), std::string::npos);
  EXPECT_NE(svg.find("viewBox=\"0 0 80.0000 80.0000\""), std::string::npos);
  EXPECT_NE(svg.find("fill-rule=\"evenodd\""), std::string::npos);
  EXPECT_NE(svg.find("rgb(20,60,200)"), std::string::npos);
  const MarkVectorShapes shapes = MarkShapes(spec);
  EXPECT_DOUBLE_EQ(shapes.outer_radius_mm, 40.0);
  EXPECT_DOUBLE_EQ(shapes.inner_radius_mm, 32.0);
  const cv::Mat modules = QrModules(kExample);
  const double module_mm = 40.0 / 21.0;
  double area = 0;
  for (const cv::Rect2d& r : shapes.dark_rects_mm) {
    area += r.area();
    EXPECT_GE(r.x, 20.0 - 1e-9);
    EXPECT_LE(r.x + r.width, 60.0 + 1e-9);
  }
  EXPECT_NEAR(area, cv::countNonZero(modules) * module_mm * module_mm, 1e-9);
  // One <rect> per merged run, plus the white background.
  size_t rects = 0;
  for (size_t at = svg.find("<rect"); at != std::string::npos; at = svg.find("<rect", at + 1))
    ++rects;
  EXPECT_EQ(rects, shapes.dark_rects_mm.size() + 1);
}

TEST(MarkTest, PngRecordsThePhysicalSize) {
  const cv::Mat image = RenderMark(QrSpec(kExample, 20.0), 300 / 25.4, 1);
  const std::vector<std::uint8_t> png = EncodePngWithDpi(image, 300);
  EXPECT_EQ(PngPixelsPerMetre(png), 11811u);  // 300 dpi
  const cv::Mat back = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), image.size());
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
  std::vector<std::uint8_t> plain;
  cv::imencode(".png", image, plain);
  EXPECT_EQ(PngPixelsPerMetre(plain), 0u);
}

TEST(RegistryTest, RoundTripsAndValidates) {
  TagRegistry registry;
  registry.Set(3, kExample);
  registry.Set(586, "Bo201*07*25pLua;v1;D060");
  EXPECT_EQ(registry.Lookup(3).value(), kExample);
  EXPECT_FALSE(registry.Lookup(4).has_value());
  const TagRegistry back = TagRegistry::FromJson(registry.ToJson());
  EXPECT_EQ(back.entries(), registry.entries());

  const std::string path = ::testing::TempDir() + "/vsgrasp_registry_test.json";
  registry.Save(path);
  EXPECT_EQ(TagRegistry::Load(path).entries(), registry.entries());
  std::remove(path.c_str());

  EXPECT_THROW(registry.Set(587, kExample), std::invalid_argument);
  EXPECT_THROW(registry.Set(-1, kExample), std::invalid_argument);
  try {
    registry.Set(1, "Cu108*08*12gMmX");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("orientation"), std::string::npos) << e.what();
  }
  using nlohmann::json;
  EXPECT_THROW(TagRegistry::FromJson(json::parse(R"({"family":"tag25h9","tags":[]})")),
               std::invalid_argument);
  EXPECT_THROW(TagRegistry::FromJson(json::parse(
                   R"({"family":"tag36h11","tags":[{"id":1,"payload":"Cu108*08*12gMmf"},
                                                   {"id":1,"payload":"Cu208*08*12gMmf"}]})")),
               std::invalid_argument);
  EXPECT_THROW(TagRegistry::FromJson(json::parse(R"({"family":"tag36h11","tags":[{"id":"1"}]})")),
               std::invalid_argument);
  EXPECT_THROW(TagRegistry::Load("/nonexistent/registry.json"), std::invalid_argument);
}

}  // namespace
}  // namespace vsgrasp
