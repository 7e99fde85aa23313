#include "controller/desired_grasp.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace vsgrasp {

namespace {

void SetReason(char* reason, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void SetReason(char* reason, const char* fmt, ...) {
  if (reason == nullptr) return;
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(reason, kReasonCapacity, fmt, args);
  va_end(args);
}

int ForceIndex(char f) {
  switch (f) {
    case 'H':
      return 0;
    case 'L':
      return 1;
    case 'M':
      return 2;
    case 'S':
      return 3;
    case 'T':
      return 4;
    default:
      return -1;
  }
}

}  // namespace

const char* ToString(DesiredGraspStatus status) {
  switch (status) {
    case DesiredGraspStatus::kOk:
      return "ok";
    case DesiredGraspStatus::kBadPayload:
      return "bad_payload";
    case DesiredGraspStatus::kUnsupportedOrientation:
      return "unsupported_orientation";
    case DesiredGraspStatus::kTooWide:
      return "too_wide";
    case DesiredGraspStatus::kNotViewable:
      return "not_viewable";
    case DesiredGraspStatus::kUnreachable:
      return "unreachable";
  }
  return "unknown";
}

Eigen::Vector2d DesiredGrasp::DesiredPoint(const Eigen::Vector2d& mark_mm) const {
  const Eigen::Vector3d p =
      cam_star_T_mark * Eigen::Vector3d(mark_mm.x() / 10.0, mark_mm.y() / 10.0, 0.0);
  return {p.x() / p.z(), p.y() / p.z()};
}

namespace {

// The image of the circle of radius r_cm about the mark's centre, in the
// mark's plane, as a dual conic of normalized image coordinates: with the
// plane's homography H = [x_m y_m t] (camera frame), the circle's dual conic
// diag(r^2, r^2, -1) maps to H diag(r^2, r^2, -1) H^T (Hartley & Zisserman,
// 2nd ed., result 2.14). Closed form rather than a projected polygon:
// SelectGraspStyle asks ~1000 of these a call, inside one control cycle, and
// the 90-gon's 182 projections were most of its time (and 1e-3 off).
struct ProjectedCircle {
  bool in_front = false;  // the whole circle ahead of the camera: an ellipse
  Eigen::Matrix3d dual = Eigen::Matrix3d::Zero();
};

ProjectedCircle ProjectCircle(const Transform& cam_T_mark, double r_cm) {
  const Eigen::Vector3d x_m = cam_T_mark.linear().col(0), y_m = cam_T_mark.linear().col(1);
  const Eigen::Vector3d t = cam_T_mark.translation();
  ProjectedCircle pc;
  // The circle's point nearest the image plane: z = t_z - r |(x_m.z, y_m.z)|.
  pc.in_front = t.z() - r_cm * std::hypot(x_m.z(), y_m.z()) > 1e-6;
  Eigen::Matrix3d H;
  H.col(0) = x_m;
  H.col(1) = y_m;
  H.col(2) = t;
  pc.dual = H * Eigen::Vector3d(r_cm * r_cm, r_cm * r_cm, -1.0).asDiagonal() * H.transpose();
  return pc;
}

// Area of the ellipse with dual conic D: pi sqrt|det D| / |D_33|^(3/2) (for
// x^2/a^2 + y^2/b^2 = 1, D = diag(a^2, b^2, -1): pi a b; invariant to D's scale).
double EllipseArea(const Eigen::Matrix3d& D) {
  return M_PI * std::sqrt(std::abs(D.determinant())) / std::pow(std::abs(D(2, 2)), 1.5);
}

// The ellipse's extent along image axis i (0: x, 1: y), normalized: the
// tangent lines x_i = c, i.e. l = e_i - c e_3 with l^T D l = 0, solve
// D_33 c^2 - 2 D_i3 c + D_ii = 0.
void EllipseExtent(const Eigen::Matrix3d& D, int i, double* lo, double* hi) {
  const double a = D(2, 2), b = D(i, 2), c = D(i, i);
  const double root = std::sqrt(std::max(0.0, b * b - a * c));
  const double c1 = (b - root) / a, c2 = (b + root) / a;
  *lo = std::min(c1, c2);
  *hi = std::max(c1, c2);
}

// Whether the projected circle lies wholly in the image, margin_px inside.
bool EllipseInImage(const ProjectedCircle& pc, const CameraIntrinsics& K, double margin_px) {
  if (!pc.in_front) return false;
  double x_lo, x_hi, y_lo, y_hi;
  EllipseExtent(pc.dual, 0, &x_lo, &x_hi);
  EllipseExtent(pc.dual, 1, &y_lo, &y_hi);
  return K.fx * x_lo + K.cx >= margin_px && K.fy * y_lo + K.cy >= margin_px &&
         K.fx * x_hi + K.cx <= K.width - 1 - margin_px &&
         K.fy * y_hi + K.cy <= K.height - 1 - margin_px;
}

}  // namespace

double ProjectedRingArea(const Transform& cam_T_mark, double diameter_mm, const CameraIntrinsics& K,
                         double margin_px, bool* in_view) {
  const ProjectedCircle outer = ProjectCircle(cam_T_mark, diameter_mm / 20.0);
  if (in_view != nullptr) *in_view = EllipseInImage(outer, K, margin_px);
  if (!outer.in_front) return 0.0;
  const ProjectedCircle inner = ProjectCircle(cam_T_mark, 0.4 * diameter_mm / 10.0);
  // K is affine on normalized coordinates: areas scale by fx fy.
  return K.fx * K.fy * (EllipseArea(outer.dual) - EllipseArea(inner.dual));
}

DesiredGraspStatus MakeDesiredGrasp(const PayloadInput& payload, const GraspStyle& style,
                                    const Transform& ee_T_cam, const CameraIntrinsics& K,
                                    const GraspConfig& config, DesiredGrasp* out, char* reason) {
  if (!payload.valid) {
    SetReason(reason, "payload not decoded");
    return DesiredGraspStatus::kBadPayload;
  }
  if (payload.length_cm <= 0 || payload.width_cm <= 0 || payload.height_cm <= 0) {
    SetReason(reason, "payload sizes %d*%d*%d cm not all positive", payload.length_cm,
              payload.width_cm, payload.height_cm);
    return DesiredGraspStatus::kBadPayload;
  }
  const int force_index = ForceIndex(payload.force);
  if (force_index < 0) {
    SetReason(reason, "payload operation force '%c' is not one of H L M S T", payload.force);
    return DesiredGraspStatus::kBadPayload;
  }
  double op_fraction = 0.0;
  switch (payload.position) {
    case 'u':
      op_fraction = config.upper_fraction;
      break;
    case 'm':
      op_fraction = config.middle_fraction;
      break;
    case 'b':
      op_fraction = config.bottom_fraction;
      break;
    default:
      SetReason(reason, "payload operation position '%c' is not one of u m b", payload.position);
      return DesiredGraspStatus::kBadPayload;
  }
  if (payload.orientation != 'f') {
    SetReason(reason,
              "payload operation orientation '%c' not supported: only front grasps ('f'); "
              "from c* the front mark would be seen edge-on or from behind",
              payload.orientation);
    return DesiredGraspStatus::kUnsupportedOrientation;
  }
  if (payload.length_cm + config.min_clearance_cm > config.gripper_max_width_cm) {
    SetReason(reason, "object is %d cm across, the gripper opens %.1f cm", payload.length_cm,
              config.gripper_max_width_cm);
    return DesiredGraspStatus::kTooWide;
  }
  DesiredGrasp g;
  g.style = style;
  g.diameter_mm = payload.diameter_mm > 0.0 ? payload.diameter_mm : config.default_diameter_mm;
  g.open_width_cm = std::min(config.gripper_max_width_cm, payload.length_cm + config.clearance_cm);
  g.force_n = config.force_n[force_index];

  const double h = payload.height_cm;
  const double y_grasp_cm = (config.placement.mark_height_fraction - op_fraction) * h;
  const double z_grasp_cm = 0.5 * payload.width_cm;
  const double cp = std::cos(style.pitch_rad), sp = std::sin(style.pitch_rad);
  const Eigen::Vector3d z_e(0.0, sp, cp);  // z_m pitched toward +y_m (down)
  const Eigen::Vector3d x_level = style.x_e_along_mark_x
                                      ? Eigen::Vector3d::UnitX()
                                      : Eigen::Vector3d(-Eigen::Vector3d::UnitX());
  // Rolled about z_E (x_level is perpendicular to z_E).
  const Eigen::Vector3d x_e =
      std::cos(style.roll_rad) * x_level + std::sin(style.roll_rad) * z_e.cross(x_level);
  const Eigen::Vector3d y_e = z_e.cross(x_e);
  g.mark_T_ee_grasp.setIdentity();
  g.mark_T_ee_grasp.linear().col(0) = x_e;
  g.mark_T_ee_grasp.linear().col(1) = y_e;
  g.mark_T_ee_grasp.linear().col(2) = z_e;
  g.mark_T_ee_grasp.translation() = Eigen::Vector3d(0.0, y_grasp_cm, z_grasp_cm);
  // Backed off horizontally (z_m is horizontal on the vertical face), not
  // along z_E: see the file comment. The least standoff from standoff_cm up
  // (1 cm steps, to max_standoff_cm) that shows the whole ring at c*: a deep
  // object (a 10 cm box) puts the label closer to the camera, and a large
  // ring then overflows the image.
  for (double standoff = config.standoff_cm;; standoff += 1.0) {
    g.mark_T_ee_pregrasp = Eigen::Translation3d(0.0, 0.0, -standoff) * g.mark_T_ee_grasp;
    g.cam_star_T_mark = (g.mark_T_ee_pregrasp * ee_T_cam).inverse();
    const Eigen::Vector3d center = g.cam_star_T_mark.translation();
    g.depth_cm = center.z();
    if (!(g.depth_cm > 0.0)) {
      SetReason(reason, "mark behind the camera at c*");
      return DesiredGraspStatus::kNotViewable;
    }
    g.features.center_normalized =
        Eigen::Vector2d(center.x() / center.z(), center.y() / center.z());
    g.features.area = ProjectedRingArea(g.cam_star_T_mark, g.diameter_mm, K, config.image_margin_px,
                                        &g.ring_in_view);
    if (g.ring_in_view && g.features.area > 0.0) break;
    if (standoff + 1.0 > config.max_standoff_cm + 1e-9) {
      SetReason(reason, "ring not fully in view at c* (pitch %.0f deg, %s, standoff up to %.0f cm)",
                style.pitch_rad * 180.0 / M_PI, style.x_e_along_mark_x ? "x_E = x_m" : "x_E = -x_m",
                config.max_standoff_cm);
      return DesiredGraspStatus::kNotViewable;
    }
  }
  *out = g;
  return DesiredGraspStatus::kOk;
}

double RingDepthFromAreaCm(double diameter_mm, double area_px, const CameraIntrinsics& K,
                           double cos_tilt) {
  const double r_out = diameter_mm / 20.0, r_in = 0.8 * r_out;
  const double ring_cm2 = M_PI * (r_out * r_out - r_in * r_in);
  return std::sqrt(ring_cm2 * K.fx * K.fy * cos_tilt / area_px);
}

Transform EstimateBaseTMark(const MarkInput& mark, const Transform& base_T_cam, double diameter_mm,
                            const CameraIntrinsics& K) {
  const double z = RingDepthFromAreaCm(diameter_mm, mark.m00_px > 1.0 ? mark.m00_px : 1.0, K);
  const Eigen::Vector3d p_cam(mark.center_normalized.x() * z, mark.center_normalized.y() * z, z);
  const Eigen::Vector3d p = base_T_cam * p_cam;
  Eigen::Vector3d z_m = p - base_T_cam.translation();
  z_m.z() = 0.0;
  if (z_m.norm() < 1e-9) z_m = Eigen::Vector3d::UnitX();
  z_m.normalize();
  const Eigen::Vector3d y_m(0.0, 0.0, -1.0);
  Transform base_T_mark = Transform::Identity();
  base_T_mark.linear().col(0) = y_m.cross(z_m);
  base_T_mark.linear().col(1) = y_m;
  base_T_mark.linear().col(2) = z_m;
  base_T_mark.translation() = p;
  return base_T_mark;
}

JointLimits IkLimitsFromArm(const std::array<double, 3>& lower_rad,
                            const std::array<double, 3>& upper_rad) {
  JointLimits limits;
  for (int i = 0; i < 3; ++i) {
    limits.lower(3 + i) = lower_rad[i];
    limits.upper(3 + i) = upper_rad[i];
  }
  return limits;
}

namespace {

// The straightest insertion of one style at base_T_mark (see SelectGraspStyle):
// the least cost over the pre-grasp branches, its pre-grasp joints in *q_pre.
// Returns the MakeDesiredGrasp status; *cost = 1e300 when unreachable.
DesiredGraspStatus InsertionCost(const PayloadInput& payload, const GraspStyle& style,
                                 const Transform& base_T_mark, double heading_z_m,
                                 const Transform& ee_T_cam, const CameraIntrinsics& K,
                                 const GraspConfig& config, const JointLimits& limits,
                                 const JointVector& q_ref, DesiredGrasp* g, double* cost,
                                 JointVector* q_best, char* reason) {
  *cost = 1e300;
  const DesiredGraspStatus s = MakeDesiredGrasp(payload, style, ee_T_cam, K, config, g, reason);
  if (s != DesiredGraspStatus::kOk) return s;
  const IkSolutions pre = InverseKinematics(base_T_mark * g->mark_T_ee_pregrasp, limits, q_ref);
  // Every pre-grasp branch: the grasp may be in limits from one and not
  // from another, and the straightest insertion may start from any.
  for (int i_pre = 0; i_pre < pre.count; ++i_pre) {
    if (!pre.solutions[i_pre].within_limits) continue;
    const JointVector q_pre = pre.solutions[i_pre].q;
    const IkSolutions grasp = InverseKinematics(base_T_mark * g->mark_T_ee_grasp, limits, q_pre);
    const int i_grasp = SelectSolution(grasp, q_pre);
    if (i_grasp < 0) continue;
    // Straight insertion: the same arm joints at both, and the base facing
    // along z_m (the horizontal back-off), so that it just drives forward.
    double c = std::abs(WrapAngle(q_pre[0] + q_pre[2] - heading_z_m));
    for (int j = 3; j < 6; ++j)
      c = std::max(c, std::abs(WrapAngle(grasp.solutions[i_grasp].q[j] - q_pre[j])));
    if (c < *cost) {
      *cost = c;
      *q_best = q_pre;
    }
  }
  return s;
}

}  // namespace

DesiredGraspStatus SelectGraspStyle(const PayloadInput& payload, const Transform& base_T_mark,
                                    const Transform& ee_T_cam, const CameraIntrinsics& K,
                                    const GraspConfig& config, const JointLimits& limits,
                                    const JointVector& q_ref, DesiredGrasp* out, char* reason,
                                    JointVector* q_pregrasp) {
  DesiredGraspStatus last = DesiredGraspStatus::kUnreachable;
  bool any_viewable = false;
  double best_cost = 1e300;
  GraspStyle best_style;
  JointVector best_q = JointVector::Zero();
  const Eigen::Vector3d z_m = base_T_mark.linear().col(2);
  const double heading_z_m = std::atan2(z_m.y(), z_m.x());
  for (const GraspStyle& style : config.candidate_styles) {
    DesiredGrasp g;
    double cost = 1e300;
    JointVector q = JointVector::Zero();
    const DesiredGraspStatus s = InsertionCost(payload, style, base_T_mark, heading_z_m, ee_T_cam,
                                               K, config, limits, q_ref, &g, &cost, &q, reason);
    if (s == DesiredGraspStatus::kNotViewable) {
      last = s;
      continue;
    }
    if (s != DesiredGraspStatus::kOk) return s;  // a payload problem: no style helps
    any_viewable = true;
    if (cost < best_cost - 1e-9) {
      best_cost = cost;
      best_style = style;
      best_q = q;
      *out = g;
    }
  }
  if (best_cost >= 1e300) {
    if (any_viewable) {
      SetReason(reason, "no grasp style reachable for a mark %.0f cm high",
                base_T_mark.translation().z());
      return DesiredGraspStatus::kUnreachable;
    }
    return last;
  }
  // Refine the pitch between the grid's neighbours (golden section): the
  // heading error grows with the pitch's distance from the one that matches
  // the height, and the grid alone leaves up to ~0.15 rad.
  if (config.refine_pitch_step_rad > 0.0 && best_cost > 1e-6) {
    constexpr double kInvPhi = 0.6180339887498949;
    double a = best_style.pitch_rad - config.refine_pitch_step_rad;
    double b = best_style.pitch_rad + config.refine_pitch_step_rad;
    auto eval = [&](double pitch, DesiredGrasp* g, JointVector* q) {
      GraspStyle st = best_style;
      st.pitch_rad = pitch;
      double cost = 1e300;
      InsertionCost(payload, st, base_T_mark, heading_z_m, ee_T_cam, K, config, limits, q_ref, g,
                    &cost, q, nullptr);
      return cost;
    };
    DesiredGrasp g1, g2;
    JointVector q1 = JointVector::Zero(), q2 = JointVector::Zero();
    double x1 = b - kInvPhi * (b - a), x2 = a + kInvPhi * (b - a);
    double f1 = eval(x1, &g1, &q1), f2 = eval(x2, &g2, &q2);
    for (int it = 0; it < 14; ++it) {
      if (f1 < f2) {
        if (f1 < best_cost) {
          best_cost = f1;
          *out = g1;
          best_q = q1;
        }
        b = x2;
        x2 = x1;
        f2 = f1;
        g2 = g1;
        q2 = q1;
        x1 = b - kInvPhi * (b - a);
        f1 = eval(x1, &g1, &q1);
      } else {
        if (f2 < best_cost) {
          best_cost = f2;
          *out = g2;
          best_q = q2;
        }
        a = x1;
        x1 = x2;
        f1 = f2;
        g1 = g2;
        q1 = q2;
        x2 = a + kInvPhi * (b - a);
        f2 = eval(x2, &g2, &q2);
      }
    }
    if (f1 < best_cost) {
      best_cost = f1;
      *out = g1;
      best_q = q1;
    }
    if (f2 < best_cost) {
      best_cost = f2;
      *out = g2;
      best_q = q2;
    }
  }
  if (q_pregrasp != nullptr) *q_pregrasp = best_q;
  return DesiredGraspStatus::kOk;
}

}  // namespace vsgrasp
