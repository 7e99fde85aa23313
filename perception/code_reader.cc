#include "perception/code_reader.h"

#include <zbar.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <opencv2/wechat_qrcode.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "common/mark/mark.h"
#include "common/mark/payload.h"
#include "perception/qr_decode.h"

namespace vsgrasp {

const char* QrDecoderName(QrDecoder d) {
  switch (d) {
    case QrDecoder::kGrid:
      return "grid";
    case QrDecoder::kWeChat:
      return "wechat";
    case QrDecoder::kZbar:
      return "zbar";
    case QrDecoder::kWeChatThenZbar:
      return "wechat+zbar";
  }
  return "?";
}

const char* CodeReadStatusName(CodeReadStatus s) {
  switch (s) {
    case CodeReadStatus::kDecoded:
      return "decoded";
    case CodeReadStatus::kNoCode:
      return "no_code";
    case CodeReadStatus::kFailed:
      return "failed";
    case CodeReadStatus::kBadInput:
      return "bad_input";
  }
  return "?";
}

namespace {

// The inner white disc has radius 0.4 D; the code square half side is 0.25 D.
constexpr double kInnerRadius = 0.5 * kMarkInnerToOuterDiameter;  // 0.4
constexpr double kCodeHalf = 0.5 * kMarkCodeSideToOuterDiameter;  // 0.25
constexpr double kWhiteFillRadius = kInnerRadius - 0.015;         // blue starts at 0.4
constexpr double kCodeRegionRadius = 0.34;  // gradients for the angle: inside, clear of the ring

Eigen::Matrix3d ToEigen(const cv::Matx33d& m) {
  Eigen::Matrix3d e;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) e(r, c) = m(r, c);
  return e;
}
cv::Matx33d ToCv(const Eigen::Matrix3d& e) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = e(r, c);
  return m;
}
inline cv::Point2d Apply(const cv::Matx33d& H, double x, double y) {
  const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  return {(H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w, (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w};
}
cv::Matx33d Rotation(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return cv::Matx33d(c, -s, 0, s, c, 0, 0, 0, 1);
}

// Bilinear sample of a CV_8U image, (x, y) with pixel centres at integers;
// clamped at the border. No bounds surprises: callers pass finite points.
inline float Bilinear(const cv::Mat& img, double x, double y) {
  x = std::clamp(x, 0.0, img.cols - 1.001);
  y = std::clamp(y, 0.0, img.rows - 1.001);
  const int x0 = int(x), y0 = int(y);
  const float fx = float(x - x0), fy = float(y - y0);
  const uchar* p0 = img.ptr<uchar>(y0) + x0;
  const uchar* p1 = p0 + img.step[0];
  return (1 - fy) * ((1 - fx) * p0[0] + fx * p0[1]) + fy * ((1 - fx) * p1[0] + fx * p1[1]);
}

// Step 2's warp: patch pixel (c, r) = the bilinear sample of `src` at
// src_H_patch (c, r), borders replicated, rounded to the nearest grey level;
// only on each patch row's span [c0, c1) (the white disc: the reader paints
// everything outside it white). cv::warpPerspective does the same on the
// whole square, on coordinates quantised to 1/32 px, at ~5 ns a pixel with
// its per-block coordinate maps (~95 us per 136 px patch, thread CPU, one
// thread); this is one division and one bilinear lookup per pixel.
void WarpSpans(const cv::Mat& src, const cv::Matx33d& src_H_patch,
               const std::vector<std::array<int, 2>>& spans, cv::Mat* patch) {
  const cv::Matx33d& M = src_H_patch;
  const float max_x = float(src.cols - 1), max_y = float(src.rows - 1);
  for (int r = 0; r < patch->rows; ++r) {
    uchar* out = patch->ptr<uchar>(r);
    const int c0 = spans[size_t(r)][0], c1 = spans[size_t(r)][1];
    double X = M(0, 0) * c0 + M(0, 1) * r + M(0, 2);
    double Y = M(1, 0) * c0 + M(1, 1) * r + M(1, 2);
    double W = M(2, 0) * c0 + M(2, 1) * r + M(2, 2);
    for (int c = c0; c < c1; ++c, X += M(0, 0), Y += M(1, 0), W += M(2, 0)) {
      const double iw = 1.0 / W;
      const float x = std::clamp(float(X * iw), 0.0f, max_x),
                  y = std::clamp(float(Y * iw), 0.0f, max_y);
      const int x0 = int(x), y0 = int(y);
      const int x1 = std::min(x0 + 1, src.cols - 1);
      const uchar* p0 = src.ptr<uchar>(y0);
      const uchar* p1 = src.ptr<uchar>(std::min(y0 + 1, src.rows - 1));
      const float fx = x - float(x0), fy = y - float(y0);
      const float top = float(p0[x0]) + fx * (float(p0[x1]) - float(p0[x0]));
      const float bottom = float(p1[x0]) + fx * (float(p1[x1]) - float(p1[x0]));
      out[c] = uchar(top + fy * (bottom - top) + 0.5f);
    }
  }
}

// QR fixed patterns (ISO/IEC 18004 §6.3): the three finder patterns with their
// light separators, the timing patterns on row and column 6, and the dark
// module at (4 V + 9, 8) = (N - 8, 8). Returns 1 dark, 0 light, -1 data (not
// fixed). Alignment patterns are left out (not needed to find the orientation).
int QrFixedModule(int N, int r, int c) {
  auto finder = [](int rr, int cc) -> int {  // rr, cc in 0..7 from the finder's outer corner
    if (rr == 7 || cc == 7) return 0;        // separator
    const int d = std::max(std::abs(rr - 3), std::abs(cc - 3));
    return d == 2 ? 0 : 1;
  };
  if (r < 8 && c < 8) return finder(r, c);
  if (r < 8 && c >= N - 8) return finder(r, N - 1 - c);
  if (r >= N - 8 && c < 8) return finder(N - 1 - r, c);
  if (r == N - 8 && c == 8) return 1;
  if (r == 6 && c >= 8 && c < N - 8) return (c % 2 == 0) ? 1 : 0;
  if (c == 6 && r >= 8 && r < N - 8) return (r % 2 == 0) ? 1 : 0;
  return -1;
}

// Printed module (r, c) of a grid sampled at angle theta, for the quarter turn
// q: the value at R(theta + q pi/2) (x_c, y_r). Rotating the code frame by a
// quarter turn maps (x, y) -> (-y, x), which on the symmetric module grid is
// (r, c) -> (c, N - 1 - r) of the grid sampled at q = 0.
inline int RotatedIndex(int N, int r, int c, int q) {
  for (int k = 0; k < q; ++k) {
    const int nr = c, nc = N - 1 - r;
    r = nr;
    c = nc;
  }
  return r * N + c;
}

}  // namespace

// ---------------------------------------------------------------------------
// Step 1: rectification from the ring (derivation).
//
// On the mark plane (units of D, origin at the ring centre) the outer circle is
// C0 = diag(1, 1, -1/4). A homography H (plane -> image) maps it to the image
// conic C ~ H^-T C0 H^-1, i.e. H^T C H ~ C0. Writing H = [h1 h2 h3]:
//   h3 is the image of the centre c (known: the ring detector's pencil
//      eigenvector, ConcentricCirclesCentre);
//   h1, h2 are the images of the two points at infinity of the x and y axes,
//      so they lie on the image of the line at infinity, which for a circle is
//      the polar of its centre: l = C c (pole-polar; h_i^T C c = 0 is exactly the
//      zero off-diagonal h_i^T C h3 of C0);
//   h1^T C h2 = 0 (the axes are perpendicular: conjugate directions w.r.t. the
//      circle), and h1^T C h1 = h2^T C h2 = -4 c^T C c (equal scales, and the ratio
//      to the (3,3) entry gives radius 1/2).
// So: p1 = l x a (on l, for an a off l), p2 = l x (C p1) (on l and conjugate to p1), each scaled
// to p^T C p = 1, then H = [2 rho p1, 2 rho p2, c] with rho^2 = -c^T C c, which
// gives H^T C H = rho^2 diag(4, 4, -1) ~ C0. Any rotation about the centre,
// H R(a), satisfies the same equations: that is the leftover freedom. C restricted
// to l is positive definite for a real view (the line at infinity does not meet
// the circle), so the square roots exist; if not, the geometry is rejected. The
// sign of p2 is chosen so the local Jacobian det(H) / w^3 at the centre is
// positive (mark seen from its printed side: x right, y down stays a right-handed
// turn in the image). The computation runs in a frame centred on the ellipse and
// scaled by its major semi-axis, for conditioning.
bool RingRectification(const RingDetection& ring, cv::Matx33d* image_H_disc) {
  const Ellipse& e = ring.outer;
  if (!(std::isfinite(e.center.x) && std::isfinite(e.center.y) && std::isfinite(e.angle_rad) &&
        e.semi_major > 1.0 && e.semi_minor > 0.5 && e.semi_minor <= e.semi_major * 1.000001 &&
        std::isfinite(ring.center_px.x) && std::isfinite(ring.center_px.y))) {
    return false;
  }
  const double s = e.semi_major;
  Eigen::Matrix3d T_inv;  // normalized -> image
  T_inv << s, 0, e.center.x, 0, s, e.center.y, 0, 0, 1;
  const Eigen::Matrix3d C = T_inv.transpose() * ConicFromEllipse(e) * T_inv;
  const Eigen::Vector3d c((ring.center_px.x - e.center.x) / s, (ring.center_px.y - e.center.y) / s,
                          1);
  const double ccc = c.dot(C * c);
  if (!(ccc < 0)) return false;  // the centre must be inside the ellipse
  const Eigen::Vector3d l = C * c;
  // A point of l: l x a for any a not parallel to l; the coordinate axis least
  // aligned with l is safe (l x c would vanish for a fronto-parallel view, where
  // c and l are both (0, 0, 1) in this frame).
  Eigen::Index k_min;
  l.cwiseAbs().minCoeff(&k_min);
  Eigen::Vector3d p1 = l.cross(Eigen::Vector3d::Unit(k_min));
  Eigen::Vector3d p2 = l.cross(C * p1);
  const double q1 = p1.dot(C * p1), q2 = p2.dot(C * p2);
  if (!(q1 > 0 && q2 > 0)) return false;
  p1 /= std::sqrt(q1);
  p2 /= std::sqrt(q2);
  const double rho = std::sqrt(-ccc);
  Eigen::Matrix3d Hn;
  Hn << 2 * rho * p1, 2 * rho * p2, c;
  if (Hn.determinant() / (c.z() * c.z() * c.z()) < 0) Hn.col(1) = -Hn.col(1);
  Eigen::Matrix3d H = T_inv * Hn;
  if (!(std::abs(H(2, 2)) > 1e-12)) return false;
  H /= H(2, 2);
  if (!H.allFinite()) return false;
  *image_H_disc = ToCv(H);
  return true;
}

// ---------------------------------------------------------------------------

struct CodeReader::Decoders {
  std::unique_ptr<cv::wechat_qrcode::WeChatQRCode> wechat;
  zbar::zbar_image_scanner_t* zbar_scanner = nullptr;
  apriltag_family_t* tag_family = nullptr;
  apriltag_detector_t* tag_detector = nullptr;

  ~Decoders() {
    if (zbar_scanner) zbar::zbar_image_scanner_destroy(zbar_scanner);
    if (tag_detector) apriltag_detector_destroy(tag_detector);
    if (tag_family) tag36h11_destroy(tag_family);
  }
};

CodeReader::CodeReader(const CodeReaderConfig& config) : config_(config), decoders_(new Decoders) {
  config_.patch_side_px = std::clamp(config_.patch_side_px, 32, 1024);
  if (config_.read_qr) {
    for (QrDecoder d : config_.qr_decoders) {
      if ((d == QrDecoder::kWeChat || d == QrDecoder::kWeChatThenZbar) && !decoders_->wechat) {
        decoders_->wechat = std::make_unique<cv::wechat_qrcode::WeChatQRCode>();
      }
    }
    decoders_->zbar_scanner = zbar::zbar_image_scanner_create();
    zbar::zbar_image_scanner_set_config(decoders_->zbar_scanner, zbar::ZBAR_NONE,
                                        zbar::ZBAR_CFG_ENABLE, 0);
    zbar::zbar_image_scanner_set_config(decoders_->zbar_scanner, zbar::ZBAR_QRCODE,
                                        zbar::ZBAR_CFG_ENABLE, 1);
  }
  if (config_.read_apriltag) {
    decoders_->tag_family = tag36h11_create();
    decoders_->tag_detector = apriltag_detector_create();
    // One bit corrected: the tag is rectified and large in the patch, and two
    // bits would cost libapriltag's big quick-decode table.
    apriltag_detector_add_family_bits(decoders_->tag_detector, decoders_->tag_family, 1);
    decoders_->tag_detector->nthreads = 1;
    decoders_->tag_detector->quad_decimate = 1.0f;
    decoders_->tag_detector->quad_sigma = 0.0f;
    decoders_->tag_detector->refine_edges = true;
  }
  // Squared disc radius of every patch pixel, computed once.
  const int S = config_.patch_side_px;
  patch_radius2_.create(S, S, CV_32F);
  const double k = 2 * kInnerRadius / S;
  for (int r = 0; r < S; ++r)
    for (int c = 0; c < S; ++c) {
      const double x = (c - (S - 1) / 2.0) * k, y = (r - (S - 1) / 2.0) * k;
      patch_radius2_.at<float>(r, c) = float(x * x + y * y);
    }
  // Per patch row, the columns inside the white disc (radius kWhiteFillRadius).
  patch_spans_.assign(size_t(S), {0, 0});
  const float r2_white = float(kWhiteFillRadius * kWhiteFillRadius);
  for (int r = 0; r < S; ++r) {
    const float* q = patch_radius2_.ptr<float>(r);
    int c0 = 0;
    while (c0 < S && q[c0] >= r2_white) ++c0;
    int c1 = S;
    while (c1 > c0 && q[c1 - 1] >= r2_white) --c1;
    patch_spans_[size_t(r)] = {c0, c1};
  }
}

CodeReader::~CodeReader() = default;

namespace {

bool ZbarScan(zbar::zbar_image_scanner_t* scanner, const cv::Mat& grey, std::string* text,
              bool* upright = nullptr) {
  if (!scanner || !grey.isContinuous()) return false;
  zbar::zbar_image_t* image = zbar::zbar_image_create();
  zbar::zbar_image_set_format(image, zbar_fourcc('Y', '8', '0', '0'));
  zbar::zbar_image_set_size(image, unsigned(grey.cols), unsigned(grey.rows));
  zbar::zbar_image_set_data(image, grey.data, size_t(grey.total()), nullptr);
  bool ok = false;
  if (zbar::zbar_scan_image(scanner, image) > 0) {
    for (const zbar::zbar_symbol_t* sym = zbar::zbar_image_first_symbol(image); sym;
         sym = zbar::zbar_symbol_next(sym)) {
      const char* data = zbar::zbar_symbol_get_data(sym);
      const unsigned n = zbar::zbar_symbol_get_data_length(sym);
      if (data && n > 0) {
        text->assign(data, n);
        if (upright) *upright = zbar::zbar_symbol_get_orientation(sym) == zbar::ZBAR_ORIENT_UP;
        ok = true;
        break;
      }
    }
  }
  zbar::zbar_image_destroy(image);
  return ok;
}

}  // namespace

bool CodeReader::DecodePatch(QrDecoder decoder, std::string* text) {
  if ((decoder == QrDecoder::kWeChat || decoder == QrDecoder::kWeChatThenZbar) &&
      decoders_->wechat) {
    try {
      for (const std::string& t : decoders_->wechat->detectAndDecode(patch_)) {
        if (!t.empty()) {
          *text = t;
          return true;
        }
      }
    } catch (const cv::Exception&) {
      // Best effort; the next decoder may still read it.
    }
  }
  if (decoder == QrDecoder::kZbar || decoder == QrDecoder::kWeChatThenZbar) {
    return ZbarScan(decoders_->zbar_scanner, patch_, text);
  }
  return false;
}

// Occluder mask (see Read): ROI pixels inside the white disc (radius
// kWhiteFillRadius, through roi_H_disc_) whose chroma, max - min of B, G, R, is
// above `max_chroma` grey levels, grown by a pixel (an occluder's blurred edge
// is a mixture). Paints them `white` in grey_roi_. Returns whether any were
// found (has_occluder_).
bool CodeReader::MaskOccluders(double max_chroma, int white) {
  has_occluder_ = false;
  // The disc's image as a conic in ROI pixels, row by row the span inside it.
  Eigen::Matrix3d C = ImageOfCircle(ToEigen(roi_H_disc_), kWhiteFillRadius);
  const cv::Point2d centre = Apply(roi_H_disc_, 0, 0);
  const Eigen::Vector3d c3(centre.x, centre.y, 1);
  if (c3.dot(C * c3) > 0) C = -C;  // inside negative
  const int rows = colour_roi_.rows, cols = colour_roi_.cols;
  span_.assign(size_t(rows), {0, 0});
  for (int y = 0; y < rows; ++y) {
    // a x^2 + bx x + c0 <= 0
    const double a = C(0, 0), bx = 2 * (C(0, 1) * y + C(0, 2)),
                 c0 = C(1, 1) * y * y + 2 * C(1, 2) * y + C(2, 2);
    const double disc = bx * bx - 4 * a * c0;
    if (!(a > 0) || !(disc > 0)) continue;
    const double sq = std::sqrt(disc);
    const int x0 = std::max(0, int(std::ceil((-bx - sq) / (2 * a))));
    const int x1 = std::min(cols, int(std::floor((-bx + sq) / (2 * a))) + 1);
    if (x1 > x0) span_[size_t(y)] = {x0, x1};
  }
  const int t = std::max(1, int(max_chroma));
  auto chromatic = [t](const uchar* p) {
    const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
    return hi - lo > t;
  };
  // A first look at every other pixel of every other row (occluders are
  // rare, and larger than 2 px), then the full mask only if one is there.
  bool any = false;
  for (int y = 0; y < rows && !any; y += 2) {
    const uchar* p = colour_roi_.ptr<uchar>(y);
    int found = 0;
    for (int x = span_[size_t(y)][0]; x < span_[size_t(y)][1]; x += 2)
      found |= chromatic(p + 3 * x);
    any = found != 0;
  }
  if (!any) return false;
  occluder_roi_.create(grey_roi_.size(), CV_8U);
  occluder_roi_.setTo(0);
  int n = 0, inside = 0;
  for (int y = 0; y < rows; ++y) {
    const uchar* p = colour_roi_.ptr<uchar>(y);
    uchar* o = occluder_roi_.ptr<uchar>(y);
    inside += span_[size_t(y)][1] - span_[size_t(y)][0];
    for (int x = span_[size_t(y)][0]; x < span_[size_t(y)][1]; ++x) {
      const bool occ = chromatic(p + 3 * x);
      o[x] = occ ? 255 : 0;
      n += occ;
    }
  }
  // A few coloured pixels (JPEG's chroma fringes, the ring's blue bleeding
  // in) are no occluder: at least a thousandth of the disc, and 4 px.
  if (n < std::max(4, inside / 1000)) return false;
  cv::dilate(occluder_roi_, occluder_roi_, cv::Mat());
  grey_roi_.setTo(cv::Scalar(white), occluder_roi_);
  has_occluder_ = true;
  return true;
}

// Grid decoding: the module values are sampled at the module centres through
// the refined homography (the mean of five samples a fifth of a module apart,
// against noise), thresholded midway between the dark and light levels the
// refinement fitted, and decoded by perception/qr_decode.h. The hard part for
// a whole-image decoder, finding and sampling a small, tilted, blurred code, is
// done here with the ring's geometry. Each module also gets a reliability for
// the Reed-Solomon erasures: its distance from the threshold in half contrasts
// (a grey mixture is unsure), and zero where its colour is neither ink nor
// paper (both are neutral; an occluder over the code usually is not), with the
// chroma measured as (max - min) of B, G, R against the contrast.
void CodeReader::SampleGrid(int N, const cv::Matx33d& roi_H_mark, double dark, double light) {
  const double m = 2 * kCodeHalf / N;
  const double thr = 0.5 * (dark + light);
  const double half_contrast = std::max(1.0, 0.5 * (light - dark));
  grid_values_.create(N, N, CV_8U);
  grid_reliability_.create(N, N, CV_32F);
  grid_image_H_mark_ = cv::Matx33d(1, 0, roi_.x, 0, 1, roi_.y, 0, 0, 1) * roi_H_mark;
  const double d = 0.2 * m;
  const double offs[5][2] = {{0, 0}, {d, 0}, {-d, 0}, {0, d}, {0, -d}};
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) {
      const double x = -kCodeHalf + (c + 0.5) * m, y = -kCodeHalf + (r + 0.5) * m;
      double sum = 0;
      for (const auto& o : offs) {
        const cv::Point2d p = Apply(roi_H_mark, x + o[0], y + o[1]);
        sum += Bilinear(grey_roi_, p.x, p.y);
      }
      const double v = sum / 5;
      grid_values_.at<uchar>(r, c) = v < thr ? 1 : 0;
      float reliability = float(std::min(1.0, std::abs(v - thr) / half_contrast));
      const cv::Point2d p = Apply(roi_H_mark, x, y);
      const int px = std::clamp(int(std::lround(p.x)), 0, colour_roi_.cols - 1);
      const int py = std::clamp(int(std::lround(p.y)), 0, colour_roi_.rows - 1);
      const cv::Vec3b bgr = colour_roi_.at<cv::Vec3b>(py, px);
      const int chroma = std::max({bgr[0], bgr[1], bgr[2]}) - std::min({bgr[0], bgr[1], bgr[2]});
      if (chroma > config_.grid_max_chroma * 2 * half_contrast ||
          (has_occluder_ && occluder_roi_.at<uchar>(py, px)))
        reliability = 0;
      grid_reliability_.at<float>(r, c) = reliability;
    }
}

// Second grid hypothesis (after a failed decoding): the refinement can settle
// a module off on one side of the code (a local minimum of its cost, when the
// template it fits, the sampled grid, is itself a module off there). Each of
// the three finder patterns, 7 x 7 modules plus the light ring around them, is
// matched (correlation of the module-centre samples with the pattern, against
// the threshold) at whole-module offsets -1..1 in both axes; if one fits
// better off its place by at least `finder_shift_min_gain` of the pattern's
// full score, the affine map taking the three finder centres to their best
// places corrects roi_H_mark (in the mark plane), which covers a shift, a
// scale and a shear by a module. Returns false when every finder is best where
// it is (then there is nothing to retry).
bool CodeReader::FinderCorrection(int N, const cv::Matx33d& roi_H_mark, double dark, double light,
                                  cv::Matx33d* corrected) const {
  const double m = 2 * kCodeHalf / N;
  const double thr = 0.5 * (dark + light);
  const double half_contrast = std::max(1.0, 0.5 * (light - dark));
  // Per finder, its 9 x 9 modules (with the light ring) at every offset: the
  // 11 x 11 module centres around it, each sampled once, in half contrasts
  // from the threshold (> 0 dark), clamped to one.
  constexpr int kSpan = 11;
  std::array<double, kSpan * kSpan> v{};
  // Finder pattern with its separator, i, j in -1..7 from its top-left module:
  // dark on the outer 7 x 7 square's border and the 3 x 3 centre.
  auto expected_dark = [](int i, int j) {
    if (i < 0 || j < 0 || i > 6 || j > 6) return false;
    const int ring = std::min({i, j, 6 - i, 6 - j});
    return ring != 1;
  };
  const int origin[3][2] = {{0, 0}, {0, N - 7}, {N - 7, 0}};  // TL, TR, BL (row, col)
  constexpr int kCells = 81;
  std::array<cv::Point2d, 3> from, to;
  bool any = false;
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < kSpan; ++i)
      for (int j = 0; j < kSpan; ++j) {
        const int r = origin[k][0] - 2 + i, c = origin[k][1] - 2 + j;
        const cv::Point2d p =
            Apply(roi_H_mark, -kCodeHalf + (c + 0.5) * m, -kCodeHalf + (r + 0.5) * m);
        v[size_t(i * kSpan + j)] =
            std::clamp((thr - Bilinear(grey_roi_, p.x, p.y)) / half_contrast, -1.0, 1.0);
      }
    double best = -1e30, at_zero = 0;
    int best_dr = 0, best_dc = 0;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        double score = 0;
        for (int i = -1; i <= 7; ++i)
          for (int j = -1; j <= 7; ++j) {
            const double x = v[size_t((i + dr + 2) * kSpan + (j + dc + 2))];
            score += expected_dark(i, j) ? x : -x;
          }
        if (dr == 0 && dc == 0) at_zero = score;
        if (score > best) {
          best = score;
          best_dr = dr;
          best_dc = dc;
        }
      }
    if ((best_dr != 0 || best_dc != 0) && best - at_zero < config_.finder_shift_min_gain * kCells) {
      best_dr = best_dc = 0;
    }
    any |= best_dr != 0 || best_dc != 0;
    from[size_t(k)] =
        cv::Point2d(-kCodeHalf + (origin[k][1] + 3.5) * m, -kCodeHalf + (origin[k][0] + 3.5) * m);
    to[size_t(k)] = from[size_t(k)] + cv::Point2d(best_dc * m, best_dr * m);
  }
  if (!any) return false;
  // The affine map from -> to: 6 unknowns from 3 point pairs.
  cv::Matx66d A = cv::Matx66d::zeros();
  cv::Vec6d b;
  for (int k = 0; k < 3; ++k) {
    const double x = from[size_t(k)].x, y = from[size_t(k)].y;
    A(2 * k, 0) = x, A(2 * k, 1) = y, A(2 * k, 2) = 1;
    A(2 * k + 1, 3) = x, A(2 * k + 1, 4) = y, A(2 * k + 1, 5) = 1;
    b[2 * k] = to[size_t(k)].x;
    b[2 * k + 1] = to[size_t(k)].y;
  }
  cv::Vec6d a;
  if (!cv::solve(A, b, a, cv::DECOMP_LU)) return false;
  *corrected = roi_H_mark * cv::Matx33d(a[0], a[1], a[2], a[3], a[4], a[5], 0, 0, 1);
  return true;
}

// Third grid hypothesis (after a failed decoding): the modules equalised for
// the blur. A blurred code seen at a steep tilt spreads each module over its
// neighbours along the foreshortened axis, so a light module between dark ones
// samples dark (and the reverse), whatever the threshold. The spread is
// measured on the code itself: the module-centre samples u (0 dark level, 1
// light) are fitted, by least squares over the unoccluded modules, as
//   u(r, c) = a + sum over the 3 x 3 neighbourhood of k(i, j) L(r + i, c + j),
// L the lightness (1 light, 0 dark) and k point-symmetric (6 unknowns), with
// L known exactly on the fixed patterns and the light ring outside the code,
// and the current decisions elsewhere. Then the data modules are solved for,
// L = (u - a - sum of the neighbours' k L) / k(0, 0), in Gauss-Seidel sweeps
// (clamped to 0..1 as neighbours), refitting k once on the new decisions.
// The reliabilities are |L - 1/2| in half contrasts, as for the plain grid;
// occluded modules stay erasures. Returns false when the fit is degenerate
// (the centre weight k(0, 0) too small to solve for).
bool CodeReader::EqualisedGrid(int N, const cv::Matx33d& roi_H_mark, double dark, double light) {
  const double m = 2 * kCodeHalf / N;
  const double contrast = std::max(1.0, light - dark);
  const int E = N + 2;  // with the ring of quiet-zone modules around the code
  std::vector<double> u(size_t(E * E), 1.0), L(size_t(E * E), 1.0);
  std::vector<int> fixed(size_t(E * E), 0);      // 1 known, 0 data, -1 occluded data
  std::vector<uchar> covered(size_t(E * E), 0);  // an erasure (occluder or colour)
  auto at = [E](int r, int c) { return size_t((r + 1) * E + (c + 1)); };
  for (int r = -1; r <= N; ++r)
    for (int c = -1; c <= N; ++c) {
      const size_t k = at(r, c);
      const bool inside = r >= 0 && c >= 0 && r < N && c < N;
      if (!inside) {
        fixed[k] = 1;
        continue;
      }
      const cv::Point2d p =
          Apply(roi_H_mark, -kCodeHalf + (c + 0.5) * m, -kCodeHalf + (r + 0.5) * m);
      u[k] = (Bilinear(grey_roi_, p.x, p.y) - dark) / contrast;
      const int f = QrFixedModule(N, r, c);
      covered[k] = grid_reliability_.at<float>(r, c) == 0;
      if (covered[k] && f < 0) {
        fixed[k] = -1;  // its value is unknown: no side taken for its neighbours
        L[k] = 0.5;
      } else if (f >= 0) {
        fixed[k] = 1;
        L[k] = f ? 0.0 : 1.0;
      } else {
        L[k] = grid_values_.at<uchar>(r, c) ? 0.0 : 1.0;
      }
    }
  auto regressors = [&](int r, int c, double x[6]) {
    x[0] = 1;
    x[1] = L[at(r, c)];
    x[2] = L[at(r, c - 1)] + L[at(r, c + 1)];
    x[3] = L[at(r - 1, c)] + L[at(r + 1, c)];
    x[4] = L[at(r - 1, c - 1)] + L[at(r + 1, c + 1)];
    x[5] = L[at(r - 1, c + 1)] + L[at(r + 1, c - 1)];
  };
  cv::Vec6d kk;
  for (int round = 0; round < 2; ++round) {
    cv::Matx66d A = cv::Matx66d::zeros();
    cv::Vec6d b = cv::Vec6d::all(0);
    for (int r = 0; r < N; ++r)
      for (int c = 0; c < N; ++c) {
        // Rows only where the 3 x 3 neighbourhood is clear of erasures (the
        // occluder is painted as paper in the grey image: no blur model holds).
        const size_t k = at(r, c);
        bool near_covered = false;
        for (int i = -1; i <= 1; ++i)
          for (int j = -1; j <= 1; ++j) near_covered |= covered[at(r + i, c + j)] != 0;
        if (near_covered) continue;
        double x[6];
        regressors(r, c, x);
        const double w = fixed[k] > 0 ? 1.0 : 0.5;  // a decision may be wrong
        for (int i = 0; i < 6; ++i) {
          for (int j = 0; j < 6; ++j) A(i, j) += w * x[i] * x[j];
          b[i] += w * x[i] * u[k];
        }
      }
    if (!cv::solve(A, b, kk, cv::DECOMP_CHOLESKY)) return false;
    if (!(kk[1] > 0.15)) return false;
    for (int sweep = 0; sweep < 4; ++sweep)
      for (int r = 0; r < N; ++r)
        for (int c = 0; c < N; ++c) {
          const size_t k = at(r, c);
          if (fixed[k] != 0) continue;
          double x[6];
          regressors(r, c, x);
          const double others = kk[0] + kk[2] * x[2] + kk[3] * x[3] + kk[4] * x[4] + kk[5] * x[5];
          L[k] = std::clamp((u[k] - others) / kk[1], 0.0, 1.0);
        }
  }
  // Decisions and reliabilities from the unclamped solution with the final
  // neighbours.
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) {
      const size_t k = at(r, c);
      if (fixed[k] < 0) continue;  // keeps its erasure
      double x[6];
      regressors(r, c, x);
      const double others = kk[0] + kk[2] * x[2] + kk[3] * x[3] + kk[4] * x[4] + kk[5] * x[5];
      const double l = (u[k] - others) / kk[1];
      grid_values_.at<uchar>(r, c) = l < 0.5 ? 1 : 0;
      grid_reliability_.at<float>(r, c) = float(std::min(1.0, 2 * std::abs(l - 0.5)));
    }
  return true;
}

bool CodeReader::DecodeGrid(int N, cv::Matx33d* roi_H_mark, double dark, double light,
                            std::string* text, bool* upright, bool* relocated) {
  if (relocated) *relocated = false;
  SampleGrid(N, *roi_H_mark, dark, light);
  QrDecodeOptions options;
  if (config_.payload_aware_decoding) {
    // The mark's payload forms (common/mark/payload.h): canonical 15 bytes, or
    // the v1 form with the printed diameter, 23.
    options.assumed_byte_counts = {kCanonicalPayloadBytes, kCanonicalPayloadBytes + 8};
    // Their first 15 bytes follow the canonical grammar ('*' at 5 and 8,
    // digits around them): two more whole codewords of a 1-L symbol known.
    static const std::vector<std::array<std::uint8_t, 2>> kKnownBits = [] {
      const auto bits = CanonicalPayloadKnownBits();
      return std::vector<std::array<std::uint8_t, 2>>(bits.begin(), bits.end());
    }();
    options.known_byte_bits = kKnownBits;
    options.accept_text = [](const std::string& t) { return DecodePayload(t).ok; };
    options.min_spare_with_accepted_text = config_.min_spare_with_payload_check;
  }
  QrDecodeResult r = DecodeQrModules(grid_values_, grid_reliability_, options);
  if (r.ok) {
    *text = r.text;
    *upright = true;  // read in the orientation the fixed patterns chose
    return true;
  }
  // The grid a module off on a side (FinderCorrection): resampled through the
  // corrected homography, in the chosen orientation. Only after the grid as
  // sampled failed, so a mark that decodes pays nothing for it.
  cv::Matx33d corrected;
  if (relocated && config_.finder_shift_hypothesis &&
      FinderCorrection(N, *roi_H_mark, dark, light, &corrected)) {
    const cv::Mat values = grid_values_.clone(), reliability = grid_reliability_.clone();
    const cv::Matx33d image_H_mark = grid_image_H_mark_;
    SampleGrid(N, corrected, dark, light);
    r = DecodeQrModules(grid_values_, grid_reliability_, options);
    if (r.ok) {
      *text = r.text;
      *upright = true;
      *roi_H_mark = corrected;
      *relocated = true;
      return true;
    }
    // Keep the first grid for the diagnostics (last_grid_values).
    values.copyTo(grid_values_);
    reliability.copyTo(grid_reliability_);
    grid_image_H_mark_ = image_H_mark;
  }
  // The grid equalised for the blur (EqualisedGrid), in the chosen orientation.
  if (relocated && config_.equalise_blur) {
    const cv::Mat values = grid_values_.clone(), reliability = grid_reliability_.clone();
    if (EqualisedGrid(N, *roi_H_mark, dark, light)) {
      r = DecodeQrModules(grid_values_, grid_reliability_, options);
      if (r.ok) {
        *text = r.text;
        *upright = true;
        return true;
      }
    }
    values.copyTo(grid_values_);
    reliability.copyTo(grid_reliability_);
  }
  // The other quarter turns: a code whose orientation the fixed patterns got
  // wrong still decodes, but without a confirmed orientation (no points).
  // Last, and only when the fixed patterns did not match almost perfectly: a
  // wrong quarter turn expects a finder pattern on the data corner (64 of the
  // 203 fixed modules of version 1, half of them wrong by chance), which keeps
  // its agreement near 0.84, so at qr_agreement_not_tag (0.9) and above the
  // chosen turn is the printed one and the three decodings (~0.1 ms per
  // failed grid, measured) would be wasted.
  if (qr_agreement_ >= config_.qr_agreement_not_tag) return false;
  cv::Mat turned_values = grid_values_.clone(), turned_reliability = grid_reliability_.clone();
  for (int q = 1; q < 4; ++q) {
    cv::rotate(turned_values, turned_values, cv::ROTATE_90_CLOCKWISE);
    cv::rotate(turned_reliability, turned_reliability, cv::ROTATE_90_CLOCKWISE);
    // The stream hypotheses and the payload check only in the chosen
    // orientation: the other turns are for a rare wrong choice, and each
    // hypothesis costs a few Reed-Solomon decodings.
    r = DecodeQrModules(turned_values, turned_reliability);
    if (r.ok) {
      *text = r.text;
      *upright = false;
      return true;
    }
  }
  return false;
}

bool CodeReader::DecodeAprilTag(int* id) {
  if (!decoders_->tag_detector) return false;
  image_u8_t im{patch_.cols, patch_.rows, int(patch_.step[0]), patch_.data};
  zarray_t* detections = apriltag_detector_detect(decoders_->tag_detector, &im);
  bool ok = false;
  float best_margin = 0;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* det;
    zarray_get(detections, i, &det);
    if (det->hamming <= 1 && det->decision_margin > best_margin) {
      best_margin = det->decision_margin;
      *id = det->id;
      ok = true;
    }
  }
  apriltag_detections_destroy(detections);
  return ok;
}

// Step 3a': the extent of the code along its two axes in the patch: the dark
// pixels projected on each axis (angle theta_) fill one interval, the code's
// side, separated from anything dark near the ring by the white quiet zone
// (0.15 D nominal). If the interval's centre or length is off the nominal
// code square by more than half a module, roi_H_disc_ is corrected by that
// shift and scale (in the disc frame), proposed as centred_H_ for Orient, which
// keeps it if the grid then matches the code better, so the sampling, the
// orientation and the refinement start on the code. Clear codes only: no
// correction is proposed when the two axes disagree on the side (an occluder
// joined the interval).
void CodeReader::CentreOnCode(double threshold) {
  has_centred_H_ = false;
  const int S = config_.patch_side_px;
  const double k = 2 * kInnerRadius / S;      // disc units per patch px
  const double half_side_px = kCodeHalf / k;  // nominal code half side, patch px
  const int n_bins = 2 * S + 1, offset = S;   // bins of 1 px, centred
  profile_u_.assign(size_t(n_bins), 0);
  profile_v_.assign(size_t(n_bins), 0);
  const double c = std::cos(theta_), s = std::sin(theta_);
  const float r2_max = float(kWhiteFillRadius * kWhiteFillRadius);
  const double mid = (S - 1) / 2.0;
  for (int r = 0; r < S; ++r) {
    const uchar* p = patch_.ptr<uchar>(r);
    const float* q = patch_radius2_.ptr<float>(r);
    const double y = r - mid;
    for (int col = 0; col < S; ++col) {
      if (q[col] >= r2_max || p[col] >= threshold) continue;
      const double x = col - mid;
      // Rounded to the nearest bin (the argument is positive: |u| < S).
      ++profile_u_[size_t(c * x + s * y + offset + 0.5)];
      ++profile_v_[size_t(-s * x + c * y + offset + 0.5)];
    }
  }
  // The interval around the centre: bins with at least min_count dark pixels,
  // gaps of up to two modules bridged (a QR row may be light for a stretch).
  const double module_px = 2 * half_side_px / 21;
  const int max_gap = int(std::lround(2 * module_px));
  const int min_count = std::max(2, int(0.05 * module_px * 2));
  auto extent = [&](const std::vector<int>& h, double* lo, double* hi) {
    // Start from the fullest bin near the centre.
    int start = -1;
    for (int d = 0; d <= int(half_side_px * 0.5) && start < 0; ++d) {
      if (h[size_t(offset + d)] >= min_count)
        start = offset + d;
      else if (h[size_t(offset - d)] >= min_count)
        start = offset - d;
    }
    if (start < 0) return false;
    int a = start, b = start;
    for (int i = start, gap = 0; i > 0 && gap <= max_gap; --i) {
      if (h[size_t(i - 1)] >= min_count) {
        a = i - 1;
        gap = 0;
      } else {
        ++gap;
      }
    }
    for (int i = start, gap = 0; i + 1 < n_bins && gap <= max_gap; ++i) {
      if (h[size_t(i + 1)] >= min_count) {
        b = i + 1;
        gap = 0;
      } else {
        ++gap;
      }
    }
    *lo = a - offset - 0.5;
    *hi = b - offset + 0.5;
    return true;
  };
  double u0, u1, v0, v1;
  if (!extent(profile_u_, &u0, &u1) || !extent(profile_v_, &v0, &v1)) return;
  const double side_u = u1 - u0, side_v = v1 - v0;
  const double side = 0.5 * (side_u + side_v);
  if (std::abs(side_u - side_v) > 1.5 * module_px) return;             // not a clear square
  if (side < 1.4 * half_side_px || side > 2.6 * half_side_px) return;  // not the code
  const double cu = 0.5 * (u0 + u1), cv = 0.5 * (v0 + v1);
  const double scale = side / (2 * half_side_px);
  if (std::hypot(cu, cv) < 0.5 * module_px && std::abs(side - 2 * half_side_px) < module_px) return;
  // Code centre in the disc frame, and the similarity that puts it at the origin.
  const double cx = k * (c * cu - s * cv), cy = k * (s * cu + c * cv);
  centred_H_ = roi_H_disc_ * cv::Matx33d(scale, 0, cx, 0, scale, cy, 0, 0, 1);
  has_centred_H_ = true;
}

// Step 3b: samples the module grid for each candidate grid size and quarter
// turn and keeps the best agreement with what is known of the code: the QR fixed
// patterns, or a whole expected grid (a tag's bits, a cached code). The angle
// from step 3a is first refined per grid size, within +-5 degrees in 1 degree
// steps, to the one that agrees best.
bool CodeReader::OrientOnce(CodeType type, const cv::Mat* expected, int* modules, int* quarter,
                            double* agreement) {
  std::array<int, 4> sizes{};
  int n_sizes = 0;
  if (expected && !expected->empty()) {
    sizes[n_sizes++] = expected->rows;
  } else if (type == CodeType::kAprilTag) {
    sizes[n_sizes++] = 8;
  } else {
    for (int v = 1; v <= 4; ++v) sizes[n_sizes++] = 17 + 4 * v;  // versions 1..4
  }
  auto sample = [&](int N, double theta) {
    const double m = 2 * kCodeHalf / N;
    const cv::Matx33d H = roi_H_disc_ * Rotation(theta);
    samples_.resize(size_t(N) * N);
    if (has_occluder_) sample_occluded_.assign(size_t(N) * N, 0);
    double sum = 0, sum2 = 0;
    for (int r = 0; r < N; ++r)
      for (int c = 0; c < N; ++c) {
        const cv::Point2d p = Apply(H, -kCodeHalf + (c + 0.5) * m, -kCodeHalf + (r + 0.5) * m);
        const float v = Bilinear(grey_roi_, p.x, p.y);
        samples_[size_t(r) * N + c] = v;
        if (has_occluder_) {
          // Nearest pixel (std::lround is a library call; this runs per sample).
          const int px = std::clamp(int(p.x + 0.5), 0, occluder_roi_.cols - 1);
          const int py = std::clamp(int(p.y + 0.5), 0, occluder_roi_.rows - 1);
          sample_occluded_[size_t(r) * N + c] = occluder_roi_.at<uchar>(py, px) != 0;
        }
        sum += v;
        sum2 += double(v) * v;
      }
    const double n = double(N) * N;
    return sum2 / n - (sum / n) * (sum / n);
  };
  const double theta0 = theta_;
  // What is known, per module, with its sample index for each quarter turn:
  // built once per grid size, used for every angle.
  std::vector<std::array<int, 5>>& known = known_scratch_;  // 4 indices, then the value
  auto build_known = [&](int N) {
    known.clear();
    for (int r = 0; r < N; ++r)
      for (int c = 0; c < N; ++c) {
        int want;
        if (expected && !expected->empty()) {
          want = expected->at<uchar>(r, c) ? 1 : 0;
        } else if (type == CodeType::kAprilTag) {
          // A tag's black border (used only to decide whether to run the tag detector).
          want = (r == 0 || c == 0 || r == N - 1 || c == N - 1) ? 1 : -1;
        } else {
          want = QrFixedModule(N, r, c);
        }
        if (want < 0) continue;
        // RotatedIndex for q = 0..3, written out.
        known.push_back({r * N + c, c * N + (N - 1 - r), (N - 1 - r) * N + (N - 1 - c),
                         (N - 1 - c) * N + r, want});
      }
  };
  // The grid at (N, theta) thresholded midway between its dark and light
  // levels (10th/90th percentiles of the samples, from a histogram), scored by
  // its agreement with what is known, for the best of the four quarter turns.
  struct Score {
    double agreement = -1, variance = 0;
    int quarter = 0;
    float threshold = 0;
  };
  auto score = [&](int N, double theta) {
    Score sc;
    sc.variance = sample(N, theta);
    std::array<int, 256> hist{};
    for (float v : samples_) ++hist[std::clamp(int(v), 0, 255)];
    const int n = int(samples_.size());
    int acc = 0, lo = -1, hi = 255;
    for (int v = 0; v < 256; ++v) {
      acc += hist[v];
      if (lo < 0 && acc > n / 10) lo = v;
      if (acc > n * 9 / 10) {
        hi = v;
        break;
      }
    }
    sc.threshold = 0.5f * float(lo + hi + 1);
    // Known modules under an occluder are left out (at least half of them
    // must be seen).
    std::array<int, 4> agree{}, seen{};
    if (has_occluder_) {
      for (const std::array<int, 5>& k : known)
        for (int q = 0; q < 4; ++q) {
          if (sample_occluded_[size_t(k[q])]) continue;
          ++seen[q];
          agree[q] += (samples_[size_t(k[q])] < sc.threshold ? 1 : 0) == k[4];
        }
    } else {
      for (const std::array<int, 5>& k : known)
        for (int q = 0; q < 4; ++q)
          agree[q] += (samples_[size_t(k[q])] < sc.threshold ? 1 : 0) == k[4];
      seen.fill(int(known.size()));
    }
    for (int q = 0; q < 4; ++q) {
      const double a = 2 * seen[q] < int(known.size()) ? 0 : double(agree[q]) / seen[q];
      if (a > sc.agreement) {
        sc.agreement = a;
        sc.quarter = q;
      }
    }
    return sc;
  };
  double best = -1, best_theta = theta0;
  for (int si = 0; si < n_sizes; ++si) {
    const int N = sizes[si];
    build_known(N);
    // The angle: coarse to fine, every 2 degrees over +-4, then the neighbours
    // of the best, by agreement (then by variance: the most bimodal samples,
    // a sample straddling a module edge being a grey mixture). Agreement first,
    // because blur flattens the variance over angles.
    Score best_n;
    double theta_n = theta0;
    int best_k = 0;
    auto try_angle = [&](int k) {
      const double t = theta0 + k * M_PI / 180;
      const Score sc = score(N, t);
      if (sc.agreement > best_n.agreement ||
          (sc.agreement == best_n.agreement && sc.variance > best_n.variance)) {
        best_n = sc;
        theta_n = t;
        best_k = k;
      }
    };
    for (int k = -4; k <= 4; k += 2) try_angle(k);
    const int centre_k = best_k;
    try_angle(centre_k - 1);
    try_angle(centre_k + 1);
    if (best_n.agreement > best) {
      best = best_n.agreement;
      best_theta = theta_n;
      *modules = N;
      *quarter = best_n.quarter;
      // The sampled grid in printed orientation (1 = dark), for the template.
      sample(N, theta_n);
      grid_.create(N, N, CV_8U);
      for (int r = 0; r < N; ++r)
        for (int c = 0; c < N; ++c)
          grid_.at<uchar>(r, c) =
              samples_[RotatedIndex(N, r, c, best_n.quarter)] < best_n.threshold ? 1 : 0;
    }
    // Sizes are tried smallest first (the canonical payload is a 21-module
    // symbol): a near-perfect match ends the search.
    if (best >= 0.97) break;
  }
  theta_ = best_theta;
  *agreement = std::max(0.0, best);
  return best >= config_.min_orientation_agreement;
}

// Step 3b with the code-centring of step 3a': the rectification as the ring
// gave it, and when that does not match almost perfectly and CentreOnCode
// proposed a correction, the corrected one; the better agreement is kept.
bool CodeReader::Orient(CodeType type, const cv::Mat* expected, int* modules, int* quarter,
                        double* agreement) {
  const cv::Matx33d ring_H = roi_H_disc_;
  const double theta0 = theta_;
  bool ok = OrientOnce(type, expected, modules, quarter, agreement);
  if (!has_centred_H_ || *agreement >= 0.97) return ok;
  const double theta1 = theta_;
  const cv::Mat grid = grid_.clone();
  const int m0 = *modules, q0 = *quarter;
  const double a0 = *agreement;
  roi_H_disc_ = centred_H_;
  theta_ = theta0;
  const bool ok2 = OrientOnce(type, expected, modules, quarter, agreement);
  if (*agreement > a0) return ok2;
  roi_H_disc_ = ring_H;  // the ring's own was better
  theta_ = theta1;
  grid.copyTo(grid_);
  *modules = m0;
  *quarter = q0;
  *agreement = a0;
  return ok;
}

namespace {

// Step 4: sub-pixel homography refinement, hand-written: a Gauss-Newton fit of
// the 8 homography parameters (plus a gain and offset, and Huber weights so an
// occluder or a specular patch does not drag the fit) that makes the image,
// sampled through image_H_mark, match the ideal code rendered from its module
// grid. Only template pixels near module edges are used (flat areas carry no
// position information), which is what makes it cheap: about 1-3 thousand
// samples. OpenCV's findTransformECC does the same kind of alignment but uses
// every template pixel, throws on divergence and lives in opencv_video, which
// the project does not otherwise need. Two stages: a blurred image and template
// first (wide basin for marks whose modules are many pixels), then the sharp
// image.
struct RefineScratch {
  std::vector<cv::Point2d> mark;  // sample positions on the mark (units of D)
  std::vector<float> t;           // template value at each (0 dark .. 1 light)
};

// Renders the blurred ideal code and picks edge samples. The template spans the
// code plus 1.5 modules of quiet zone, 3 template pixels per module, the module
// boundaries on template pixel boundaries.
void BuildTemplate(const cv::Mat& modules, double sigma_tpx, size_t max_samples, cv::Mat* raster,
                   cv::Mat* blurred, RefineScratch* out) {
  const int N = modules.rows;
  constexpr int kTpx = 3;
  constexpr int kQuiet = 2;  // modules of white around (1.5 used, the rest for the blur)
  const int side = (N + 2 * kQuiet) * kTpx;
  raster->create(side, side, CV_32F);
  for (int r = 0; r < side; ++r) {
    float* row = raster->ptr<float>(r);
    const int mr = r / kTpx - kQuiet;
    for (int c = 0; c < side; ++c) {
      const int mc = c / kTpx - kQuiet;
      const bool dark = mr >= 0 && mc >= 0 && mr < N && mc < N && modules.at<uchar>(mr, mc);
      row[c] = dark ? 0.0f : 1.0f;
    }
  }
  cv::GaussianBlur(*raster, *blurred, cv::Size(0, 0), std::max(0.3, sigma_tpx));
  const double m = 2 * kCodeHalf / N;
  const double tpx = m / kTpx;  // mark units per template pixel
  const double x0 = -kCodeHalf - kQuiet * m + 0.5 * tpx;
  const double extent = kCodeHalf + 1.5 * m;
  out->mark.clear();
  out->t.clear();
  for (int r = 1; r + 1 < side; ++r) {
    const float* up = blurred->ptr<float>(r - 1);
    const float* row = blurred->ptr<float>(r);
    const float* dn = blurred->ptr<float>(r + 1);
    const double y = x0 + r * tpx;
    if (std::abs(y) > extent) continue;
    for (int c = 1; c + 1 < side; ++c) {
      const double x = x0 + c * tpx;
      if (std::abs(x) > extent || x * x + y * y > kWhiteFillRadius * kWhiteFillRadius) continue;
      const float gx = row[c + 1] - row[c - 1], gy = dn[c] - up[c];
      if (gx * gx + gy * gy < 0.05f * 0.05f) continue;
      out->mark.emplace_back(x, y);
      out->t.push_back(row[c]);
    }
  }
  // At most max_samples, evenly thinned: the fit's precision is far below what
  // the points need long before that, and the cost is linear in the count.
  const size_t kMaxSamples = std::max<size_t>(100, max_samples);
  if (out->mark.size() > kMaxSamples) {
    const double step = double(out->mark.size()) / kMaxSamples;
    size_t k = 0;
    for (double f = 0; size_t(f) < out->mark.size() && k < kMaxSamples; f += step, ++k) {
      out->mark[k] = out->mark[size_t(f)];
      out->t[k] = out->t[size_t(f)];
    }
    out->mark.resize(k);
    out->t.resize(k);
  }
}

// Gauss-Newton on image_H_mark (H(2,2) fixed at 1). `img` is the grey ROI the
// homography maps into. Returns false on a degenerate system.
bool GaussNewton(const cv::Mat& img, const RefineScratch& s, int iterations, cv::Matx33d* H,
                 double* dark, double* light) {
  if (s.mark.size() < 40) return false;
  Eigen::Matrix<double, 8, 1> h;
  h << (*H)(0, 0), (*H)(0, 1), (*H)(0, 2), (*H)(1, 0), (*H)(1, 1), (*H)(1, 2), (*H)(2, 0),
      (*H)(2, 1);
  double gain = 1, offset = 0;
  // The image and its central differences at the four pixels around (u, v),
  // bilinearly interpolated: one lookup gives I, dI/du, dI/dv. The differences
  // are taken on the fly from the 12 pixels around the cell (borders
  // replicated), not from a gradient image of the whole ROI: the samples touch
  // a few thousand cells, the ROI has ten thousands of pixels, two fits a Read.
  const int cols = img.cols, rows = img.rows;
  auto lookup = [&](double u, double v, float* out) {
    u = std::clamp(u, 0.0, cols - 1.001);
    v = std::clamp(v, 0.0, rows - 1.001);
    const int x0 = int(u), y0 = int(v);
    const float fx = float(u - x0), fy = float(v - y0);
    const int xm = std::max(0, x0 - 1), x2 = std::min(cols - 1, x0 + 2);
    const uchar* r0 = img.ptr<uchar>(y0);
    const uchar* r1 = img.ptr<uchar>(y0 + 1);
    const uchar* rm = img.ptr<uchar>(std::max(0, y0 - 1));
    const uchar* r2 = img.ptr<uchar>(std::min(rows - 1, y0 + 2));
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    const float i00 = r0[x0], i01 = r0[x0 + 1], i10 = r1[x0], i11 = r1[x0 + 1];
    const float gx00 = 0.5f * (float(r0[x0 + 1]) - float(r0[xm])),
                gx01 = 0.5f * (float(r0[x2]) - float(r0[x0]));
    const float gx10 = 0.5f * (float(r1[x0 + 1]) - float(r1[xm])),
                gx11 = 0.5f * (float(r1[x2]) - float(r1[x0]));
    const float gy00 = 0.5f * (float(r1[x0]) - float(rm[x0])),
                gy01 = 0.5f * (float(r1[x0 + 1]) - float(rm[x0 + 1]));
    const float gy10 = 0.5f * (float(r2[x0]) - float(r0[x0])),
                gy11 = 0.5f * (float(r2[x0 + 1]) - float(r0[x0 + 1]));
    out[0] = w00 * i00 + w01 * i01 + w10 * i10 + w11 * i11;
    out[1] = w00 * gx00 + w01 * gx01 + w10 * gx10 + w11 * gx11;
    out[2] = w00 * gy00 + w01 * gy01 + w10 * gy10 + w11 * gy11;
  };
  thread_local std::vector<float> I, GX, GY;
  thread_local std::vector<double> U, V, W;  // the samples' projections, for the normal equations
  for (int it = 0; it < iterations; ++it) {
    // Photometric part: weighted least squares of I ~ gain t + offset.
    const size_t n = s.mark.size();
    double sw = 0, st = 0, si = 0, stt = 0, sti = 0;
    I.resize(n);
    GX.resize(n);
    GY.resize(n);
    U.resize(n);
    V.resize(n);
    W.resize(n);
    for (size_t j = 0; j < n; ++j) {
      const double x = s.mark[j].x, y = s.mark[j].y;
      const double w = h[6] * x + h[7] * y + 1;
      const double u = (h[0] * x + h[1] * y + h[2]) / w, v = (h[3] * x + h[4] * y + h[5]) / w;
      U[j] = u;
      V[j] = v;
      W[j] = w;
      float sample[3];
      lookup(u, v, sample);
      I[j] = sample[0];
      GX[j] = sample[1];
      GY[j] = sample[2];
      sw += 1;
      st += s.t[j];
      si += I[j];
      stt += double(s.t[j]) * s.t[j];
      sti += double(s.t[j]) * I[j];
    }
    const double det = sw * stt - st * st;
    if (!(std::abs(det) > 1e-9)) return false;
    gain = (sw * sti - st * si) / det;
    offset = (si - gain * st) / sw;
    if (!(gain > 1.0)) return false;  // the code must be darker than the paper
    const double huber = 0.15 * gain;
    // Normal equations, the lower triangle accumulated by hand (Eigen's
    // rankUpdate on an 8x8 fixed matrix is an out-of-line call per sample).
    double a_lower[36] = {0};
    Eigen::Matrix<double, 8, 8> A;
    Eigen::Matrix<double, 8, 1> b = Eigen::Matrix<double, 8, 1>::Zero();
    for (size_t j = 0; j < n; ++j) {
      const double x = s.mark[j].x, y = s.mark[j].y;
      const double w = W[j], u = U[j], v = V[j];
      const double gx = GX[j], gy = GY[j];
      const double r = I[j] - (gain * s.t[j] + offset);
      const double wt = std::abs(r) < huber ? 1.0 : huber / std::abs(r);
      const double iw = 1.0 / w, gp = -(gx * u + gy * v) * iw;
      const double J[8] = {gx * x * iw, gx * y * iw, gx * iw, gy * x * iw,
                           gy * y * iw, gy * iw,     gp * x,  gp * y};
      for (int i = 0, k = 0; i < 8; ++i) {
        const double wj = wt * J[i];
        for (int j = 0; j <= i; ++j) a_lower[k++] += wj * J[j];
        b[i] += wj * r;
      }
    }
    for (int i = 0, k = 0; i < 8; ++i)
      for (int j = 0; j <= i; ++j, ++k) A(i, j) = A(j, i) = a_lower[k];
    const Eigen::Matrix<double, 8, 1> dh = A.ldlt().solve(-b);
    if (!dh.allFinite()) return false;
    h += dh;
    // Stop when the code's corners move by less than a hundredth of a pixel.
    double max_shift = 0;
    for (int k = 0; k < 4; ++k) {
      const double x = (k == 1 || k == 2) ? kCodeHalf : -kCodeHalf,
                   y = k >= 2 ? kCodeHalf : -kCodeHalf;
      const double w = h[6] * x + h[7] * y + 1;
      const double wo = (h[6] - dh[6]) * x + (h[7] - dh[7]) * y + 1;
      const double du = (h[0] * x + h[1] * y + h[2]) / w -
                        ((h[0] - dh[0]) * x + (h[1] - dh[1]) * y + h[2] - dh[2]) / wo;
      const double dv = (h[3] * x + h[4] * y + h[5]) / w -
                        ((h[3] - dh[3]) * x + (h[4] - dh[4]) * y + h[5] - dh[5]) / wo;
      max_shift = std::max(max_shift, std::hypot(du, dv));
    }
    if (max_shift < 0.01) break;
  }
  *H = cv::Matx33d(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1);
  *dark = offset;
  *light = offset + gain;
  return true;
}

}  // namespace

// Step 4 driver: two Gauss-Newton stages on the ROI (see GaussNewton). Keeps
// the result only if it moved the code's corners by less than
// max_refine_shift_modules; `dark`/`light` get the fitted levels.
bool CodeReader::Refine(int modules, cv::Matx33d* roi_H_mark, double* dark, double* light) {
  const cv::Matx33d initial = *roi_H_mark;
  cv::Matx33d H = initial;
  const double m = 2 * kCodeHalf / modules;
  const double det_j = H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0);
  const double module_px = std::sqrt(std::abs(det_j)) * m;  // image px per module at the centre
  const double tpx_per_img_px = 3.0 / std::max(0.5, module_px);
  RefineScratch scratch;
  double d = 0, l = 255;
  bool ok = true;
  if (module_px > 3.0) {
    // Coarse: image blurred by a third of a module, template to match.
    const double sigma_img = 0.33 * module_px;
    cv::GaussianBlur(grey_roi_, blurred_roi_, cv::Size(0, 0), sigma_img);
    BuildTemplate(modules_, std::hypot(sigma_img, 0.8) * tpx_per_img_px,
                  config_.refine_coarse_max_samples, &template_, &template_blur_, &scratch);
    ok = GaussNewton(blurred_roi_, scratch, config_.refine_iterations, &H, &d, &l);
  }
  if (ok) {
    BuildTemplate(modules_, 0.8 * tpx_per_img_px, config_.refine_max_samples, &template_,
                  &template_blur_, &scratch);
    ok = GaussNewton(grey_roi_, scratch, config_.refine_iterations, &H, &d, &l);
  }
  if (!ok) return false;
  double shift = 0;
  for (int k = 0; k < 4; ++k) {
    const double x = (k == 1 || k == 2) ? kCodeHalf : -kCodeHalf,
                 y = k >= 2 ? kCodeHalf : -kCodeHalf;
    const cv::Point2d a = Apply(H, x, y), b = Apply(initial, x, y);
    shift = std::max(shift, std::hypot(a.x - b.x, a.y - b.y));
  }
  if (!(std::isfinite(shift) &&
        shift <= config_.max_refine_shift_modules * std::max(1.0, module_px)))
    return false;
  *roi_H_mark = H;
  *dark = d;
  *light = l;
  return true;
}

CodeReadStatus CodeReader::Read(const cv::Mat& bgr, const RingDetection& ring, CodeReading* out,
                                const KnownCode* known) {
  *out = CodeReading();
  out->status = CodeReadStatus::kBadInput;
  grid_values_.release();
  has_occluder_ = false;
  if (bgr.empty() || bgr.type() != CV_8UC3 || bgr.dims != 2) return out->status;
  try {
    if (!RingRectification(ring, &image_H_disc_)) return out->status;
    // ROI: the bounding box of the inner disc's image, plus a margin for the
    // refinement's gradient samples.
    cv::Rect2d box;
    {
      Ellipse disc;
      if (!EllipseFromConic(ImageOfCircle(ToEigen(image_H_disc_), kInnerRadius + 0.02), &disc)) {
        return out->status;
      }
      box = RotatedRectFromEllipse(disc).boundingRect2f();
    }
    const cv::Rect image_rect(0, 0, bgr.cols, bgr.rows);
    roi_ = cv::Rect(int(std::floor(box.x)) - 2, int(std::floor(box.y)) - 2,
                    int(std::ceil(box.width)) + 5, int(std::ceil(box.height)) + 5) &
           image_rect;
    if (roi_.width < 8 || roi_.height < 8) return out->status;
    colour_roi_ = bgr(roi_);
    cv::cvtColor(colour_roi_, grey_roi_, cv::COLOR_BGR2GRAY);
    roi_H_disc_ = cv::Matx33d(1, 0, -roi_.x, 0, 1, -roi_.y, 0, 0, 1) * image_H_disc_;

    // Step 2: the fronto-parallel patch of the inner disc.
    const int S = config_.patch_side_px;
    const double k = 2 * kInnerRadius / S;
    const cv::Matx33d disc_H_patch(k, 0, -k * (S - 1) / 2.0, 0, k, -k * (S - 1) / 2.0, 0, 0, 1);
    patch_.create(S, S, CV_8U);
    WarpSpans(grey_roi_, roi_H_disc_ * disc_H_patch, patch_spans_, &patch_);
    // Levels inside the code region, and the paper's white just inside the ring.
    std::array<int, 256> hist{};
    std::array<int, 256> white_hist{};
    int n_code = 0, n_white = 0;
    const float r2_code = float(kCodeRegionRadius * kCodeRegionRadius);
    const float r2_w0 = float(0.36 * 0.36), r2_w1 = float(kWhiteFillRadius * kWhiteFillRadius);
    for (int r = 0; r < S; ++r) {
      const uchar* p = patch_.ptr<uchar>(r);
      const float* q = patch_radius2_.ptr<float>(r);
      for (int c = 0; c < S; ++c) {
        if (q[c] < r2_code) {
          ++hist[p[c]];
          ++n_code;
        } else if (q[c] >= r2_w0 && q[c] < r2_w1) {
          ++white_hist[p[c]];
          ++n_white;
        }
      }
    }
    auto percentile = [](const std::array<int, 256>& h, int n, double f) {
      const int target = int(f * n);
      int acc = 0;
      for (int v = 0; v < 256; ++v) {
        acc += h[v];
        if (acc > target) return v;
      }
      return 255;
    };
    const int patch_dark = percentile(hist, n_code, 0.05),
              patch_light = percentile(hist, n_code, 0.95);
    const int white = n_white > 0 ? percentile(white_hist, n_white, 0.5) : patch_light;
    // Occluders over the disc (a finger, a tool): pixels whose colour is
    // neither ink nor paper (both are neutral). They are painted over with the
    // paper's white in the grey ROI, so the angle, the code's extent and the
    // refinement see no edges of theirs, and kept as a mask, so the
    // orientation ignores the fixed modules under them and the grid decoding
    // erases the modules they cover.
    if (config_.mask_occluders &&
        MaskOccluders(config_.grid_max_chroma * (patch_light - patch_dark), white)) {
      WarpSpans(grey_roi_, roi_H_disc_ * disc_H_patch, patch_spans_, &patch_);
    }
    for (int r = 0; r < S; ++r) {
      // Outside the white disc (patch_spans_: where patch_radius2_ >= r2_w1).
      uchar* p = patch_.ptr<uchar>(r);
      const int c0 = patch_spans_[size_t(r)][0], c1 = patch_spans_[size_t(r)][1];
      std::memset(p, white, size_t(c0));
      std::memset(p + c1, white, size_t(S - c1));
    }
    if (patch_light - patch_dark < config_.min_patch_contrast) {
      out->status = CodeReadStatus::kNoCode;
      return out->status;
    }

    // Step 3a: the code's axis angle modulo 90 degrees: the mean of 4 phi over
    // the gradient directions phi, weighted by |g|^2 (module edges dominate).
    {
      double sx = 0, sy = 0;
      for (int r = 1; r + 1 < S; ++r) {
        const uchar* up = patch_.ptr<uchar>(r - 1);
        const uchar* p = patch_.ptr<uchar>(r);
        const uchar* dn = patch_.ptr<uchar>(r + 1);
        const float* q = patch_radius2_.ptr<float>(r);
        for (int c = 1; c + 1 < S; ++c) {
          if (q[c] >= r2_code) continue;
          // Scharr kernels: central differences bias sharp edges' angles by
          // several degrees toward the pixel axes; Scharr's are nearly isotropic.
          const double gx = 3.0 * (up[c + 1] - up[c - 1]) + 10.0 * (p[c + 1] - p[c - 1]) +
                            3.0 * (dn[c + 1] - dn[c - 1]);
          const double gy = 3.0 * (dn[c - 1] - up[c - 1]) + 10.0 * (dn[c] - up[c]) +
                            3.0 * (dn[c + 1] - up[c + 1]);
          const double g2 = gx * gx + gy * gy;
          if (g2 < 64 * 256) continue;
          // z = (gx + i gy)^2 = |g|^2 e^{2i phi}; z^2 / |g|^2 = |g|^2 e^{4i phi}.
          const double zr = gx * gx - gy * gy, zi = 2 * gx * gy;
          sx += (zr * zr - zi * zi) / g2;
          sy += 2 * zr * zi / g2;
        }
      }
      theta_ = 0.25 * std::atan2(sy, sx);
    }
    // Step 3a': the code where it really is (an occluded ring's ellipses can
    // put the rectified code off centre or off scale).
    CentreOnCode(0.5 * (patch_dark + patch_light));

    // Decode (or trust a known code whose grid is still what we see).
    qr_agreement_ = 0;
    int modules = 0, quarter = 0;
    double agreement = 0, dark = patch_dark, light = patch_light;
    bool located = false;
    cv::Matx33d roi_H_mark;
    auto locate = [&]() {
      roi_H_mark = roi_H_disc_ * Rotation(theta_ + quarter * M_PI / 2);
      out->refined = config_.refine && Refine(modules, &roi_H_mark, &dark, &light);
      located = true;
    };
    if (known && known->type != CodeType::kNone && !known->modules.empty()) {
      if (Orient(known->type, &known->modules, &modules, &quarter, &agreement)) {
        out->type = known->type;
        out->text = known->text;
        out->has_text = known->has_text;
        out->apriltag_id = known->apriltag_id;
        known->modules.copyTo(modules_);
        locate();
      }
    }
    if (!located && config_.read_qr) {
      // A QR symbol shows its finder patterns: orient and locate first (the
      // template is the sampled grid with its fixed patterns made exact), then
      // decode the grid; the patch decoders are the fallbacks.
      std::string text;
      bool decoded = false;
      const bool oriented = Orient(CodeType::kQr, nullptr, &modules, &quarter, &agreement);
      qr_agreement_ = agreement;
      if (oriented) {
        grid_.copyTo(modules_);
        for (int r = 0; r < modules; ++r)
          for (int c = 0; c < modules; ++c) {
            const int f = QrFixedModule(modules, r, c);
            if (f >= 0) modules_.at<uchar>(r, c) = uchar(f);
          }
        locate();
      }
      // `upright`: zbar read the redrawn grid in its printed orientation, which
      // confirms the quarter turn the fixed patterns chose.
      bool upright = false;
      const bool cheap_only = known && known->failed_recently;
      const bool grid_first =
          !config_.qr_decoders.empty() && config_.qr_decoders[0] == QrDecoder::kGrid;
      // zbar after a failed grid decoding only if the grid could not be
      // trusted (not oriented or not refined): on a refined grid the grid
      // decoder corrects every error pattern zbar would, and erasures besides.
      const bool grid_trusted = oriented && out->refined && grid_first;
      for (QrDecoder d : config_.qr_decoders) {
        if (cheap_only && d != QrDecoder::kGrid) continue;
        if (d == QrDecoder::kZbar && grid_trusted) continue;
        if (d == QrDecoder::kGrid) {
          bool relocated = false;
          decoded = oriented &&
                    DecodeGrid(modules, &roi_H_mark, dark, light, &text, &upright, &relocated);
          if (decoded && relocated) {
            // The grid read a module away from where the refinement put it:
            // refine again from there, on the template of the grid just read.
            grid_values_.copyTo(modules_);
            for (int r = 0; r < modules; ++r)
              for (int c = 0; c < modules; ++c) {
                const int f = QrFixedModule(modules, r, c);
                if (f >= 0) modules_.at<uchar>(r, c) = uchar(f);
              }
            out->refined = config_.refine && Refine(modules, &roi_H_mark, &dark, &light);
          }
        } else {
          decoded = DecodePatch(d, &text);
          if (decoded && oriented) {
            std::string grid_text;
            const bool confirmed =
                DecodeGrid(modules, &roi_H_mark, dark, light, &grid_text, &upright, nullptr) &&
                upright && grid_text == text;
            // The grid did not read (that is why the patch decoder ran): trust
            // the fixed patterns only when they agree almost perfectly.
            upright = confirmed || agreement >= 0.97;
          }
        }
        if (decoded) break;
      }
      if (decoded) {
        out->type = CodeType::kQr;
        out->text = text;
        out->has_text = true;
        // Points only with a confirmed orientation: wrong ids would be worse
        // than none for the look-and-move homography.
        if (!upright) located = false;
      } else if (!oriented) {
        located = false;
      } else {
        out->status = CodeReadStatus::kFailed;
        return out->status;
      }
    }
    // A symbol whose QR fixed patterns (finders, timing) are all but perfect is
    // a QR code that did not decode, not a tag: skip the tag detector (~0.5 ms).
    // Nor is a symbol without a tag's black border (the 28 outer modules of
    // its 8 x 8 grid all dark), which also skips the detector for a small QR
    // code whose fixed patterns were too blurred to match.
    const bool surely_qr = config_.read_qr && qr_agreement_ >= config_.qr_agreement_not_tag;
    auto has_tag_border = [&]() {
      int n = 0, q = 0;
      double border = 0;
      Orient(CodeType::kAprilTag, nullptr, &n, &q, &border);
      return border >= config_.min_tag_border_agreement;
    };
    if (out->type == CodeType::kNone && config_.read_apriltag && !surely_qr &&
        !(known && known->failed_recently) && has_tag_border()) {
      int tag_id = -1;
      if (DecodeAprilTag(&tag_id)) {
        out->type = CodeType::kAprilTag;
        out->apriltag_id = tag_id;
        if (config_.registry) {
          if (std::optional<std::string> t = config_.registry->Lookup(tag_id)) {
            out->text = *t;
            out->has_text = true;
          }
        }
        const cv::Mat bits = AprilTagModules(tag_id);
        if (Orient(CodeType::kAprilTag, &bits, &modules, &quarter, &agreement)) {
          bits.copyTo(modules_);
          locate();
        }
      }
    }
    if (out->type == CodeType::kNone) {
      out->status = CodeReadStatus::kFailed;
      return out->status;
    }
    out->status = CodeReadStatus::kDecoded;
    out->modules = modules;
    out->orientation_agreement = agreement;
    if (!located) return out->status;  // decoded but not located: no points

    out->located = true;
    cv::Matx33d image_H_mark = cv::Matx33d(1, 0, roi_.x, 0, 1, roi_.y, 0, 0, 1) * roi_H_mark;
    image_H_mark *= 1.0 / image_H_mark(2, 2);
    out->image_H_mark = image_H_mark;
    MakePoints(out->type, modules, image_H_mark, bgr.size(), &out->points);

    if (config_.unordered_corners) {
      cv::Mat mask(grey_roi_.size(), CV_8U, cv::Scalar(0));
      Ellipse inner = ring.inner;
      inner.center -= cv::Point2d(roi_.x, roi_.y);
      inner.semi_major = std::max(1.0, inner.semi_major - 2);
      inner.semi_minor = std::max(1.0, inner.semi_minor - 2);
      cv::ellipse(mask, RotatedRectFromEllipse(inner), cv::Scalar(255), -1);
      const double module_px =
          2 * kCodeHalf / modules * std::sqrt(inner.semi_major * inner.semi_minor) / kInnerRadius;
      cv::goodFeaturesToTrack(grey_roi_, corners_, config_.max_unordered_corners,
                              config_.unordered_quality, std::max(2.0, 0.7 * module_px), mask);
      for (const cv::Point2f& p : corners_) {
        MarkPoint mp;
        mp.id = kPointIdUnordered;
        mp.px = cv::Point2d(p.x + roi_.x, p.y + roi_.y);
        out->points.push_back(mp);
      }
    }
    return out->status;
  } catch (const cv::Exception&) {
    *out = CodeReading();
    out->status = CodeReadStatus::kBadInput;
    return out->status;
  } catch (const std::exception&) {
    *out = CodeReading();
    out->status = CodeReadStatus::kBadInput;
    return out->status;
  }
}

void CodeReader::MakePoints(CodeType type, int N, const cv::Matx33d& image_H_mark,
                            const cv::Size& image_size, std::vector<MarkPoint>* points) const {
  points->clear();
  auto add = [&](int id, double x, double y) {
    const cv::Point2d p = Apply(image_H_mark, x, y);
    if (!(p.x >= -0.5 && p.y >= -0.5 && p.x <= image_size.width - 0.5 &&
          p.y <= image_size.height - 0.5))
      return;
    MarkPoint mp;
    mp.id = id;
    mp.px = p;
    mp.mark_d = cv::Point2d(x, y);
    points->push_back(mp);
  };
  add(kPointIdCodeCorner + 0, -kCodeHalf, -kCodeHalf);
  add(kPointIdCodeCorner + 1, kCodeHalf, -kCodeHalf);
  add(kPointIdCodeCorner + 2, kCodeHalf, kCodeHalf);
  add(kPointIdCodeCorner + 3, -kCodeHalf, kCodeHalf);
  const double m = 2 * kCodeHalf / N;
  auto centre = [&](int i) { return -kCodeHalf + (i + 0.5) * m; };
  if (type == CodeType::kQr) {
    add(kPointIdFinderCenter + 0, centre(3), centre(3));
    add(kPointIdFinderCenter + 1, centre(N - 4), centre(3));
    add(kPointIdFinderCenter + 2, centre(3), centre(N - 4));
  }
  const int stride = config_.module_grid_stride;
  if (stride > 0) {
    for (int r = 0; r < N; r = (r + stride < N) ? r + stride : N - 1) {
      for (int c = 0; c < N; c = (c + stride < N) ? c + stride : N - 1) {
        add(kPointIdModuleGrid + r * N + c, centre(c), centre(r));
        if (c == N - 1) break;
      }
      if (r == N - 1) break;
    }
  }
}

}  // namespace vsgrasp
