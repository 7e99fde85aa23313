// vsgrasp-calibrate-camera: intrinsics and distortion from images of a
// checkerboard or an AprilTag grid (tag36h11) (Zhang's method, docs/method.md §5),
// written as the OpenCV YAML camera
// file every tool reads with --camera. A thin shell over
// tools/calibrate_camera/calibrate_camera.h.
//
// Exit status: 0 calibrated (and written with --out); 1 refused (too few
// images show the board, or the RMS is above --max-rms-px; nothing written);
// 2 bad arguments or an output file that cannot be written.

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "common/io/camera_file.h"
#include "common/io/cli.h"
#include "tools/calibrate_camera/calibrate_camera.h"

namespace {

constexpr char kUsage[] =
    "usage: vsgrasp-calibrate-camera --board checkerboard --cols N --rows M --square-mm S\n"
    "                                [options] IMAGE...\n"
    "       vsgrasp-calibrate-camera --board apriltag --cols N --rows M --tag-mm T --spacing-mm G\n"
    "                                [--first-id K] [options] IMAGE...\n"
    "  --cols N, --rows M  checkerboard: INNER corners (4x4 squares = 3x3 inner corners);\n"
    "                      apriltag: tags per row and column (ids K, K+1, ... row by row)\n"
    "  --square-mm S       checkerboard: side of one square in mm\n"
    "  --tag-mm T          apriltag: side of a tag's black border square in mm\n"
    "  --spacing-mm G      apriltag: white gap between neighbouring tags in mm\n"
    "  --first-id K        apriltag: id of the top-left tag (default 0)\n"
    "  --out FILE          write the camera file (OpenCV YAML) there\n"
    "  --max-rms-px R      refuse a calibration whose reprojection RMS exceeds R (default 1.0)\n"
    "  --min-images N      refuse with fewer than N images showing the board (default 3, >= 3)\n"
    "  --distortion MODEL  coefficients to fit: none, k1k2, k1k2p1p2 (default), k1k2p1p2k3\n"
    "Prints a JSON summary on stdout. Exit 0 calibrated, 1 refused, 2 bad arguments.\n";

using vsgrasp::cli::CliError;

int ParseInt(const std::string& text, const std::string& what, int min_value) {
  const double v = vsgrasp::cli::ParseFiniteDouble(text, what);
  if (v != std::floor(v) || v < min_value || v > 1e6) {
    throw CliError(what + " must be an integer >= " + std::to_string(min_value) + ", got '" + text +
                   "'");
  }
  return static_cast<int>(v);
}

nlohmann::json MatrixJson(const cv::Matx33d& K) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({K(r, 0), K(r, 1), K(r, 2)});
  return rows;
}

int Run(int argc, char** argv) {
  // OpenCV logs its own lines on stderr for an unreadable image or output
  // file; this tool reports those itself (a rejected image, one error line).
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  std::string board_type, out;
  vsgrasp::CheckerboardSpec board;
  vsgrasp::AprilGridSpec grid;
  vsgrasp::CalibrationOptions options;
  bool have_cols = false, have_rows = false, have_square = false, have_tag = false,
       have_spacing = false;
  std::vector<std::string> paths;
  for (vsgrasp::cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& a = args.arg();
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--board") {
      board_type = args.Value();
    } else if (a == "--cols") {
      board.cols = grid.cols = ParseInt(args.Value(), "--cols", 1);
      have_cols = true;
    } else if (a == "--rows") {
      board.rows = grid.rows = ParseInt(args.Value(), "--rows", 1);
      have_rows = true;
    } else if (a == "--tag-mm") {
      grid.tag_size_mm = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--tag-mm");
      if (grid.tag_size_mm <= 0) throw CliError("--tag-mm must be > 0");
      have_tag = true;
    } else if (a == "--spacing-mm") {
      grid.spacing_mm = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--spacing-mm");
      if (grid.spacing_mm < 0) throw CliError("--spacing-mm must be >= 0");
      have_spacing = true;
    } else if (a == "--first-id") {
      grid.first_id = ParseInt(args.Value(), "--first-id", 0);
    } else if (a == "--square-mm") {
      board.square_mm = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--square-mm");
      if (board.square_mm <= 0) throw CliError("--square-mm must be > 0");
      have_square = true;
    } else if (a == "--out") {
      out = args.Value();
      if (out.empty()) throw CliError("--out needs a file name");
    } else if (a == "--max-rms-px") {
      options.max_rms_px = vsgrasp::cli::ParseFiniteDouble(args.Value(), "--max-rms-px");
      if (options.max_rms_px <= 0) throw CliError("--max-rms-px must be > 0");
    } else if (a == "--min-images") {
      options.min_images = ParseInt(args.Value(), "--min-images", 3);
    } else if (a == "--distortion") {
      const std::string m = args.Value();
      if (m == "none") {
        options.distortion = vsgrasp::DistortionModel::kNone;
      } else if (m == "k1k2") {
        options.distortion = vsgrasp::DistortionModel::kRadial2;
      } else if (m == "k1k2p1p2") {
        options.distortion = vsgrasp::DistortionModel::kRadial2Tangential;
      } else if (m == "k1k2p1p2k3") {
        options.distortion = vsgrasp::DistortionModel::kRadial3Tangential;
      } else {
        throw CliError("--distortion must be none, k1k2, k1k2p1p2 or k1k2p1p2k3, got '" + m + "'");
      }
    } else if (a.size() > 1 && a[0] == '-') {
      throw CliError("unknown argument '" + a + "' (see --help)");
    } else {
      paths.push_back(a);
    }
  }
  if (board_type.empty()) throw CliError("--board is required (checkerboard or apriltag)");
  const bool apriltag = board_type == "apriltag";
  if (board_type != "checkerboard" && !apriltag) {
    throw CliError("--board must be checkerboard or apriltag, got '" + board_type + "'");
  }
  if (apriltag) {
    if (!have_cols || !have_rows || !have_tag || !have_spacing) {
      throw CliError(
          "--cols, --rows, --tag-mm and --spacing-mm are required with --board apriltag");
    }
    if (grid.cols * grid.rows < 2) throw CliError("the grid needs at least 2 tags");
    if (grid.first_id + grid.cols * grid.rows > 587) {
      throw CliError("tag36h11 has ids 0..586: --first-id + cols * rows must be <= 587");
    }
  } else {
    if (!have_cols || !have_rows || !have_square) {
      throw CliError("--cols, --rows and --square-mm are required");
    }
    if (board.cols < 2 || board.rows < 2)
      throw CliError("--cols and --rows must be >= 2 for a checkerboard");
    if (board.cols * board.rows < 5) throw CliError("the board needs at least 5 inner corners");
  }
  if (paths.empty()) throw CliError("give at least one IMAGE (see --help)");

  std::vector<vsgrasp::CalibrationImage> images;
  images.reserve(paths.size());
  for (const std::string& p : paths) {
    vsgrasp::CalibrationImage image;
    image.name = p;
    try {
      image.image = cv::imread(p, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception&) {
      image.image.release();  // reported as unreadable below
    }
    images.push_back(std::move(image));
  }

  const vsgrasp::CalibrationResult result =
      apriltag ? vsgrasp::CalibrateFromAprilGrid(images, grid, options)
               : vsgrasp::CalibrateFromCheckerboard(images, board, options);

  nlohmann::json summary;
  const bool fitted = result.status != vsgrasp::CalibrationStatus::kTooFewImages;
  summary["rms_px"] = fitted ? nlohmann::json(result.rms_px) : nlohmann::json(nullptr);
  summary["images_used"] = result.images_used;
  nlohmann::json rejected = nlohmann::json::array();
  nlohmann::json per_image = nlohmann::json::array();
  for (const vsgrasp::ImageReport& r : result.images) {
    if (r.used) {
      per_image.push_back({{"image", r.name}, {"rms_px", r.rms_px}});
    } else if (!r.reject_reason.empty()) {
      rejected.push_back({{"image", r.name}, {"reason", r.reject_reason}});
    }
  }
  summary["images_rejected"] = rejected;
  summary["per_image"] = per_image;
  if (fitted) {
    summary["K"] = MatrixJson(result.camera.K);
    std::vector<double> d(result.camera.distortion.begin<double>(),
                          result.camera.distortion.end<double>());
    summary["distortion"] = d;
    summary["image_size"] = {result.camera.width, result.camera.height};
  } else {
    summary["K"] = nullptr;
    summary["distortion"] = nullptr;
  }
  summary["out"] = nullptr;

  if (result.status != vsgrasp::CalibrationStatus::kOk) {
    summary["error"] = result.message;
    std::printf("%s\n", summary.dump().c_str());
    std::fprintf(stderr, "vsgrasp-calibrate-camera: refused: %s%s\n", result.message.c_str(),
                 out.empty() ? "" : "; nothing written");
    return 1;
  }
  if (!out.empty()) {
    try {
      vsgrasp::SaveCameraFile(out, result.camera);
    } catch (const std::exception& e) {
      throw CliError(e.what());
    }
    summary["out"] = out;
  }
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-calibrate-camera", Run, argc, argv);
}
