// vsgrasp-detect: finds the object marks in image files and prints
// one JSON line per image, in the order given:
//
//   vsgrasp-detect [--camera FILE] [--registry FILE] [--track] [--unordered-corners]
//                  [--grid-stride N] IMAGE...
//
//   {"image": PATH, "ms": float, "marks": [{"center_px": [u, v],
//     "center_normalized": [x, y], "m00": float,
//     "outer_ellipse": {"center_px": [u, v], "semi_axes_px": [a, b], "angle_rad": t},
//     "inner_ellipse": {...}, "flags": {"border_cut": b, "occluded": b, "code_failed": b},
//     "code_type": "qr" | "apriltag" | null, "apriltag_id": int (tags only),
//     "payload_raw": TEXT or null, "payload": {...} or null, "payload_error": TEXT (when
//     the text did not validate), "points": [{"id": int, "px": [u, v], "mark_mm": [x, y]
//     (when D is known)}, ...]}]}
//
// "ms" is the detector's time on that image (reading the file excluded). The
// camera file (common/io/camera_file.h; default ReferenceCamera()) gives K and
// distortion for center_normalized. An unreadable image prints
// {"image": PATH, "error": TEXT} and the run goes on; the exit status is then 1.
// Bad arguments: exit 2 with a one-line reason. Images are independent stills
// unless --track, which lets the detector reuse a code decoded at the same place
// in the previous image (perception/mark_detector.h).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/cli.h"
#include "common/mark/payload.h"
#include "common/mark/registry.h"
#include "perception/mark_detector.h"

namespace vsgrasp {
namespace {

using cli::CliError;
using nlohmann::json;

constexpr const char* kUsage =
    "usage: vsgrasp-detect [--camera FILE] [--registry FILE] [--track] [--unordered-corners] "
    "[--grid-stride N] IMAGE...";

json EllipseJson(const Ellipse& e) {
  return {{"center_px", {e.center.x, e.center.y}},
          {"semi_axes_px", {e.semi_major, e.semi_minor}},
          {"angle_rad", e.angle_rad}};
}

json PayloadJson(const Payload& p) {
  json j = {{"name", p.name},
            {"serial", std::string(1, p.serial)},
            {"length_cm", p.length_cm},
            {"width_cm", p.width_cm},
            {"height_cm", p.height_cm},
            {"material", MaterialName(p.material)},
            {"force", ForceName(p.force)},
            {"position", PositionName(p.position)},
            {"orientation", OrientationName(p.orientation)}};
  j["diameter_mm"] = p.diameter_mm ? json(*p.diameter_mm) : json(nullptr);
  if (!p.unknown_extension.empty()) j["unknown_extension"] = p.unknown_extension;
  return j;
}

json MarkJson(const MarkDetection& m, const CameraModel& camera) {
  // Normalized coordinates through K and the distortion (the detector's own
  // center_normalized uses K only).
  std::vector<cv::Point2d> in{m.ring.center_px}, out;
  cv::undistortPoints(in, out, cv::Mat(camera.K), camera.distortion);
  json j = {{"center_px", {m.ring.center_px.x, m.ring.center_px.y}},
            {"center_normalized", {out[0].x, out[0].y}},
            {"m00", m.ring.m00},
            {"outer_ellipse", EllipseJson(m.ring.outer)},
            {"inner_ellipse", EllipseJson(m.ring.inner)},
            {"flags",
             {{"border_cut", (m.flags & kMarkFlagBorderCut) != 0},
              {"occluded", (m.flags & kMarkFlagOccluded) != 0},
              {"code_failed", (m.flags & kMarkFlagCodeFailed) != 0}}}};
  j["code_type"] = m.code_type == CodeType::kQr         ? json("qr")
                   : m.code_type == CodeType::kAprilTag ? json("apriltag")
                                                        : json(nullptr);
  if (m.code_type == CodeType::kAprilTag) j["apriltag_id"] = m.apriltag_id;
  j["payload_raw"] = m.payload_raw ? json(*m.payload_raw) : json(nullptr);
  j["payload"] = m.payload.ok ? PayloadJson(m.payload.payload) : json(nullptr);
  if (!m.payload.ok && !m.payload.error.empty()) j["payload_error"] = m.payload.error;
  json points = json::array();
  for (const MarkPoint& p : m.points) {
    json pj = {{"id", p.id}, {"px", {p.px.x, p.px.y}}};
    if (p.mark_mm != cv::Point2d(0, 0)) pj["mark_mm"] = {p.mark_mm.x, p.mark_mm.y};
    points.push_back(pj);
  }
  j["points"] = points;
  return j;
}

int Run(int argc, char** argv) {
  CameraModel camera = ReferenceCamera();
  MarkDetectorConfig config;
  config.cache_codes = false;
  TagRegistry registry;
  std::vector<std::string> images;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--camera") {
      const std::string path = args.Value();
      // Checked first: OpenCV's FileStorage logs its own line for a missing file.
      if (!std::ifstream(path)) throw CliError("camera file " + path + ": cannot open it");
      try {
        camera = LoadCameraFile(path);
      } catch (const std::runtime_error& e) {
        throw CliError(e.what());
      }
    } else if (a == "--registry") {
      try {
        registry = TagRegistry::Load(args.Value());
      } catch (const std::invalid_argument& e) {
        throw CliError(e.what());
      }
    } else if (a == "--track") {
      config.cache_codes = true;
    } else if (a == "--unordered-corners") {
      config.code.unordered_corners = true;
    } else if (a == "--grid-stride") {
      const double s = cli::ParseFiniteDouble(args.Value(), "--grid-stride");
      if (s != std::floor(s) || s < 0 || s > 64)
        throw CliError("--grid-stride must be an integer in 0..64");
      config.code.module_grid_stride = int(s);
    } else if (a == "--help" || a == "-h") {
      std::printf("%s\n", kUsage);
      return 0;
    } else if (a.size() > 1 && a[0] == '-' && a != "-") {
      throw CliError("unknown option " + a + "; " + kUsage);
    } else {
      images.push_back(a);
    }
  }
  if (images.empty()) throw CliError(std::string("no image given; ") + kUsage);
  config.ring.K = camera.K;
  config.code.registry = &registry;
  MarkDetector detector(config);
  std::vector<MarkDetection> marks;
  int failures = 0;
  for (const std::string& path : images) {
    json line = {{"image", path}};
    cv::Mat image;
    try {
      image = cv::imread(path, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      image.release();  // reported below as unreadable
    }
    if (image.empty()) {
      line["error"] =
          "cannot read the image (missing, unreadable or not an image format OpenCV knows)";
      ++failures;
    } else {
      if (image.cols != camera.width || image.rows != camera.height) {
        std::fprintf(stderr, "vsgrasp-detect: warning: %s is %dx%d, the camera is %dx%d\n",
                     path.c_str(), image.cols, image.rows, camera.width, camera.height);
      }
      const auto t0 = std::chrono::steady_clock::now();
      const MarkDetectStatus status = detector.Detect(image, &marks);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (status != MarkDetectStatus::kOk) {
        line["error"] = "the detector rejected the image";
        ++failures;
      } else {
        line["ms"] = ms;
        json arr = json::array();
        for (const MarkDetection& m : marks) arr.push_back(MarkJson(m, camera));
        line["marks"] = arr;
      }
    }
    std::printf("%s\n", line.dump().c_str());
    std::fflush(stdout);
  }
  return failures ? 1 : 0;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  cv::setNumThreads(1);  // as vsgrasp-perception: "ms" is the one-core time the targets speak of
  return vsgrasp::cli::RunCli("vsgrasp-detect", vsgrasp::Run, argc, argv);
}
