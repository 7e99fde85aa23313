#include "tests/perception/scene_generator.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/mark/mark.h"
#include "common/mark/payload.h"
#include "common/math/rotation.h"

namespace vsgrasp::test {
namespace {

// Drawing happens on a canvas kSuper times larger than the image; a canvas
// point x_c and an image point x_i (pixel centres at integers in both) are
// related by x_c = kSuper x_i + (kSuper - 1) / 2.
constexpr int kSuper = 2;

using Rng = std::mt19937_64;

double Uniform(Rng& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}
bool Chance(Rng& rng, double p) { return Uniform(rng, 0, 1) < p; }
int UniformInt(Rng& rng, int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }

Eigen::Matrix3d CanvasFromImage() {
  Eigen::Matrix3d S;
  S << kSuper, 0, (kSuper - 1) / 2.0, 0, kSuper, (kSuper - 1) / 2.0, 0, 0, 1;
  return S;
}

// A colour that is clearly not the ring's blue (clutter must not be blue by
// accident; the blue distractors are drawn on purpose).
cv::Scalar NonBlueColour(Rng& rng) {
  for (;;) {
    const double b = Uniform(rng, 0, 255), g = Uniform(rng, 0, 255), r = Uniform(rng, 0, 255);
    if (b > r + 25 && b > g + 15) continue;
    return cv::Scalar(b, g, r);
  }
}

// The ring's blue with a shading factor (lit side, shadowed side, folds).
cv::Scalar RingBlue(double shade) {
  return cv::Scalar(kMarkRingSrgb[2] * shade, kMarkRingSrgb[1] * shade, kMarkRingSrgb[0] * shade);
}

// Low-frequency random field in [0, 1], size `size`, features about `cell` px.
cv::Mat SmoothNoise(Rng& rng, cv::Size size, double cell) {
  const int w = std::max(2, int(size.width / cell) + 2),
            h = std::max(2, int(size.height / cell) + 2);
  cv::Mat small(h, w, CV_32F);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) small.at<float>(r, c) = float(Uniform(rng, 0, 1));
  cv::Mat big;
  cv::resize(small, big, size, 0, 0, cv::INTER_CUBIC);
  return big;
}

void DrawBackground(cv::Mat& canvas, Rng& rng) {
  // Base: a smooth random colour field (walls, floor, table).
  const cv::Scalar a = NonBlueColour(rng), b = NonBlueColour(rng);
  const cv::Mat field = SmoothNoise(rng, canvas.size(), Uniform(rng, 150, 500));
  for (int r = 0; r < canvas.rows; ++r) {
    auto* row = canvas.ptr<cv::Vec3b>(r);
    const float* f = field.ptr<float>(r);
    for (int c = 0; c < canvas.cols; ++c) {
      const double t = std::clamp<double>(f[c], 0, 1);
      for (int k = 0; k < 3; ++k) row[c][k] = cv::saturate_cast<uchar>(a[k] * (1 - t) + b[k] * t);
    }
  }
  // Clutter: rectangles, circles, lines, text-like strokes, in non-blue colours.
  const int n = UniformInt(rng, 8, 30);
  for (int i = 0; i < n; ++i) {
    const cv::Point p(UniformInt(rng, 0, canvas.cols), UniformInt(rng, 0, canvas.rows));
    const int s = UniformInt(rng, 10, 220);
    const cv::Scalar colour = NonBlueColour(rng);
    switch (UniformInt(rng, 0, 4)) {
      case 0: {
        const cv::RotatedRect rect(p, cv::Size2f(float(s), float(Uniform(rng, 0.2, 1.5) * s)),
                                   float(Uniform(rng, 0, 180)));
        cv::Point2f pts[4];
        rect.points(pts);
        std::vector<cv::Point> poly(pts, pts + 4);
        cv::fillConvexPoly(canvas, poly, colour, cv::LINE_AA);
        break;
      }
      case 1:
        cv::circle(canvas, p, s / 2, colour, Chance(rng, 0.5) ? -1 : UniformInt(rng, 2, 12),
                   cv::LINE_AA);
        break;
      case 2:
        cv::line(canvas, p, p + cv::Point(UniformInt(rng, -300, 300), UniformInt(rng, -300, 300)),
                 colour, UniformInt(rng, 1, 10), cv::LINE_AA);
        break;
      case 3:
        cv::putText(canvas, "vsgrasp 0123", p, cv::FONT_HERSHEY_SIMPLEX, Uniform(rng, 0.5, 3),
                    colour, UniformInt(rng, 1, 6), cv::LINE_AA);
        break;
      default: {
        // A checker-like patch (QR-ish high-contrast texture outside any ring).
        const int cell = UniformInt(rng, 4, 16);
        for (int y = 0; y < s; y += cell)
          for (int x = 0; x < s; x += cell)
            if (Chance(rng, 0.5)) {
              cv::rectangle(canvas, cv::Rect(p.x + x, p.y + y, cell, cell), cv::Scalar(20, 20, 20),
                            -1);
            }
        break;
      }
    }
  }
}

struct Circle {
  cv::Point2d c;  // canvas px
  double r;
};

bool Overlaps(const Circle& a, const std::vector<Circle>& others, double gap) {
  for (const Circle& o : others) {
    if (std::hypot(a.c.x - o.c.x, a.c.y - o.c.y) < a.r + o.r + gap) return true;
  }
  return false;
}

// A place for a distractor of radius r (canvas px) away from every mark.
bool PlaceAwayFrom(Rng& rng, const cv::Size& canvas, double r, const std::vector<Circle>& marks,
                   cv::Point2d* at) {
  for (int attempt = 0; attempt < 30; ++attempt) {
    const Circle c{{Uniform(rng, 0, canvas.width), Uniform(rng, 0, canvas.height)}, r};
    if (!Overlaps(c, marks, 8)) {
      *at = c.c;
      return true;
    }
  }
  return false;
}

int DrawDistractors(cv::Mat& canvas, Rng& rng, const SceneOptions& o,
                    const std::vector<Circle>& marks) {
  int drawn = 0;
  cv::Point2d at;
  // A blue box: two faces of different shading.
  if (Chance(rng, o.distractor_probability)) {
    const double s = Uniform(rng, 40, 360);
    if (PlaceAwayFrom(rng, canvas.size(), 0.8 * s, marks, &at)) {
      const float angle = float(Uniform(rng, 0, 180));
      const cv::RotatedRect face(at, cv::Size2f(float(s), float(s * Uniform(rng, 0.4, 1.0))),
                                 angle);
      cv::Point2f p[4];
      face.points(p);
      std::vector<cv::Point> poly(p, p + 4);
      cv::fillConvexPoly(canvas, poly, RingBlue(Uniform(rng, 0.7, 1.1)), cv::LINE_AA);
      const cv::Point2f shift(float(Uniform(rng, -0.3, 0.3) * s),
                              float(Uniform(rng, 0.1, 0.3) * s));
      std::vector<cv::Point> side = {p[0], p[1], p[1] + shift, p[0] + shift};
      cv::fillConvexPoly(canvas, side, RingBlue(Uniform(rng, 0.5, 0.8)), cv::LINE_AA);
      ++drawn;
    }
  }
  // A blue towel: blobby outline, folds as shading, holes.
  if (Chance(rng, o.distractor_probability)) {
    const int s = UniformInt(rng, 80, 400);
    if (PlaceAwayFrom(rng, canvas.size(), 0.75 * s, marks, &at)) {
      const cv::Mat shape = SmoothNoise(rng, {s, s}, s / 4.0);
      const cv::Mat folds = SmoothNoise(rng, {s, s}, Uniform(rng, 6, 25));
      for (int r = 0; r < s; ++r)
        for (int c = 0; c < s; ++c) {
          const double dx = (c - s / 2.0) / (s / 2.0), dy = (r - s / 2.0) / (s / 2.0);
          const double v = shape.at<float>(r, c) - 0.5 * (dx * dx + dy * dy);
          if (v < 0.1) continue;
          const int x = int(at.x) - s / 2 + c, y = int(at.y) - s / 2 + r;
          if (x < 0 || y < 0 || x >= canvas.cols || y >= canvas.rows) continue;
          const cv::Scalar col = RingBlue(0.55 + 0.6 * folds.at<float>(r, c));
          canvas.at<cv::Vec3b>(y, x) =
              cv::Vec3b(cv::saturate_cast<uchar>(col[0]), cv::saturate_cast<uchar>(col[1]),
                        cv::saturate_cast<uchar>(col[2]));
        }
      ++drawn;
    }
  }
  // A blue disk (a lid, a plate), seen obliquely.
  if (Chance(rng, o.distractor_probability)) {
    const double r = Uniform(rng, 20, 150);
    if (PlaceAwayFrom(rng, canvas.size(), r, marks, &at)) {
      cv::ellipse(canvas,
                  cv::RotatedRect(at, cv::Size2f(float(2 * r), float(2 * r * Uniform(rng, 0.5, 1))),
                                  float(Uniform(rng, 0, 180))),
                  RingBlue(Uniform(rng, 0.8, 1.1)), -1, cv::LINE_AA);
      ++drawn;
    }
  }
  // A blue hoop with the wrong inner/outer ratio and a white inside: ring-like,
  // but not the mark.
  if (Chance(rng, o.distractor_probability)) {
    const double r = Uniform(rng, 30, 200);
    if (PlaceAwayFrom(rng, canvas.size(), r, marks, &at)) {
      const double ratio = Chance(rng, 0.5) ? Uniform(rng, 0.4, 0.65) : Uniform(rng, 0.91, 0.95);
      const double aspect = Uniform(rng, 0.5, 1.0);
      const float angle = float(Uniform(rng, 0, 180));
      cv::ellipse(canvas,
                  cv::RotatedRect(at, cv::Size2f(float(2 * r), float(2 * r * aspect)), angle),
                  RingBlue(Uniform(rng, 0.8, 1.1)), -1, cv::LINE_AA);
      cv::ellipse(canvas,
                  cv::RotatedRect(
                      at, cv::Size2f(float(2 * r * ratio), float(2 * r * ratio * aspect)), angle),
                  cv::Scalar(250, 250, 250), -1, cv::LINE_AA);
      ++drawn;
    }
  }
  return drawn;
}

// Fills an Ellipse (canvas px) into an 8-bit mask with sub-pixel precision.
void FillEllipse(cv::Mat& mask, const Ellipse& e, uchar value) {
  constexpr int kShift = 4;
  const double f = 1 << kShift;
  cv::ellipse(mask, cv::Point(int(std::lround(e.center.x * f)), int(std::lround(e.center.y * f))),
              cv::Size(int(std::lround(e.semi_major * f)), int(std::lround(e.semi_minor * f))),
              e.angle_rad * 180.0 / M_PI, 0, 360, cv::Scalar(value), -1, cv::LINE_8, kShift);
}

Ellipse ToCanvas(const Ellipse& e) {
  Ellipse c = e;
  c.center = cv::Point2d(kSuper * e.center.x + (kSuper - 1) / 2.0,
                         kSuper * e.center.y + (kSuper - 1) / 2.0);
  c.semi_major *= kSuper;
  c.semi_minor *= kSuper;
  return c;
}

}  // namespace

cv::Matx33d ReferenceCameraK() {
  return cv::Matx33d(816.09924, 0, 391.05409, 0, 800.56461, 221.07601, 0, 0, 1);
}

std::string RandomPayload(std::uint64_t seed) {
  Rng rng(seed);
  const std::string letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
  const std::string serials = "123456789" + letters;
  Payload p;
  p.name = {letters[UniformInt(rng, 0, 51)], letters[UniformInt(rng, 0, 51)]};
  p.serial = serials[UniformInt(rng, 0, int(serials.size()) - 1)];
  p.length_cm = UniformInt(rng, 1, 40);
  p.width_cm = UniformInt(rng, 1, 40);
  p.height_cm = UniformInt(rng, 1, 40);
  p.material = static_cast<Material>(UniformInt(rng, 0, 5));
  p.force = static_cast<Force>(UniformInt(rng, 0, 4));
  p.position = static_cast<GraspPosition>(UniformInt(rng, 0, 2));
  p.orientation = static_cast<GraspOrientation>(UniformInt(rng, 0, 4));
  return EncodePayload(p);
}

Scene GenerateScene(const SceneOptions& o, std::uint64_t seed) {
  Rng rng(seed * 0x9E3779B97F4A7C15ULL + 12345);
  Scene scene;
  const cv::Size canvas_size(o.width * kSuper, o.height * kSuper);
  const Eigen::Matrix3d K = (Eigen::Matrix3d() << o.K(0, 0), o.K(0, 1), o.K(0, 2), o.K(1, 0),
                             o.K(1, 1), o.K(1, 2), o.K(2, 0), o.K(2, 1), o.K(2, 2))
                                .finished();
  const double focal = 0.5 * (o.K(0, 0) + o.K(1, 1));

  // 1. Mark poses (geometry only), so that distractors can keep away from them.
  struct Placed {
    SceneMark truth;
    double label_margin_mm;
  };
  std::vector<Placed> placed;
  std::vector<Circle> circles;
  const int n_marks = UniformInt(rng, o.min_marks, o.max_marks);
  for (int k = 0; k < n_marks; ++k) {
    for (int attempt = 0; attempt < 40; ++attempt) {
      SceneMark m;
      const double d_px =
          std::exp(Uniform(rng, std::log(o.min_diameter_px), std::log(o.max_diameter_px)));
      m.diameter_mm = Uniform(rng, 40, 120);
      m.tilt_rad = Uniform(rng, 0, o.max_tilt_rad);
      const bool cut = Chance(rng, o.border_cut_probability);
      const double r = d_px / 2;
      double u, v;
      if (cut) {
        // Centre within [-0.4 r, 0.6 r] of a random border: the ring crosses it.
        const int side = UniformInt(rng, 0, 3);
        const double off = Uniform(rng, -0.4 * r, 0.6 * r);
        u = Uniform(rng, r, o.width - r);
        v = Uniform(rng, r, o.height - r);
        if (side == 0) u = off;
        if (side == 1) u = o.width - 1 - off;
        if (side == 2) v = off;
        if (side == 3) v = o.height - 1 - off;
      } else {
        if (2 * r + 8 > std::min(o.width, o.height)) continue;
        u = Uniform(rng, r + 4, o.width - r - 4);
        v = Uniform(rng, r + 4, o.height - r - 4);
      }
      // Pose: the centre on the ray through (u, v), at the distance that gives
      // the wanted apparent size; tilted by tilt_rad about a random axis normal to
      // the line of sight; a random spin about the mark's normal.
      const Eigen::Vector3d ray = (K.inverse() * Eigen::Vector3d(u, v, 1)).normalized();
      const double distance_mm = focal * m.diameter_mm / d_px;
      const Eigen::Matrix3d cam_R_ray =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), ray).toRotationMatrix();
      const double phi = Uniform(rng, -M_PI, M_PI);
      const Eigen::Matrix3d R =
          cam_R_ray *
          Eigen::AngleAxisd(m.tilt_rad, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))
              .toRotationMatrix() *
          RotZ(Uniform(rng, -M_PI, M_PI));
      const Eigen::Vector3d t = distance_mm * ray;
      Eigen::Matrix3d P;
      P << R.col(0), R.col(1), t;
      m.image_H_plane = K * P;
      const Eigen::Vector3d c = m.image_H_plane * Eigen::Vector3d(0, 0, 1);
      m.center_px = cv::Point2d(c.x() / c.z(), c.y() / c.z());
      if (!EllipseFromConic(ImageOfCircle(m.image_H_plane, m.diameter_mm / 2), &m.outer) ||
          !EllipseFromConic(ImageOfCircle(m.image_H_plane, 0.4 * m.diameter_mm), &m.inner)) {
        continue;
      }
      m.apparent_diameter_px = 2 * m.outer.semi_major;
      const Circle circle{{kSuper * m.outer.center.x, kSuper * m.outer.center.y},
                          kSuper * m.outer.semi_major * 1.15};
      if (Overlaps(circle, circles, 10)) continue;
      // Cut only if the ellipse really leaves the image (it may not, after tilt).
      m.border_cut = false;
      {
        // Exact test: sample the outer ellipse.
        for (int i = 0; i < 360; ++i) {
          const double a = i * M_PI / 180;
          const double ca = std::cos(m.outer.angle_rad), sa = std::sin(m.outer.angle_rad);
          const double x = m.outer.center.x + m.outer.semi_major * std::cos(a) * ca -
                           m.outer.semi_minor * std::sin(a) * sa;
          const double y = m.outer.center.y + m.outer.semi_major * std::cos(a) * sa +
                           m.outer.semi_minor * std::sin(a) * ca;
          if (x < -0.5 || y < -0.5 || x > o.width - 0.5 || y > o.height - 0.5) m.border_cut = true;
        }
      }
      if (m.border_cut && !cut) continue;  // tilt moved it across the border: place again
      m.payload_text = RandomPayload(rng());
      circles.push_back(circle);
      placed.push_back({m, m.diameter_mm * Uniform(rng, 0.03, 0.15)});
      break;
    }
  }

  // 2. Background, clutter and blue distractors.
  cv::Mat canvas(canvas_size, CV_8UC3);
  DrawBackground(canvas, rng);
  scene.distractors = DrawDistractors(canvas, rng, o, circles);

  // 3. The marks: each rendered at about the canvas's resolution, then warped.
  const Eigen::Matrix3d canvas_H_image = CanvasFromImage();
  for (Placed& p : placed) {
    SceneMark& m = p.truth;
    MarkSpec spec;
    spec.diameter_mm = m.diameter_mm;
    spec.payload_text = m.payload_text;
    spec.margin_mm = p.label_margin_mm;
    const double tex_diameter_px = std::clamp(kSuper * m.apparent_diameter_px * 1.2, 64.0, 1000.0);
    const double ppm = tex_diameter_px / m.diameter_mm;
    const cv::Mat texture = RenderMark(spec, ppm, 2);
    const cv::Matx33d tex_H_plane = MarkPlaneToRenderPixels(spec, ppm);
    Eigen::Matrix3d tex_H_plane_e;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) tex_H_plane_e(r, c) = tex_H_plane(r, c);
    const Eigen::Matrix3d canvas_H_tex = canvas_H_image * m.image_H_plane * tex_H_plane_e.inverse();
    cv::Matx33d warp;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) warp(r, c) = canvas_H_tex(r, c);
    cv::warpPerspective(texture, canvas, warp, canvas.size(), cv::INTER_LINEAR,
                        cv::BORDER_TRANSPARENT);

    // Ring pixels (canvas), for the occluded and visible fractions.
    cv::Mat ring(canvas.size(), CV_8U, cv::Scalar(0));
    FillEllipse(ring, ToCanvas(m.outer), 255);
    FillEllipse(ring, ToCanvas(m.inner), 0);
    const double ring_area_full = kSuper * kSuper * (m.outer.Area() - m.inner.Area());
    cv::Mat occluder(canvas.size(), CV_8U, cv::Scalar(0));
    if (Chance(rng, o.occlusion_probability)) {
      // A finger-like bar across the ring at a random angle; narrowed until it
      // covers at most max_occluded_fraction of the ring.
      const double a = Uniform(rng, -M_PI, M_PI);
      const Ellipse oc = ToCanvas(m.outer);
      const double ca = std::cos(oc.angle_rad), sa = std::sin(oc.angle_rad);
      const cv::Point2f at(float(oc.center.x + oc.semi_major * 0.9 * std::cos(a) * ca -
                                 oc.semi_minor * 0.9 * std::sin(a) * sa),
                           float(oc.center.y + oc.semi_major * 0.9 * std::cos(a) * sa +
                                 oc.semi_minor * 0.9 * std::sin(a) * ca));
      double width = Uniform(rng, 0.2, 1.0) * oc.semi_major;
      const float angle = float(Uniform(rng, 0, 180));
      const double target = Uniform(rng, 0.03, o.max_occluded_fraction);
      for (int shrink = 0; shrink < 12; ++shrink) {
        occluder.setTo(0);
        cv::Point2f q[4];
        cv::RotatedRect(at, cv::Size2f(float(width), float(oc.semi_major * 1.2)), angle).points(q);
        std::vector<cv::Point> poly(q, q + 4);
        cv::fillConvexPoly(occluder, poly, cv::Scalar(255));
        const double covered = cv::countNonZero(ring & occluder) / ring_area_full;
        if (covered <= target) break;
        width *= 0.75;
      }
      canvas.setTo(NonBlueColour(rng), occluder);
    }
    m.occluded_fraction = cv::countNonZero(ring & occluder) / ring_area_full;
    {
      // The code square's image on the canvas (no random numbers drawn here, so
      // the scenes do not depend on it).
      std::vector<cv::Point> square;
      for (int k = 0; k < 4; ++k) {
        const double h = 0.25 * m.diameter_mm;
        const Eigen::Vector3d q = canvas_H_image * m.image_H_plane *
                                  Eigen::Vector3d(k == 1 || k == 2 ? h : -h, k >= 2 ? h : -h, 1);
        square.emplace_back(int(std::lround(q.x() / q.z())), int(std::lround(q.y() / q.z())));
      }
      cv::Mat code(canvas.size(), CV_8U, cv::Scalar(0));
      cv::fillConvexPoly(code, square, cv::Scalar(255));
      const int code_px = cv::countNonZero(code);
      m.code_occluded_fraction =
          code_px > 0 ? double(cv::countNonZero(code & occluder)) / code_px : 0;
    }
    m.visible_fraction = cv::countNonZero(ring & ~occluder) / ring_area_full;
    scene.marks.push_back(m);
  }

  // 4. Camera: area integration, gain, blur, noise, JPEG.
  cv::Mat image;
  cv::resize(canvas, image, cv::Size(o.width, o.height), 0, 0, cv::INTER_AREA);
  scene.gain = Uniform(rng, o.min_gain, o.max_gain);
  image.convertTo(image, -1, scene.gain);
  scene.blur_sigma = Uniform(rng, 0, o.max_blur_sigma_px);
  if (scene.blur_sigma > 0.25) cv::GaussianBlur(image, image, cv::Size(0, 0), scene.blur_sigma);
  scene.noise_sigma = Uniform(rng, 0, o.max_noise_sigma);
  if (scene.noise_sigma > 0) {
    cv::Mat noise(image.size(), CV_32FC3);
    cv::RNG cv_rng(rng());
    cv_rng.fill(noise, cv::RNG::NORMAL, 0.0, scene.noise_sigma);
    cv::Mat f;
    image.convertTo(f, CV_32FC3);
    f += noise;
    f.convertTo(image, CV_8UC3);
  }
  if (Chance(rng, o.jpeg_probability)) {
    scene.jpeg_quality = UniformInt(rng, o.min_jpeg_quality, o.max_jpeg_quality);
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, scene.jpeg_quality});
    image = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  }
  scene.image = image;
  return scene;
}

}  // namespace vsgrasp::test
