// vsgrasp-mark: writes a print-ready object mark at true scale (docs/method.md §1,
// common/mark/mark.h).
//
//   vsgrasp-mark --payload TEXT --diameter-mm 80 --out FILE.{svg,png,pdf}
//                [--dpi 300] [--margin-mm 0] [--embed-diameter]
//   vsgrasp-mark --apriltag ID --diameter-mm 80 --out FILE
//                [--payload TEXT --registry FILE.json [--replace]]
//
// SVG: vector, sized in mm. PNG: raster at --dpi with the physical size in its
// pHYs chunk. PDF: vector, through cairo when the build found it.
// --embed-diameter writes the payload's versioned form carrying D
// (";v1;Dddd", common/mark/payload.h). With --apriltag, --payload and --registry
// record the tag's payload in the registry file (created if missing; an id that
// already maps to another payload needs --replace). Exit 2 on any input error,
// with the reason.

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "common/io/cli.h"
#include "common/mark/mark.h"
#include "common/mark/payload.h"
#include "common/mark/registry.h"

#ifdef VSGRASP_HAVE_CAIRO
#include <cairo-pdf.h>
#include <cairo.h>
#endif

namespace vsgrasp {
namespace {

using cli::CliError;

constexpr const char* kUsage =
    "usage: vsgrasp-mark (--payload TEXT | --apriltag ID [--payload TEXT --registry FILE "
    "[--replace]]) --diameter-mm D --out FILE.{svg,png,pdf} [--dpi N] [--margin-mm M] "
    "[--embed-diameter]";

std::string Extension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void WriteFile(const std::string& path, const void* data, size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw CliError("cannot write " + path);
}

#ifdef VSGRASP_HAVE_CAIRO
void WritePdf(const MarkSpec& spec, const std::string& path) {
  const MarkVectorShapes s = MarkShapes(spec);
  constexpr double kPointsPerMm = 72.0 / 25.4;
  cairo_surface_t* surface = cairo_pdf_surface_create(path.c_str(), s.label_side_mm * kPointsPerMm,
                                                      s.label_side_mm * kPointsPerMm);
  cairo_t* cr = cairo_create(surface);
  cairo_scale(cr, kPointsPerMm, kPointsPerMm);  // draw in mm
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_source_rgb(cr, kMarkRingSrgb[0] / 255.0, kMarkRingSrgb[1] / 255.0,
                       kMarkRingSrgb[2] / 255.0);
  cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
  cairo_new_path(cr);
  cairo_arc(cr, s.center_mm, s.center_mm, s.outer_radius_mm, 0, 2 * M_PI);
  cairo_close_path(cr);
  cairo_new_sub_path(cr);
  cairo_arc(cr, s.center_mm, s.center_mm, s.inner_radius_mm, 0, 2 * M_PI);
  cairo_close_path(cr);
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (const cv::Rect2d& r : s.dark_rects_mm) cairo_rectangle(cr, r.x, r.y, r.width, r.height);
  cairo_fill(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t status = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw CliError("cannot write " + path + ": " + cairo_status_to_string(status));
  }
}
#endif

int Main(int argc, char** argv) {
  std::string payload_text, out_path, registry_path;
  bool have_payload = false, have_diameter = false, have_tag = false;
  bool embed_diameter = false, replace = false;
  double diameter_mm = 0, dpi = 300, margin_mm = 0;
  int tag_id = -1;
  for (cli::ArgReader args(argc, argv); args.Next();) {
    const std::string& arg = args.arg();
    if (arg == "--payload") {
      payload_text = args.Value();
      have_payload = true;
    } else if (arg == "--diameter-mm") {
      diameter_mm = cli::ParseFiniteDouble(args.Value(), "--diameter-mm");
      have_diameter = true;
    } else if (arg == "--out") {
      out_path = args.Value();
    } else if (arg == "--dpi") {
      dpi = cli::ParseFiniteDouble(args.Value(), "--dpi");
    } else if (arg == "--margin-mm") {
      margin_mm = cli::ParseFiniteDouble(args.Value(), "--margin-mm");
    } else if (arg == "--embed-diameter") {
      embed_diameter = true;
    } else if (arg == "--apriltag") {
      const double id = cli::ParseFiniteDouble(args.Value(), "--apriltag");
      if (id != static_cast<int>(id)) throw CliError("--apriltag: expected an integer id");
      tag_id = static_cast<int>(id);
      have_tag = true;
    } else if (arg == "--registry") {
      registry_path = args.Value();
    } else if (arg == "--replace") {
      replace = true;
    } else if (arg == "--help" || arg == "-h") {
      std::printf("%s\n", kUsage);
      return 0;
    } else {
      throw CliError("unknown argument '" + arg + "'\n" + kUsage);
    }
  }
  if (!have_diameter) throw CliError(std::string("--diameter-mm is required\n") + kUsage);
  if (out_path.empty()) throw CliError(std::string("--out is required\n") + kUsage);
  if (!have_tag && !have_payload)
    throw CliError(std::string("--payload or --apriltag is required\n") + kUsage);
  if (!(diameter_mm >= 5.0 && diameter_mm <= 2000.0)) {
    throw CliError("--diameter-mm must be in [5, 2000]");
  }
  if (!(dpi >= 50.0 && dpi <= 4800.0)) throw CliError("--dpi must be in [50, 4800]");
  if (!(margin_mm >= 0.0 && margin_mm <= 1000.0))
    throw CliError("--margin-mm must be in [0, 1000]");
  if (!registry_path.empty() && !(have_tag && have_payload)) {
    throw CliError("--registry needs --apriltag and --payload");
  }
  if (have_tag && have_payload && registry_path.empty()) {
    throw CliError("--apriltag with --payload needs --registry (the tag itself carries no text)");
  }

  if (have_payload) {
    PayloadDecodeResult decoded = DecodePayload(payload_text);
    if (!decoded.ok) throw CliError("invalid payload \"" + payload_text + "\": " + decoded.error);
    const int d_rounded = static_cast<int>(std::lround(diameter_mm));
    if (decoded.payload.diameter_mm && *decoded.payload.diameter_mm != d_rounded) {
      throw CliError("payload says D = " + std::to_string(*decoded.payload.diameter_mm) +
                     " mm but --diameter-mm is " + std::to_string(d_rounded));
    }
    if (embed_diameter) {
      if (std::abs(diameter_mm - d_rounded) > 1e-9) {
        throw CliError("--embed-diameter needs a whole number of mm");
      }
      decoded.payload.diameter_mm = d_rounded;
      decoded.payload.unknown_extension.clear();
      payload_text = EncodePayload(decoded.payload);
    }
  } else if (embed_diameter) {
    throw CliError("--embed-diameter needs --payload");
  }

  MarkSpec spec;
  spec.diameter_mm = diameter_mm;
  spec.margin_mm = margin_mm;
  if (have_tag) {
    spec.code = MarkCode::kAprilTag36h11;
    spec.apriltag_id = tag_id;
  } else {
    spec.code = MarkCode::kQr;
    spec.payload_text = payload_text;
  }
  try {
    ValidateMarkSpec(spec);
  } catch (const std::invalid_argument& e) {
    throw CliError(e.what());
  }

  // Check the registry before writing anything, so a refused update leaves no
  // half-done output behind.
  TagRegistry registry;
  if (!registry_path.empty()) {
    std::ifstream probe(registry_path);
    try {
      if (probe) registry = TagRegistry::Load(registry_path);
      const std::optional<std::string> old = registry.Lookup(tag_id);
      if (old && *old != payload_text && !replace) {
        throw CliError("registry " + registry_path + ": tag " + std::to_string(tag_id) +
                       " already maps to \"" + *old + "\" (use --replace)");
      }
      registry.Set(tag_id, payload_text);
    } catch (const std::invalid_argument& e) {
      throw CliError(e.what());
    }
  }

  const std::string ext = Extension(out_path);
  if (ext == "svg") {
    const std::string svg = MarkToSvg(spec);
    WriteFile(out_path, svg.data(), svg.size());
  } else if (ext == "png") {
    const cv::Mat image = RenderMark(spec, dpi / 25.4, 4);
    const std::vector<std::uint8_t> png = EncodePngWithDpi(image, dpi);
    WriteFile(out_path, png.data(), png.size());
  } else if (ext == "pdf") {
#ifdef VSGRASP_HAVE_CAIRO
    WritePdf(spec, out_path);
#else
    throw CliError("this build has no PDF output (cairo was not found); use .svg or .png");
#endif
  } else {
    throw CliError("--out must end in .svg, .png or .pdf, got '" + out_path + "'");
  }

  if (!registry_path.empty()) registry.Save(registry_path);
  std::fprintf(stderr, "vsgrasp-mark: wrote %s (D = %g mm%s)\n", out_path.c_str(), diameter_mm,
               have_payload ? (", payload " + payload_text).c_str() : "");
  return 0;
}

}  // namespace
}  // namespace vsgrasp

int main(int argc, char** argv) {
  return vsgrasp::cli::RunCli("vsgrasp-mark", vsgrasp::Main, argc, argv);
}
