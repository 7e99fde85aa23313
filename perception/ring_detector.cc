#include "perception/ring_detector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "common/mark/mark.h"

namespace vsgrasp {
namespace {

// An ellipse's frame, with its trigonometry done once: the per-point functions
// below run for every boundary point of every candidate.
struct EllipseFrame {
  explicit EllipseFrame(const Ellipse& e)
      : cx(e.center.x),
        cy(e.center.y),
        c(std::cos(e.angle_rad)),
        s(std::sin(e.angle_rad)),
        inv_a(1.0 / e.semi_major),
        inv_b(1.0 / e.semi_minor),
        min_axis(e.semi_minor) {}
  // Ellipse-normalized coordinates: on the ellipse u^2 + v^2 = 1.
  void Normalize(double x, double y, double* u, double* v) const {
    const double dx = x - cx, dy = y - cy;
    *u = (dx * c + dy * s) * inv_a;
    *v = (-dx * s + dy * c) * inv_b;
  }
  // Normalized radius: 1 on the ellipse, 0 at its centre.
  double Rho(double x, double y) const {
    double u, v;
    Normalize(x, y, &u, &v);
    return std::sqrt(u * u + v * v);
  }
  // Approximate geometric distance (px): the distance from the centre times
  // |1 - 1/rho|. Exact for circles, good to a few percent for the moderate
  // eccentricities of a tilted ring; it only ranks and trims points.
  double Distance(const cv::Point2f& p) const {
    const double rho = Rho(p.x, p.y);
    if (rho < 1e-9) return min_axis;
    return std::hypot(p.x - cx, p.y - cy) * std::abs(1.0 - 1.0 / rho);
  }
  double cx, cy, c, s, inv_a, inv_b, min_axis;
};

// Angular sectors (of 16, around the ellipse centre in its normalized frame)
// that hold at least one point.
int CoverageBins(const Ellipse& e, const std::vector<cv::Point2f>& pts) {
  const EllipseFrame f(e);
  unsigned bins = 0;
  for (const cv::Point2f& p : pts) {
    double u, v;
    f.Normalize(p.x, p.y, &u, &v);
    const int bin = std::clamp(int((std::atan2(v, u) + M_PI) / (2 * M_PI) * 16), 0, 15);
    bins |= 1u << bin;
  }
  return __builtin_popcount(bins);
}

// Direct least-squares ellipse fit (Fitzgibbon, Pilu, Fisher 1999, in the
// numerically stable form of Halir and Flusser 1998): minimise the algebraic
// distance sum (a^T d_i)^2 subject to 4ac - b^2 = 1, which always yields an
// ellipse. The same estimator as cv::fitEllipseDirect, written here because
// OpenCV's goes through a general LAPACK eigensolver and costs ~35 us per call;
// this one is a 6x6 scatter in one pass plus a 3x3 eigenproblem (the detector
// fits ~7 times per candidate). Points are centred and scaled first.
bool FitEllipseTo(const std::vector<cv::Point2f>& pts, Ellipse* e) {
  const size_t n = pts.size();
  if (n < 6) return false;
  double mx = 0, my = 0;
  for (const cv::Point2f& p : pts) {
    mx += p.x;
    my += p.y;
  }
  mx /= double(n);
  my /= double(n);
  double spread = 0;
  for (const cv::Point2f& p : pts) spread += std::abs(p.x - mx) + std::abs(p.y - my);
  const double scale = spread / double(n);
  if (!(scale > 1e-9)) return false;
  const double inv = 1.0 / scale;
  // Scatter of d = [x^2, xy, y^2, x, y, 1], the upper triangle accumulated by
  // hand (Eigen's rankUpdate is an out-of-line call per point).
  double s_upper[21] = {0};
  for (const cv::Point2f& p : pts) {
    const double x = (p.x - mx) * inv, y = (p.y - my) * inv;
    const double d[6] = {x * x, x * y, y * y, x, y, 1.0};
    for (int i = 0, k = 0; i < 6; ++i)
      for (int j = i; j < 6; ++j) s_upper[k++] += d[i] * d[j];
  }
  Eigen::Matrix<double, 6, 6> Sf;
  for (int i = 0, k = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j, ++k) Sf(i, j) = Sf(j, i) = s_upper[k];
  const Eigen::Matrix3d S1 = Sf.topLeftCorner<3, 3>();
  const Eigen::Matrix3d S2 = Sf.topRightCorner<3, 3>();
  const Eigen::Matrix3d S3 = Sf.bottomRightCorner<3, 3>();
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(S3);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix3d T = -lu.solve(S2.transpose());
  const Eigen::Matrix3d M0 = S1 + S2 * T;
  // Premultiply by C1^-1, C1 = [[0 0 2] [0 -1 0] [2 0 0]].
  Eigen::Matrix3d M;
  M.row(0) = 0.5 * M0.row(2);
  M.row(1) = -M0.row(1);
  M.row(2) = 0.5 * M0.row(0);
  const Eigen::EigenSolver<Eigen::Matrix3d> eig(M);
  if (eig.info() != Eigen::Success) return false;
  int best = -1;
  double best_cond = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(eig.eigenvalues()[k].imag()) > 1e-9 * (1 + std::abs(eig.eigenvalues()[k].real())))
      continue;
    const Eigen::Vector3d v = eig.eigenvectors().col(k).real();
    const double cond = 4 * v[0] * v[2] - v[1] * v[1];
    if (cond > best_cond) {
      best_cond = cond;
      best = k;
    }
  }
  if (best < 0) return false;
  const Eigen::Vector3d a1 = eig.eigenvectors().col(best).real();
  const Eigen::Vector3d a2 = T * a1;
  // Conic in normalised coordinates, then back to pixels: x_n = N x.
  Eigen::Matrix3d Cn;
  Cn << a1[0], 0.5 * a1[1], 0.5 * a2[0], 0.5 * a1[1], a1[2], 0.5 * a2[1], 0.5 * a2[0], 0.5 * a2[1],
      a2[2];
  Eigen::Matrix3d N;
  N << inv, 0, -mx * inv, 0, inv, -my * inv, 0, 0, 1;
  return EllipseFromConic(N.transpose() * Cn * N, e);
}

// Fit, then refit to the points within max(1 px, 2.5 median distances), up to
// three times: occluder edges, border cuts and stray boundary points drop out.
// `pts` is replaced by the final inliers; `rms` is their RMS distance.
bool RobustFit(std::vector<cv::Point2f>* pts, std::vector<cv::Point2f>* scratch, Ellipse* e,
               double* rms) {
  if (!FitEllipseTo(*pts, e)) return false;
  std::vector<double> d;
  for (int iteration = 0; iteration < 3; ++iteration) {
    d.resize(pts->size());
    const EllipseFrame frame(*e);
    for (size_t i = 0; i < pts->size(); ++i) d[i] = frame.Distance((*pts)[i]);
    std::vector<double> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double tol = std::max(1.0, 2.5 * sorted[sorted.size() / 2]);
    scratch->clear();
    for (size_t i = 0; i < pts->size(); ++i) {
      if (d[i] <= tol) scratch->push_back((*pts)[i]);
    }
    if (scratch->size() < 6) return false;
    if (scratch->size() == pts->size() && iteration > 0) break;
    pts->swap(*scratch);
    if (!FitEllipseTo(*pts, e)) return false;
  }
  double sum = 0;
  const EllipseFrame frame(*e);
  for (const cv::Point2f& p : *pts) {
    const double di = frame.Distance(p);
    sum += di * di;
  }
  *rms = std::sqrt(sum / pts->size());
  return true;
}

bool OnImageBorder(const cv::Point& p, const cv::Size& size) {
  return p.x <= 0 || p.y <= 0 || p.x >= size.width - 1 || p.y >= size.height - 1;
}

}  // namespace

RingColourModel RingColourModel::Default() {
  // Nominal blue (20, 60, 200): r = 0.071, g = 0.214; clipping at gain 1.5 gives
  // (30, 90, 255): r = 0.080, g = 0.240. Mean between them. An isotropic 0.07
  // standard deviation puts the 3-sigma boundary 0.21 away: the 50 % mix with
  // white (137, 157, 227) sits at distance ~0.21 (the true edge), neutral grey
  // (1/3, 1/3) at ~4 sigma.
  RingColourModel m;
  m.mean = cv::Vec2d(0.076, 0.227);
  m.covariance = cv::Matx22d(0.07 * 0.07, 0, 0, 0.07 * 0.07);
  return m;
}

RingColourModel RingColourModel::Fit(const cv::Mat& bgr, const cv::Mat& mask, int min_sum,
                                     double edge_regularization) {
  if (bgr.type() != CV_8UC3 || mask.type() != CV_8UC1 || bgr.size() != mask.size()) {
    throw std::invalid_argument(
        "RingColourModel::Fit: expected CV_8UC3 image and CV_8U mask of one size");
  }
  double n = 0, sr = 0, sg = 0, srr = 0, sgg = 0, srg = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      if (!m[x]) continue;
      const double sum = double(row[x][0]) + row[x][1] + row[x][2];
      if (sum < min_sum) continue;
      const double r = row[x][2] / sum, g = row[x][1] / sum;
      n += 1;
      sr += r;
      sg += g;
      srr += r * r;
      sgg += g * g;
      srg += r * g;
    }
  }
  if (n < 20) throw std::invalid_argument("RingColourModel::Fit: fewer than 20 usable pixels");
  RingColourModel model;
  model.mean = cv::Vec2d(sr / n, sg / n);
  const double reg = edge_regularization * edge_regularization;
  model.covariance = cv::Matx22d(
      srr / n - model.mean[0] * model.mean[0] + reg, srg / n - model.mean[0] * model.mean[1],
      srg / n - model.mean[0] * model.mean[1], sgg / n - model.mean[1] * model.mean[1] + reg);
  return model;
}

double RingColourModel::Mahalanobis2(double b, double g, double r) const {
  const double sum = b + g + r;
  if (sum <= 0) return 1e30;
  const cv::Vec2d d(r / sum - mean[0], g / sum - mean[1]);
  const cv::Matx22d inv = covariance.inv();
  return d.dot(inv * d);
}

RingDetector::RingDetector(const RingDetectorConfig& config) : config_(config) { BuildLut(); }

void RingDetector::BuildLut() {
  lut_.assign(1 << 15, 0);
  const double t2 = config_.max_mahalanobis * config_.max_mahalanobis;
  // Bounds of the accepted colours' chromaticity and brightness over every
  // colour in an accepted bin (r = R/S is linear-fractional, so its extremes on
  // a bin's colour cube are at the cube's vertices).
  double r_lo = 1, r_hi = 0, g_lo = 1, g_hi = 0;
  int s_min = 766;
  for (int b = 0; b < 32; ++b)
    for (int g = 0; g < 32; ++g)
      for (int r = 0; r < 32; ++r) {
        // Classify the bin by its centre colour.
        const double B = b * 8 + 4, G = g * 8 + 4, R = r * 8 + 4;
        const bool bright = B + G + R >= config_.min_intensity_sum;
        const bool ring = bright && config_.colour.Mahalanobis2(B, G, R) <= t2;
        lut_[(b << 10) | (g << 5) | r] = ring ? 255 : 0;
        if (!ring) continue;
        for (int v = 0; v < 8; ++v) {
          const int Bv = b * 8 + (v & 1 ? 7 : 0), Gv = g * 8 + (v & 2 ? 7 : 0),
                    Rv = r * 8 + (v & 4 ? 7 : 0);
          const int S = Bv + Gv + Rv;
          s_min = std::min(s_min, S);
          if (S == 0) continue;
          r_lo = std::min(r_lo, double(Rv) / S);
          r_hi = std::max(r_hi, double(Rv) / S);
          g_lo = std::min(g_lo, double(Gv) / S);
          g_hi = std::max(g_hi, double(Gv) / S);
        }
      }
  // The pre-test in 1/64 units: 64 R <= r_hi64 S etc. (all products < 2^16).
  pre_.s_min = s_min;
  pre_.r_lo64 = std::clamp(int(std::floor(64 * r_lo)) - 1, 0, 64);
  pre_.r_hi64 = std::clamp(int(std::ceil(64 * r_hi)) + 1, 0, 64);
  pre_.g_lo64 = std::clamp(int(std::floor(64 * g_lo)) - 1, 0, 64);
  pre_.g_hi64 = std::clamp(int(std::ceil(64 * g_hi)) + 1, 0, 64);
}

// Step 1 for 16 pixels (their B, G, R in three vectors): mask = LUT(colour),
// behind a vectorised pre-test that rejects all 16 when none of them can be in
// an accepted bin (the pre-test's box contains every accepted colour, so the
// mask is exactly the table's). Most of a scene is not ring blue, so most
// blocks end there.
#if CV_SIMD128
inline void RingDetector::Classify16(const cv::v_uint8x16& b8, const cv::v_uint8x16& g8,
                                     const cv::v_uint8x16& r8, std::uint8_t* m) const {
  if (pre_.s_min > 765) {
    std::memset(m, 0, 16);
    return;
  }
  const cv::v_uint16x8 s_min = cv::v_setall_u16(std::uint16_t(pre_.s_min));
  const cv::v_uint16x8 r_lo = cv::v_setall_u16(std::uint16_t(pre_.r_lo64));
  const cv::v_uint16x8 r_hi = cv::v_setall_u16(std::uint16_t(pre_.r_hi64));
  const cv::v_uint16x8 g_lo = cv::v_setall_u16(std::uint16_t(pre_.g_lo64));
  const cv::v_uint16x8 g_hi = cv::v_setall_u16(std::uint16_t(pre_.g_hi64));
  cv::v_uint16x8 b[2], g[2], r[2];
  cv::v_expand(b8, b[0], b[1]);
  cv::v_expand(g8, g[0], g[1]);
  cv::v_expand(r8, r[0], r[1]);
  cv::v_uint16x8 pass[2];
  for (int h = 0; h < 2; ++h) {
    const cv::v_uint16x8 sum = b[h] + g[h] + r[h];
    const cv::v_uint16x8 r64 = r[h] << 6, g64 = g[h] << 6;
    pass[h] = (sum >= s_min) & (r64 <= cv::v_mul_wrap(r_hi, sum)) &
              (r64 >= cv::v_mul_wrap(r_lo, sum)) & (g64 <= cv::v_mul_wrap(g_hi, sum)) &
              (g64 >= cv::v_mul_wrap(g_lo, sum));
  }
  if (!cv::v_check_any(cv::v_pack(pass[0], pass[1]))) {
    std::memset(m, 0, 16);
    return;
  }
  // The table indices of the 16 pixels computed in the vector registers
  // (near blue things, e.g. a towel, whole rows of blocks get here).
  alignas(16) std::uint16_t index[16];
  for (int h = 0; h < 2; ++h) {
    const cv::v_uint16x8 i = ((b[h] >> 3) << 10) | ((g[h] >> 3) << 5) | (r[h] >> 3);
    cv::v_store_aligned(index + 8 * h, i);
  }
  for (int k = 0; k < 16; ++k) m[k] = lut_[index[k]];
}
#endif

// Step 1 for `width` pixels of a row.
void RingDetector::SegmentRow(const std::uint8_t* p, int width, std::uint8_t* m) const {
  int x = 0;
#if CV_SIMD128
  for (; x + 16 <= width; x += 16) {
    cv::v_uint8x16 b8, g8, r8;
    cv::v_load_deinterleave(p + 3 * x, b8, g8, r8);
    Classify16(b8, g8, r8, m + x);
  }
#endif
  for (; x < width; ++x) {
    const std::uint8_t* q = p + 3 * x;
    m[x] = lut_[((q[0] >> 3) << 10) | ((q[1] >> 3) << 5) | (q[2] >> 3)];
  }
}

// Step 1 at half resolution: m[x] classifies pixel 2x of the row, for x <
// half_width (the coarse pass of SegmentCoarseToFine).
void RingDetector::SegmentRowHalf(const std::uint8_t* p, int half_width, std::uint8_t* m) const {
  int x = 0;
#if CV_SIMD128
  // The even pixels of 32: the low byte of each 16-bit lane, packed.
  const cv::v_uint16x8 low = cv::v_setall_u16(0x00FF);
  auto even = [&low](const cv::v_uint8x16& a, const cv::v_uint8x16& b) {
    return cv::v_pack(cv::v_reinterpret_as_u16(a) & low, cv::v_reinterpret_as_u16(b) & low);
  };
  for (; x + 16 <= half_width; x += 16) {
    cv::v_uint8x16 b0, g0, r0, b1, g1, r1;
    cv::v_load_deinterleave(p + 6 * x, b0, g0, r0);
    cv::v_load_deinterleave(p + 6 * x + 48, b1, g1, r1);
    Classify16(even(b0, b1), even(g0, g1), even(r0, r1), m + x);
  }
#endif
  for (; x < half_width; ++x) {
    const std::uint8_t* q = p + 6 * x;
    m[x] = lut_[((q[0] >> 3) << 10) | ((q[1] >> 3) << 5) | (q[2] >> 3)];
  }
}

// Step 1, coarse to fine: the colour test on every other pixel of every other
// row (a quarter of the pixels) finds where ring-coloured things are; the full
// resolution mask is then computed only in a box around each of them that is
// big enough to hold a candidate (>= 4 x 4 coarse pixels, i.e. >= 8 x 8 px;
// a candidate needs 2 min_outer_semi_minor_px = 12 px), with a margin. A box
// whose full-resolution mask reaches its edge (a component continuing
// outside, through pixels the coarse pass did not look at) is grown on that
// side and recomputed until none does, so every component in the boxes is
// whole: the same pixels, runs, m00 and contours as the full-frame mask.
// Everything outside the boxes is 0 in mask_. What this can miss is a
// component none of whose coarse pieces is 4 x 4 (a line or speck a pixel or
// two wide), which the candidate tests would reject anyway.
void RingDetector::SegmentCoarseToFine(const cv::Mat& bgr) {
  const int rows = bgr.rows, cols = bgr.cols;
  const int half_w = cols / 2, half_h = (rows + 1) / 2;
  half_mask_.create(half_h, half_w, CV_8UC1);
  for (int y = 0; y < half_h; ++y)
    SegmentRowHalf(bgr.ptr<std::uint8_t>(2 * y), half_w, half_mask_.ptr<std::uint8_t>(y));
  LabelRuns(half_mask_);
  const cv::Rect image(0, 0, cols, rows);
  boxes_.clear();
  for (const Component& c : components_) {
    if (c.x1 - c.x0 + 1 < 4 || c.y1 - c.y0 + 1 < 4) continue;
    constexpr int kMargin = 4;  // full-resolution pixels around the coarse samples
    boxes_.push_back(cv::Rect(2 * c.x0 - kMargin, 2 * c.y0 - kMargin,
                              2 * (c.x1 - c.x0) + 2 * kMargin + 1,
                              2 * (c.y1 - c.y0) + 2 * kMargin + 1) &
                     image);
  }
  mask_.create(bgr.size(), CV_8UC1);
  mask_.setTo(0);
  auto segment = [&](const cv::Rect& r) {
    for (int y = r.y; y < r.y + r.height; ++y) {
      SegmentRow(bgr.ptr<std::uint8_t>(y) + 3 * r.x, r.width, mask_.ptr<std::uint8_t>(y) + r.x);
    }
  };
  done_.clear();  // boxes whose components are whole
  for (cv::Rect box : boxes_) {
    // A box inside one already done has nothing left to find.
    if (std::any_of(done_.begin(), done_.end(),
                    [&](const cv::Rect& d) { return (box & d) == box; }))
      continue;
    segment(box);
    for (;;) {
      // Ring pixels on an edge of the box that is not the image's.
      auto row_set = [&](int y) {
        const std::uint8_t* m = mask_.ptr<std::uint8_t>(y) + box.x;
        return std::any_of(m, m + box.width, [](std::uint8_t v) { return v != 0; });
      };
      auto col_set = [&](int x) {
        for (int y = box.y; y < box.y + box.height; ++y)
          if (mask_.at<std::uint8_t>(y, x)) return true;
        return false;
      };
      const int x0 = box.x, y0 = box.y, x1 = box.x + box.width, y1 = box.y + box.height;
      const bool left = x0 > 0 && col_set(x0), right = x1 < cols && col_set(x1 - 1);
      const bool top = y0 > 0 && row_set(y0), bottom = y1 < rows && row_set(y1 - 1);
      if (!(left || right || top || bottom)) break;
      // Grown by half its size (at least 16 px) on each side it leaves, so a
      // large thing is covered in a few rounds; only the new strips are tested.
      const int gx = std::max(16, box.width / 2), gy = std::max(16, box.height / 2);
      const cv::Rect grown = cv::Rect(cv::Point(left ? x0 - gx : x0, top ? y0 - gy : y0),
                                      cv::Point(right ? x1 + gx : x1, bottom ? y1 + gy : y1)) &
                             image;
      segment(cv::Rect(cv::Point(grown.x, grown.y), cv::Point(grown.br().x, y0)));       // above
      segment(cv::Rect(cv::Point(grown.x, y1), cv::Point(grown.br().x, grown.br().y)));  // below
      segment(cv::Rect(cv::Point(grown.x, y0), cv::Point(x0, y1)));                      // left
      segment(cv::Rect(cv::Point(x1, y0), cv::Point(grown.br().x, y1)));                 // right
      box = grown;
    }
    done_.push_back(box);
  }
}

int RingDetector::FindRoot(int i) {
  while (parent_[i] != i) {
    parent_[i] = parent_[parent_[i]];
    i = parent_[i];
  }
  return i;
}

// Step 2: 8-connected components of the mask as runs of ring pixels, joined by
// union-find with the overlapping runs of the row above. The work is
// proportional to the number of runs, not of pixels (OpenCV's labelling writes
// a 32-bit label for every pixel of the frame). Components get labels in the
// raster order of their first pixel, as cv::connectedComponents numbers them.
void RingDetector::LabelRuns(const cv::Mat& mask) {
  runs_.clear();
  parent_.clear();
  const int width = mask.cols;
  int prev_begin = 0, prev_end = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const int row_begin = int(runs_.size());
    int x = 0;
    while (x < width) {
      // Skip zero bytes eight at a time.
      while (x + 8 <= width) {
        std::uint64_t w;
        std::memcpy(&w, m + x, 8);
        if (w) break;
        x += 8;
      }
      while (x < width && !m[x]) ++x;
      if (x >= width) break;
      const int x0 = x;
      while (x < width && m[x]) ++x;
      const int id = int(runs_.size());
      runs_.push_back({y, x0, x - 1, id});
      parent_.push_back(id);
    }
    const int row_end = int(runs_.size());
    // Join with the row above: runs overlap 8-connectedly if
    // a.x0 <= b.x1 + 1 and b.x0 <= a.x1 + 1. Both rows are sorted by x.
    int j = prev_begin;
    for (int i = row_begin; i < row_end; ++i) {
      const Run& c = runs_[i];
      while (j < prev_end && runs_[j].x1 + 1 < c.x0) ++j;
      for (int k = j; k < prev_end && runs_[k].x0 <= c.x1 + 1; ++k) {
        const int a = FindRoot(i), b = FindRoot(k);
        if (a != b) parent_[std::max(a, b)] = std::min(a, b);
      }
    }
    prev_begin = row_begin;
    prev_end = row_end;
  }
  // Compact labels in order of each component's first run (raster order), and
  // gather per-component statistics.
  components_.clear();
  for (int i = 0; i < int(runs_.size()); ++i) {
    const int root = FindRoot(i);
    if (root == i) {
      runs_[i].label = int(components_.size());
      components_.push_back(Component());
    } else {
      runs_[i].label = runs_[root].label;  // root < i: already labelled
    }
    Component& c = components_[runs_[i].label];
    const Run& r = runs_[i];
    const int len = r.x1 - r.x0 + 1;
    if (c.area == 0) {
      c.x0 = r.x0;
      c.x1 = r.x1;
      c.y0 = r.y;
    }
    c.x0 = std::min(c.x0, r.x0);
    c.x1 = std::max(c.x1, r.x1);
    c.y1 = r.y;
    c.area += len;
    c.sum_x += 0.5 * double(r.x0 + r.x1) * len;
    c.sum_y += double(r.y) * len;
  }
  // Runs grouped by component (stable: each group in raster order).
  run_order_.resize(runs_.size());
  for (Component& c : components_) c.first_run = 0;
  {
    std::vector<int>& count = count_scratch_;
    count.assign(components_.size() + 1, 0);
    for (const Run& r : runs_) ++count[r.label + 1];
    for (size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
    for (size_t k = 0; k < components_.size(); ++k) {
      components_[k].first_run = count[k];
      components_[k].n_runs = count[k + 1] - count[k];
    }
    for (int i = 0; i < int(runs_.size()); ++i) run_order_[count[runs_[i].label]++] = i;
  }
}

bool RingDetector::ComponentContains(int label, int x, int y) const {
  const Component& c = components_[label];
  for (int k = c.first_run; k < c.first_run + c.n_runs; ++k) {
    const Run& r = runs_[run_order_[k]];
    if (r.y == y && r.x0 <= x && x <= r.x1) return true;
    if (r.y > y) break;
  }
  return false;
}

RingDetectStatus RingDetector::Detect(const cv::Mat& bgr, std::vector<RingDetection>* detections) {
  detections->clear();
  stage_ms_ = StageMs();
  if (bgr.empty() || bgr.type() != CV_8UC3 || bgr.dims != 2) return RingDetectStatus::kBadImage;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const Clock::time_point t0 = Clock::now();
  // 1. Colour segmentation through the table.
  if (config_.coarse_to_fine_segmentation) {
    SegmentCoarseToFine(bgr);
  } else {
    mask_.create(bgr.size(), CV_8UC1);
    for (int y = 0; y < bgr.rows; ++y)
      SegmentRow(bgr.ptr<std::uint8_t>(y), bgr.cols, mask_.ptr<std::uint8_t>(y));
  }
  const Clock::time_point t1 = Clock::now();
  // 2. Components, largest first.
  LabelRuns(mask_);
  order_.clear();
  for (int i = 0; i < int(components_.size()); ++i) {
    const Component& c = components_[i];
    if (c.area >= config_.min_component_area_px &&
        c.x1 - c.x0 + 1 >= 2 * config_.min_outer_semi_minor_px &&
        c.y1 - c.y0 + 1 >= 2 * config_.min_outer_semi_minor_px) {
      order_.push_back(i);
    }
  }
  std::sort(order_.begin(), order_.end(),
            [&](int a, int b) { return components_[a].area > components_[b].area; });
  if (static_cast<int>(order_.size()) > config_.max_candidates)
    order_.resize(config_.max_candidates);
  const Clock::time_point t2 = Clock::now();
  stage_ms_.segment = ms(t0, t1);
  stage_ms_.components = ms(t1, t2);
  // 3-4. Fit and check each.
  for (int label : order_) {
    const Component& c = components_[label];
    const cv::Rect box(c.x0, c.y0, c.x1 - c.x0 + 1, c.y1 - c.y0 + 1);
    // Cheap rejections before any contour work. A ring covers 0.36 pi/4 = 0.28
    // of its bounding box when axis-aligned, down to ~0.17 tilted 60 degrees,
    // turned 45 degrees and a quarter occluded; boxes and towels cover more.
    // And a ring's centroid lies in its hole, not on ring pixels.
    const double box_fill = double(c.area) / box.area();
    if (box_fill > config_.max_bounding_box_fill || box_fill < config_.min_bounding_box_fill)
      continue;
    const bool box_on_border =
        box.x <= 0 || box.y <= 0 || box.x + box.width >= bgr.cols || box.y + box.height >= bgr.rows;
    const int cx = int(std::lround(c.sum_x / c.area)), cy = int(std::lround(c.sum_y / c.area));
    if (!box_on_border && ComponentContains(label, cx, cy)) continue;
    RingDetection d;
    if (Examine(bgr, label, box, c.area, &d)) {
      detections->push_back(d);
      if (static_cast<int>(detections->size()) >= config_.max_marks) break;
    }
  }
  stage_ms_.candidates = ms(t2, Clock::now());
  return RingDetectStatus::kOk;
}

bool RingDetector::Examine(const cv::Mat& bgr, int label, const cv::Rect& box, int area,
                           RingDetection* out) {
  const cv::Size size = bgr.size();
  const cv::Rect roi = (box + cv::Size(2, 2) - cv::Point(1, 1)) & cv::Rect(cv::Point(0, 0), size);
  // The component's own pixels (not another blue blob inside its box).
  component_.create(roi.size(), CV_8UC1);
  component_.setTo(0);
  {
    const Component& c = components_[label];
    for (int k = c.first_run; k < c.first_run + c.n_runs; ++k) {
      const Run& r = runs_[run_order_[k]];
      std::memset(component_.ptr<std::uint8_t>(r.y - roi.y) + (r.x0 - roi.x), 255,
                  size_t(r.x1 - r.x0 + 1));
    }
  }
  contours_.clear();
  hierarchy_.clear();
  cv::findContours(component_, contours_, hierarchy_, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE,
                   roi.tl());
  // The component is connected, so it has one outer contour; its children are holes.
  int top = -1;
  for (size_t i = 0; i < contours_.size(); ++i) {
    if (hierarchy_[i][3] < 0 && (top < 0 || contours_[i].size() > contours_[top].size())) {
      top = static_cast<int>(i);
    }
  }
  if (top < 0 || contours_[top].size() < 12) return false;
  const std::vector<cv::Point>& outline = contours_[top];

  // Outer boundary: points on (near) the convex hull, off the image border. The
  // hull skips the inner arc of a ring opened by an occluder and the notch an
  // occluder cuts.
  // A point is "on the hull" when it is within 1.5 px of the hull edge that
  // spans it along the contour (hull indices come in contour order), which is
  // O(n) where a point-in-polygon test per point would be O(n h).
  bool touches_border = false;
  hull_idx_.clear();
  cv::convexHull(outline, hull_idx_, /*clockwise=*/false, /*returnPoints=*/false);
  std::sort(hull_idx_.begin(), hull_idx_.end());
  outer_pts_.clear();
  const int n_out = static_cast<int>(outline.size());
  for (size_t k = 0; k < hull_idx_.size(); ++k) {
    const int i0 = hull_idx_[k];
    const int i1 = k + 1 < hull_idx_.size() ? hull_idx_[k + 1] : hull_idx_[0] + n_out;
    const cv::Point2d a = outline[i0], b = outline[i1 % n_out];
    const cv::Point2d ab = b - a;
    const double len = std::max(1e-9, std::hypot(ab.x, ab.y));
    for (int i = i0; i < i1; ++i) {
      const cv::Point& p = outline[i % n_out];
      if (OnImageBorder(p, size)) {
        touches_border = true;
        continue;
      }
      const double depth = std::abs(ab.x * (p.y - a.y) - ab.y * (p.x - a.x)) / len;
      if (depth <= 1.5) outer_pts_.emplace_back(float(p.x), float(p.y));
    }
  }
  Ellipse outer;
  double outer_rms = 0;
  if (!RobustFit(&outer_pts_, &work_pts_, &outer, &outer_rms)) return false;
  // Re-collect every outline point near the fitted ellipse (the hull test drops
  // some on a noisy boundary), and fit once more.
  const double outer_tol = std::max(1.0, 2.5 * outer_rms);
  work_pts_.clear();
  const EllipseFrame outer_frame(outer);
  for (const cv::Point& p : outline) {
    if (!OnImageBorder(p, size) &&
        outer_frame.Distance(cv::Point2f(float(p.x), float(p.y))) <= outer_tol) {
      work_pts_.emplace_back(float(p.x), float(p.y));
    }
  }
  if (work_pts_.size() >= outer_pts_.size()) {
    outer_pts_.swap(work_pts_);
    if (!RobustFit(&outer_pts_, &work_pts_, &outer, &outer_rms)) return false;
  }
  if (outer.semi_minor < config_.min_outer_semi_minor_px) return false;
  if (outer_rms > config_.max_fit_rms_px + 0.02 * outer.semi_minor) return false;
  const int min_bins_outer = touches_border ? 5 : config_.min_outer_coverage_bins;
  if (CoverageBins(outer, outer_pts_) < min_bins_outer) return false;

  // Inner boundary: hole contours big enough to be the ring's hole, and for a
  // ring opened by an occluder the outline's inner arc; only points at 0.6..0.95
  // of the outer ellipse (the inner edge is at 0.8).
  const double expected_inner_area = 0.64 * outer.Area();
  inner_pts_.clear();
  const EllipseFrame fitted_outer(outer);
  auto add_inner = [&](const std::vector<cv::Point>& pts) {
    for (const cv::Point& p : pts) {
      if (OnImageBorder(p, size)) continue;
      const double rho = fitted_outer.Rho(p.x, p.y);
      if (rho > 0.6 && rho < 0.95) inner_pts_.emplace_back(float(p.x), float(p.y));
    }
  };
  for (size_t i = 0; i < contours_.size(); ++i) {
    if (hierarchy_[i][3] == top && cv::contourArea(contours_[i]) >= 0.05 * expected_inner_area) {
      add_inner(contours_[i]);
    }
  }
  add_inner(outline);
  Ellipse inner;
  double inner_rms = 0;
  if (!RobustFit(&inner_pts_, &work_pts_, &inner, &inner_rms)) return false;
  if (inner_rms > config_.max_fit_rms_px + 0.02 * inner.semi_minor) return false;
  if (CoverageBins(inner, inner_pts_) < (touches_border ? 5 : config_.min_inner_coverage_bins)) {
    return false;
  }

  // Contour points are pixel centres of ring pixels: move both edges half a
  // pixel outward from the ring's material.
  outer.semi_major += config_.boundary_offset_px;
  outer.semi_minor += config_.boundary_offset_px;
  inner.semi_major -= config_.boundary_offset_px;
  inner.semi_minor -= config_.boundary_offset_px;
  if (inner.semi_minor <= 1.0) return false;

  const ConcentricFit fit = ConcentricCirclesCentre(outer, inner);
  if (!fit.ok) return false;
  if (std::abs(fit.radius_ratio - config_.expected_radius_ratio) > config_.max_radius_ratio_error) {
    return false;
  }
  if (fit.concentricity > config_.max_concentricity) return false;
  const double ring_area = outer.Area() - inner.Area();
  const double fill = area / ring_area;
  if (fill > config_.max_fill_ratio || (!touches_border && fill < config_.min_fill_ratio)) {
    return false;
  }

  // The hole: its bright part much brighter than the ring, and hardly any ring
  // colour in it (a blue towel's "holes" are blue-ish or dark).
  const cv::Scalar ring_bgr = cv::mean(bgr(roi), component_);
  const double ring_grey = ring_bgr[0] * 0.114 + ring_bgr[1] * 0.587 + ring_bgr[2] * 0.299;
  std::vector<float> greys;
  int blue = 0;
  {
    const cv::Rect ibox =
        cv::Rect(cv::Point(int(inner.center.x - inner.semi_major),
                           int(inner.center.y - inner.semi_major)),
                 cv::Size(int(2 * inner.semi_major) + 1, int(2 * inner.semi_major) + 1)) &
        cv::Rect(cv::Point(0, 0), size);
    const int step = std::max(1, int(std::sqrt(double(ibox.area()) / 400.0)));
    const EllipseFrame inner_frame(inner);
    for (int y = ibox.y; y < ibox.y + ibox.height; y += step) {
      const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
      for (int x = ibox.x; x < ibox.x + ibox.width; x += step) {
        if (inner_frame.Rho(x, y) > 0.85) continue;
        const cv::Vec3b p = row[x];
        greys.push_back(float(0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2]));
        if (mask_.at<std::uint8_t>(y, x)) ++blue;
      }
    }
  }
  if (greys.size() < 5) return false;
  const size_t k80 = greys.size() * 8 / 10;
  std::nth_element(greys.begin(), greys.begin() + k80, greys.end());
  if (greys[k80] < config_.min_hole_brightness_ratio * std::max(1.0, ring_grey)) return false;
  if (blue > config_.max_hole_blue_fraction * greys.size()) return false;

  out->outer = outer;
  out->inner = inner;
  out->m00 = area;
  out->center_px = fit.center_px;
  const cv::Vec3d xn = config_.K.inv() * cv::Vec3d(fit.center_px.x, fit.center_px.y, 1.0);
  out->center_normalized = cv::Point2d(xn[0] / xn[2], xn[1] / xn[2]);
  // The ellipse's axis-aligned half extents.
  const double c = std::cos(outer.angle_rad), sn = std::sin(outer.angle_rad);
  const double hx = std::hypot(outer.semi_major * c, outer.semi_minor * sn);
  const double hy = std::hypot(outer.semi_major * sn, outer.semi_minor * c);
  out->border_cut = touches_border || outer.center.x - hx < -0.5 || outer.center.y - hy < -0.5 ||
                    outer.center.x + hx > size.width - 0.5 ||
                    outer.center.y + hy > size.height - 0.5;
  out->radius_ratio = fit.radius_ratio;
  out->concentricity = fit.concentricity;
  out->fill_ratio = fill;
  return true;
}

}  // namespace vsgrasp
