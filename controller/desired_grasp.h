#pragma once

// The desired grasp and the desired image features, derived from the mark's
// payload and geometry so that no teaching step is needed (the reference
// taught a desired image instead, which remains an option: TaughtImage in
// servo_config.h).
//
// Frames.
//   {m}  the mark: origin at the ring centre, x right and y down as printed
//        (mark_point_t.mark_mm's axes), z = x cross y INTO the label, as the
//        simulator's ground truth (object_state_t.world_T_mark) publishes it.
//        A point (x, y) mm on the print is (x/10, y/10, 0) cm in {m}.
//   {E}  docs/method.md §2's tool frame: z_E the approach direction, the jaws close
//        along x_E, origin at the grasp centre (TCP).
//   {c*} the desired camera pose, c* = E_pre ee_T_cam, with E_pre the
//        pre-grasp: the grasp pose backed off by standoff_cm horizontally,
//        along -z_m, with the same attitude.
//
// Object model (MarkPlacement): the mark is on the object's face that the robot
// approaches, centred across it, its centre at mark_height_fraction of the
// object's height above the bottom; that face is vertical (y_m points down).
// The payload's sizes LL*WW*HH are read as: length along x_m (across the face,
// so across the jaws in a front grasp), width along z_m (depth behind the
// face), height vertical. The grasp centre lies on the object's vertical axis
// (width/2 behind the face) at the payload's operation position (u/m/b).
//
// Why a pre-grasp: c* at the grasp itself puts the camera (10 cm behind the
// TCP on the simulated robot) a few cm from the label, where the ring cannot be
// seen and alpha m00* would only be reached at ~10 cm. Backing off 15 cm gives
// Z* of 20-30 cm, the reference's regime (Z* = 25-31 cm), the ring fully in
// view at c*, and a straight insertion for the grasp.
//
// Why horizontally, and which pitch. With horizontal jaws this arm (shoulder
// pitch theta4, roll theta5 = +-90 deg, wrist pitch theta6) points z_E along
// the base's heading only with theta6 = 0, and then pitch and height go
// together: z_E is pitched up by pi/2 - theta4 and the TCP is at
// 56.5 cos(theta4) - 6.5 sin(theta4) + 25 cm. A grasp in that family, with a
// pre-grasp backed off horizontally, has the same arm joints at both: the
// insertion is the base driving straight ahead. Other attitudes need theta6
// != 0, the forearm swung sideways and the base turned to compensate, and the
// insertion then sweeps the jaws sideways through the object. So
// SelectGraspStyle prefers, among the styles it can reach, the one whose
// pre-grasp and grasp differ least in the arm joints.
//
// Only front grasps (operation orientation 'f') are implemented: for 'a', 'b',
// 'l', 'r' the camera at c* would see the (front) mark edge-on or from behind,
// where docs/method.md §4.2's homography is degenerate. MakeDesiredGrasp says so in its
// reason instead of guessing.
//
// Every function here runs once per task (not per cycle) but still allocates
// nothing.

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "common/math/approach_law.h"
#include "common/math/kinematics.h"
#include "common/math/rotation.h"
#include "controller/controller_io.h"

namespace vsgrasp {

/// Pinhole intrinsics (no distortion: the simulator's camera is ideal). Defaults:
/// docs/method.md §5's K at 640 x 480, which the simulator reproduces.
struct CameraIntrinsics {
  double fx = 816.09924;
  double fy = 800.56461;
  double cx = 391.05409;
  double cy = 221.07601;
  int width = 640;
  int height = 480;

  Eigen::Vector2d PixelFromNormalized(const Eigen::Vector2d& n) const {
    return {fx * n.x() + cx, fy * n.y() + cy};
  }
  Eigen::Vector2d NormalizedFromPixel(const Eigen::Vector2d& p) const {
    return {(p.x() - cx) / fx, (p.y() - cy) / fy};
  }
};

/// Where the mark sits on its object (see the file comment).
struct MarkPlacement {
  double mark_height_fraction = 0.5;
};

/// How the gripper meets the object in a front grasp: the approach axis z_E is
/// the mark's z_m pitched down by pitch_rad (about x_E), and the jaws close
/// along x_E = +x_m (x_e_along_mark_x) or -x_m: level across the face either
/// way, the two differing by a half turn about z_E, which moves the camera
/// (6 cm along -x_E on the simulated robot) to the other side of the TCP. With this arm (a
/// horizontal shoulder and wrist and a roll joint between them) a level
/// approach with level jaws is reachable only at one height, so the controller
/// picks a style the arm can reach (SelectGraspStyle).
///
/// roll_rad turns the jaws about z_E (positive: x_E toward y_E) off level.
/// The default styles keep them level: rolled 15 deg, the 2.4 cm wide pads
/// met a 6 cm bottle with their edges and the grip stick-slipped (simulator
/// episode), although a roll keeps theta5 off +-90 deg, the edge of the
/// closed-form IK's reach, where the heading is more sensitive to the pitch.
struct GraspStyle {
  double pitch_rad = 0.0;
  bool x_e_along_mark_x = true;
  double roll_rad = 0.0;
};

inline constexpr int kNumGraspStyles = 74;

/// Pitches 0, +-2.5, ..., +-45 deg (level first, then by |pitch|, down before
/// up), level jaws along +x_m, then all along -x_m.
constexpr std::array<GraspStyle, kNumGraspStyles> DefaultGraspStyles() {
  std::array<GraspStyle, kNumGraspStyles> styles{};
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  int n = 0;
  for (int along = 1; along >= 0; --along) {
    for (int k = 0; k <= 18; ++k) {
      for (int sign = 1; sign >= -1; sign -= 2) {
        if (k == 0 && sign < 0) continue;
        styles[n].pitch_rad = sign * k * 2.5 * kDeg;
        styles[n].x_e_along_mark_x = along == 1;
        ++n;
      }
    }
  }
  return styles;
}

struct GraspConfig {
  MarkPlacement placement;
  /// Ring diameter D when the payload is the canonical form (no ";v1;D").
  double default_diameter_mm = 80.0;
  double standoff_cm = 15.0;
  /// The standoff grows (1 cm steps) up to this until the ring is in view at c*.
  double max_standoff_cm = 30.0;
  /// Height of the grasp centre above the object's bottom, as a fraction of
  /// its height, for operation positions u (upper), m (middle), b (bottom).
  double upper_fraction = 0.75;
  double middle_fraction = 0.5;
  double bottom_fraction = 0.25;
  /// The jaws open to length + clearance (capped at the gripper's maximum).
  double clearance_cm = 1.5;
  /// PG70-like: 0 .. 6.8 cm (robot.xml grip_max_width).
  double gripper_max_width_cm = 6.8;
  /// An object needs at least this much room left at the maximum opening.
  double min_clearance_cm = 0.3;
  /// Operation force H, L, M, S, T -> gripping force (N). The PG70 grips up to
  /// about 200 N; the steps roughly halve so "tiny" is still a firm hold.
  std::array<double, 5> force_n = {160.0, 100.0, 60.0, 30.0, 12.0};
  /// Styles SelectGraspStyle considers (DefaultGraspStyles: pitches from 45 deg
  /// up to 45 deg down in 2.5 deg steps, jaws along +x_m then -x_m). With
  /// horizontal jaws this arm reaches each pitch only over a band of heights
  /// ~5-10 cm wide; a 15 deg grid left heights no style reached (16, 24, 34,
  /// 38 cm; tests/controller/controller_unit_test.cc,
  /// SomeStyleReachesEveryMarkHeightUpToHalfAMetre), and the straight
  /// insertion (see the file comment) needs the pitch that matches the height.
  std::array<GraspStyle, kNumGraspStyles> candidate_styles = DefaultGraspStyles();
  /// SelectGraspStyle refines the best style's pitch within +- this (golden
  /// section, 14 steps); 0 keeps the grid's.
  double refine_pitch_step_rad = 2.5 * 3.14159265358979323846 / 180.0;
  /// The ring must project at least this far inside the image at c* (the
  /// standoff grows until it does). The pre-grasp is reached on odometry and
  /// misses c* by up to a few cm and degrees; with a margin of a few px the
  /// ring of a camera-rolled style can sit at the image's edge there, cut, its
  /// code unread, and no turn of the base brings back a ring cut at the top or
  /// bottom of the world. The cost: above ~50 cm no straight
  /// insertion keeps 40 px, and SelectGraspStyle turns at the pre-grasp there.
  double image_margin_px = 40.0;
};

enum class DesiredGraspStatus : std::uint8_t {
  kOk = 0,
  kBadPayload,              ///< invalid payload, size or letter
  kUnsupportedOrientation,  ///< not a front grasp (see the file comment)
  kTooWide,                 ///< wider than the gripper opens
  kNotViewable,             ///< the ring is behind or outside the image at c*
  kUnreachable,             ///< no candidate style is reachable
};
const char* ToString(DesiredGraspStatus status);

struct DesiredGrasp {
  GraspStyle style;
  double diameter_mm = 80.0;
  Transform mark_T_ee_grasp = Transform::Identity();
  Transform mark_T_ee_pregrasp = Transform::Identity();
  Transform cam_star_T_mark = Transform::Identity();
  /// c_m* (normalized) and m00* (px^2) of the ring seen from c*.
  ApproachFeatures features;
  /// Z*: depth of the ring centre in {c*} (cm).
  double depth_cm = 0.0;
  /// The ring lies inside the image at c*, with the margin.
  bool ring_in_view = false;
  double open_width_cm = 0.0;
  double force_n = 0.0;

  /// Normalized image point at c* of a point (x, y) mm on the print.
  Eigen::Vector2d DesiredPoint(const Eigen::Vector2d& mark_mm) const;
};

/// Builds the desired grasp for `payload` in `style`. On failure writes a
/// one-line reason into reason[kReasonCapacity] (if given).
DesiredGraspStatus MakeDesiredGrasp(const PayloadInput& payload, const GraspStyle& style,
                                    const Transform& ee_T_cam, const CameraIntrinsics& K,
                                    const GraspConfig& config, DesiredGrasp* out,
                                    char* reason = nullptr);

/// Projected area (px^2) of the ring {0.4 D <= r <= D/2} of the mark seen from
/// a camera at cam_T_mark: the outer minus the inner circle's image ellipse,
/// in closed form (their dual conics). Sets *in_view to whether the whole
/// outer circle lies in the image with `margin_px`, and returns 0 (not in
/// view) if any of it is behind the camera.
double ProjectedRingArea(const Transform& cam_T_mark, double diameter_mm, const CameraIntrinsics& K,
                         double margin_px, bool* in_view);

/// Depth (cm) of a mark of outer diameter `diameter_mm` whose ring covers
/// `area_px` px^2: m00 = pi (R^2 - (0.8 R)^2) fx fy cos(tilt) / Z^2 (docs/method.md §1's
/// ring, small against Z). cos_tilt 1 is fronto-parallel. area_px > 0.
double RingDepthFromAreaCm(double diameter_mm, double area_px, const CameraIntrinsics& K,
                           double cos_tilt = 1.0);

/// A rough base_T_mark from one detection, for choosing a grasp style before
/// the look-and-move: depth from the ring area assuming a fronto-parallel
/// view, the mark's face assumed vertical and facing the camera. base_T_cam is
/// the camera pose in the generalized chain's frame {0}.
Transform EstimateBaseTMark(const MarkInput& mark, const Transform& base_T_cam, double diameter_mm,
                            const CameraIntrinsics& K);

/// Joint ranges for the IK from the arm's limits (margin included); base joints
/// free (d2 > 0).
JointLimits IkLimitsFromArm(const std::array<double, 3>& lower_rad,
                            const std::array<double, 3>& upper_rad);

/// Among config.candidate_styles whose ring is in view at c* and whose
/// pre-grasp and grasp, placed at base_T_mark, both have an IK solution within
/// `limits` (the grasp's taken nearest the pre-grasp's), keeps the one with
/// the straightest insertion (see the file comment): least max(|delta
/// theta4..6| between the two, |base heading at the pre-grasp - heading of
/// z_m|); ties go to the earlier style. Its pitch is then refined between the
/// grid's neighbours (refine_pitch_step_rad). Writes it
/// to *out and returns kOk, else the last failure (kUnreachable if every style
/// was viewable but unreachable). *q_pregrasp (if given) gets the kept
/// pre-grasp solution, in base_T_mark's base frame. Runs once per plan, not
/// per cycle: ~400 closed-form IK calls (~0.5 ms).
DesiredGraspStatus SelectGraspStyle(const PayloadInput& payload, const Transform& base_T_mark,
                                    const Transform& ee_T_cam, const CameraIntrinsics& K,
                                    const GraspConfig& config, const JointLimits& limits,
                                    const JointVector& q_ref, DesiredGrasp* out,
                                    char* reason = nullptr, JointVector* q_pregrasp = nullptr);

}  // namespace vsgrasp
