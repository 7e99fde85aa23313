#pragma once

// Geometry and rendering of the object mark (docs/method.md §1), fixed so that marks are
// interchangeable: a filled blue annulus of outer diameter D and inner diameter
// 0.8 D, white inside, and at the centre, axis-aligned, a code symbol of side
// 0.5 D (its modules only: no quiet zone; the white ring interior plays that
// role). The code is a QR symbol carrying the payload text (common/mark/payload.h)
// or, in the AprilTag variant, a tag36h11 tag whose id maps to a payload in a
// registry file (common/mark/registry.h).
//
// Coordinates on the mark ("mark plane"): millimetres, origin at the ring
// centre, x to the right, y down (the same handedness as image pixels, so a
// fronto-parallel view maps x->u, y->v).

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace vsgrasp {

inline constexpr double kMarkInnerToOuterDiameter = 0.8;
inline constexpr double kMarkCodeSideToOuterDiameter = 0.5;
/// Nominal ring colour, sRGB (R, G, B).
inline constexpr std::array<std::uint8_t, 3> kMarkRingSrgb = {20, 60, 200};

/// QR error-correction level (ISO/IEC 18004): L, M, Q, H recover about 7, 15, 25
/// and 30 % of the codewords.
enum class QrEcLevel { kL, kM, kQ, kH };
const char* QrEcLevelName(QrEcLevel level);

enum class MarkCode { kQr, kAprilTag36h11 };

struct MarkSpec {
  double diameter_mm = 80.0;  // outer ring diameter D
  MarkCode code = MarkCode::kQr;
  std::string payload_text;            // the QR's text (kQr)
  QrEcLevel qr_level = QrEcLevel::kL;  // the QR's error correction (kQr)
  int apriltag_id = 0;                 // the tag36h11 id (kAprilTag36h11)
  /// White label border around the ring (mm); 0 = the label is the ring's square.
  double margin_mm = 0.0;
};

/// QR module grid of `text`: a square CV_8U matrix, 1 = dark module, 0 = light,
/// without quiet zone. Byte mode, error correction `level`, smallest version that
/// fits (at level L: version 1, 21 x 21, for the 15-byte canonical payload). Encoded by
/// OpenCV's cv::QRCodeEncoder. Throws std::invalid_argument if the text cannot be
/// encoded (empty, or longer than a version-40 symbol holds).
cv::Mat QrModules(const std::string& text, QrEcLevel level = QrEcLevel::kL);

/// tag36h11 module grid of tag `id` (0..586): 8 x 8 CV_8U (the black border and
/// the 6 x 6 data bits), 1 = dark, from libapriltag's family bitmaps. Throws
/// std::invalid_argument for an id outside the family.
cv::Mat AprilTagModules(int id);

/// Module grid of the mark's code (QrModules or AprilTagModules).
cv::Mat CodeModules(const MarkSpec& spec);

/// Throws std::invalid_argument unless the spec is printable: D in (0, 10000] mm,
/// margin >= 0, and the code encodable. (The payload's own rules are checked by
/// the caller, which knows whether it wants a payload at all.)
void ValidateMarkSpec(const MarkSpec& spec);

/// Side (mm) of the label: D + 2 margin.
double MarkLabelSideMm(const MarkSpec& spec);

/// A vector description shared by the SVG and PDF writers. Units mm; origin at
/// the label's top-left corner, y down.
struct MarkVectorShapes {
  double label_side_mm = 0;
  double center_mm = 0;  // ring centre (x = y)
  double outer_radius_mm = 0;
  double inner_radius_mm = 0;
  /// Dark rectangles (x, y, width, height) in mm: horizontal runs of dark
  /// modules merged, so a symbol is a few dozen rectangles.
  std::vector<cv::Rect2d> dark_rects_mm;
};
MarkVectorShapes MarkShapes(const MarkSpec& spec);

/// The mark as an SVG document, true scale (width/height in mm, viewBox in mm).
/// Ring: one path of two circles with fill-rule evenodd.
std::string MarkToSvg(const MarkSpec& spec);

/// Renders the label into a CV_8UC3 BGR image at `px_per_mm`, square of side
/// round(MarkLabelSideMm * px_per_mm) pixels, the ring centre at the image
/// centre. Anti-aliased by `supersample` x `supersample` samples per pixel
/// (averaged in sRGB values). Pixel (col, row) covers mark-plane x in
/// [col / px_per_mm - side/2, (col + 1) / px_per_mm - side/2), likewise y.
cv::Mat RenderMark(const MarkSpec& spec, double px_per_mm, int supersample = 4);

/// The 3x3 homography from mark-plane mm (centre origin) to pixel coordinates of
/// an image made by RenderMark(spec, px_per_mm) (pixel centres at integers).
cv::Matx33d MarkPlaneToRenderPixels(const MarkSpec& spec, double px_per_mm);

/// PNG bytes of `image` with a pHYs chunk recording `dpi` (pixels per metre =
/// round(dpi / 0.0254), unit metre). cv::imwrite has no option for pHYs, so the
/// chunk is spliced in after IHDR (the PNG spec allows pHYs anywhere before the
/// first IDAT), with its CRC-32 from zlib.
std::vector<std::uint8_t> EncodePngWithDpi(const cv::Mat& image, double dpi);

/// Reads the pHYs chunk of PNG bytes: pixels per metre (x), or 0 if absent.
std::uint32_t PngPixelsPerMetre(const std::vector<std::uint8_t>& png);

}  // namespace vsgrasp
