// Unit tests of the controller's pieces: the safety layer, task validation,
// the desired grasp and the homography look-and-move.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "controller/desired_grasp.h"
#include "controller/look_and_move.h"
#include "controller/safety.h"
#include "controller/servo_controller.h"
#include "tests/controller/plant.h"

namespace vsgrasp {
namespace {

const PowercubeLimits kArm;
const ModuleLimits& kTheta4 = kArm.modules[0];  // +-2.0 rad, 1.5 rad/s, 3 rad/s^2

TEST(SafetyTest, VelocityIsClampedToTheModulesLimit) {
  EXPECT_DOUBLE_EQ(SaturateModuleVelocity(5.0, 1.2, 0.0, kTheta4, kArm, 0.01), 1.2);
  EXPECT_DOUBLE_EQ(SaturateModuleVelocity(-5.0, -1.2, 0.0, kTheta4, kArm, 0.01), -1.2);
}

TEST(SafetyTest, AccelerationIsLimitedPerCycle) {
  // 0.8 * 3 rad/s^2 * 0.01 s = 0.024 rad/s per cycle.
  EXPECT_NEAR(SaturateModuleVelocity(1.0, 0.0, 0.0, kTheta4, kArm, 0.01), 0.024, 1e-12);
  EXPECT_NEAR(SaturateModuleVelocity(-1.0, 0.5, 0.0, kTheta4, kArm, 0.01), 0.476, 1e-12);
}

TEST(SafetyTest, VelocityTowardALimitAllowsBraking) {
  // 0.01 rad inside the margin-reduced limit (1.95): v <= sqrt(2 * 2.4 * 0.01).
  const double v = SaturateModuleVelocity(1.0, 1.0, 1.94, kTheta4, kArm, 0.01);
  EXPECT_NEAR(v, std::sqrt(2 * 2.4 * 0.01), 1e-12);
  // At or past the limit: nothing further out, but moving back in is fine.
  EXPECT_EQ(SaturateModuleVelocity(0.5, 0.0, 1.99, kTheta4, kArm, 0.01), 0.0);
  EXPECT_LT(SaturateModuleVelocity(-0.5, -0.5, 1.99, kTheta4, kArm, 0.01), 0.0);
  EXPECT_EQ(SaturateModuleVelocity(-0.5, 0.0, -2.5, kTheta4, kArm, 0.01), 0.0);
}

TEST(SafetyTest, RampTargetsAndRatesAreClamped) {
  EXPECT_DOUBLE_EQ(SaturateModuleTarget(3.0, 0.0, kTheta4, kArm), 1.95);
  EXPECT_DOUBLE_EQ(SaturateModuleTarget(-3.0, 0.0, kTheta4, kArm), -1.95);
  EXPECT_DOUBLE_EQ(SaturateModuleTarget(std::nan(""), 0.3, kTheta4, kArm), 0.3);
  EXPECT_DOUBLE_EQ(SaturateRampVelocity(0.0, kTheta4, kArm), 1.2);
  EXPECT_DOUBLE_EQ(SaturateRampVelocity(9.0, kTheta4, kArm), 1.2);
  EXPECT_DOUBLE_EQ(SaturateRampVelocity(0.5, kTheta4, kArm), 0.5);
  EXPECT_DOUBLE_EQ(SaturateRampAcceleration(INFINITY, kTheta4, kArm), 2.4);
}

TEST(SafetyTest, NonFiniteVelocityGivesZero) {
  EXPECT_EQ(SaturateModuleVelocity(std::nan(""), 0.0, 0.0, kTheta4, kArm, 0.01), 0.0);
  EXPECT_EQ(SaturateModuleVelocity(0.1, 0.0, INFINITY, kTheta4, kArm, 0.01), 0.0);
}

TEST(SafetyTest, BaseIsSaturatedInSpeedAndAcceleration) {
  const BaseLimits lim;  // 30 cm/s, 1 rad/s, 50 cm/s^2, 2 rad/s^2
  double v, w;
  SaturateBase(100.0, -5.0, 29.9, -0.999, lim, 0.01, &v, &w);
  EXPECT_DOUBLE_EQ(v, 30.0);
  EXPECT_DOUBLE_EQ(w, -1.0);
  SaturateBase(30.0, 1.0, 0.0, 0.0, lim, 0.01, &v, &w);
  EXPECT_NEAR(v, 0.5, 1e-12);
  EXPECT_NEAR(w, 0.02, 1e-12);
  SaturateBase(std::nan(""), INFINITY, 0.0, 0.0, lim, 0.01, &v, &w);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(w, 0.0);
}

TEST(SafetyTest, SanitizeCountsAndStaleness) {
  std::int64_t count = 0;
  EXPECT_EQ(SanitizeFinite(1.5, &count), 1.5);
  EXPECT_EQ(SanitizeFinite(std::nan(""), &count), 0.0);
  EXPECT_EQ(SanitizeFinite(-INFINITY, &count), 0.0);
  EXPECT_EQ(count, 2);
  EXPECT_TRUE(IsStale(1000000, -1, 0.1));
  EXPECT_FALSE(IsStale(1100000, 1000000, 0.1));
  EXPECT_TRUE(IsStale(1100001, 1000000, 0.1));
}

TEST(TaskValidationTest, AcceptsAGoodTaskAndNamesTheProblemOtherwise) {
  char reason[kReasonCapacity];
  EXPECT_TRUE(ValidateTask(test::FetchTask("Cu", '1', 10, 20, 0.5), reason));
  EXPECT_TRUE(ValidateTask(test::FetchTask("cU", 'z'), reason));
  EXPECT_FALSE(ValidateTask(test::FetchTask("C", '1'), reason));
  EXPECT_NE(std::strstr(reason, "two letters"), nullptr) << reason;
  EXPECT_FALSE(ValidateTask(test::FetchTask("Cu", '0'), reason));
  EXPECT_NE(std::strstr(reason, "serial 48"), nullptr) << reason;
  EXPECT_FALSE(ValidateTask(test::FetchTask("Cu", '1', 0, std::nan(""), 0), reason));
  EXPECT_NE(std::strstr(reason, "not finite"), nullptr) << reason;
}

// The first configured style whose ring is in view at c*.
DesiredGrasp MakeGrasp(const test::PlantObject& o, GraspStyle style = {}, bool any_style = false) {
  DesiredGrasp g;
  char reason[kReasonCapacity] = {};
  const ServoConfig c;
  if (any_style) {
    for (const GraspStyle& s : c.grasp.candidate_styles)
      if (MakeDesiredGrasp(o.payload, s, c.ee_T_cam, c.camera, c.grasp, &g, reason) ==
          DesiredGraspStatus::kOk)
        return g;
    ADD_FAILURE() << "no viewable style: " << reason;
    return g;
  }
  EXPECT_EQ(MakeDesiredGrasp(o.payload, style, c.ee_T_cam, c.camera, c.grasp, &g, reason),
            DesiredGraspStatus::kOk)
      << reason;
  return g;
}

TEST(DesiredGraspTest, CameraAtCStarSeesTheDesiredFeatures) {
  // Put the plant's camera exactly at c* and render: the detection must equal
  // the desired features (an independent projection and area computation).
  test::Plant plant;
  plant.objects.push_back(test::MakeObject("Bx", '1', 100.0, 0.0, 10.0));
  plant.pixel_noise = 0.0;
  for (GraspStyle style :
       {GraspStyle{0.0, true}, GraspStyle{0.1309, true}, GraspStyle{-0.1309, false}}) {
    const DesiredGrasp g = MakeGrasp(plant.objects[0], style);
    // world_T_cam* = world_T_mark * (cam*_T_mark)^-1; move the base so the camera is there.
    const Transform world_T_cam = plant.objects[0].world_T_mark * g.cam_star_T_mark.inverse();
    plant.ee_T_cam = (plant.WorldTEe().inverse() * world_T_cam);
    DetectionsInput d;
    plant.Render(&d);
    ASSERT_EQ(d.num_marks, 1);
    EXPECT_NEAR((d.marks[0].center_normalized - g.features.center_normalized).norm(), 0.0, 1e-9);
    EXPECT_NEAR(d.marks[0].m00_px / g.features.area, 1.0, 2e-3);
    // Every identified point lands on its desired point.
    for (int k = 0; k < d.marks[0].num_points; ++k)
      EXPECT_NEAR(
          (d.marks[0].points[k].normalized - g.DesiredPoint(d.marks[0].points[k].mark_mm)).norm(),
          0.0, 1e-9);
    EXPECT_TRUE(g.ring_in_view);
    EXPECT_GT(g.depth_cm, 15.0);
    EXPECT_LT(g.depth_cm, 35.0);
  }
}

// Where a base motion (turn theta1, drive d2, turn theta3) ends, from the origin.
Eigen::Vector3d EndOfBaseMove(const BaseMove& m) {
  return {m.d2_cm * std::cos(m.theta1_rad), m.d2_cm * std::sin(m.theta1_rad),
          WrapAngle(m.theta1_rad + m.theta3_rad)};
}

TEST(FewestTurnsTest, ReversesToAGoalBehindAndEndsAtTheSamePose) {
  // Behind: turn about, drive, turn back (2 x 170 deg) becomes a reverse drive.
  const BaseMove behind{170.0 * M_PI / 180.0, 12.0, -175.0 * M_PI / 180.0};
  const BaseMove r = FewestTurns(behind);
  EXPECT_NEAR(r.d2_cm, -12.0, 1e-12);
  EXPECT_NEAR(r.theta1_rad, -10.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(r.theta3_rad, 5.0 * M_PI / 180.0, 1e-12);
  // Ahead, or beside with a turn the other way that would cost more: kept.
  for (const BaseMove m :
       {BaseMove{0.3, 20.0, -0.2}, BaseMove{100.0 * M_PI / 180.0, 5.0, -10.0 * M_PI / 180.0}}) {
    const BaseMove k = FewestTurns(m);
    EXPECT_EQ(k.d2_cm, m.d2_cm);
    EXPECT_NEAR(k.theta1_rad, m.theta1_rad, 1e-12);
    EXPECT_NEAR(k.theta3_rad, m.theta3_rad, 1e-12);
  }
  // Any motion: the same end pose, never more turning.
  for (double t1 = -3.1; t1 <= 3.1; t1 += 0.37) {
    for (double t3 = -3.1; t3 <= 3.1; t3 += 0.41) {
      const BaseMove m{t1, 17.0, t3};
      const BaseMove f = FewestTurns(m);
      const Eigen::Vector3d a = EndOfBaseMove(m), b = EndOfBaseMove(f);
      EXPECT_NEAR((a.head<2>() - b.head<2>()).norm(), 0.0, 1e-9) << t1 << " " << t3;
      EXPECT_NEAR(WrapAngle(a.z() - b.z()), 0.0, 1e-9) << t1 << " " << t3;
      EXPECT_LE(std::abs(f.theta1_rad) + std::abs(f.theta3_rad),
                std::abs(WrapAngle(t1)) + std::abs(WrapAngle(t3)) + 1e-9);
    }
  }
}

// Where a route (its first leg, then a straight drive) ends, from the origin.
Eigen::Vector3d EndOfRoute(const BaseRoute& r) {
  Eigen::Vector3d e = EndOfBaseMove(r.first);
  e.x() += r.then_drive_cm * std::cos(e.z());
  e.y() += r.then_drive_cm * std::sin(e.z());
  return e;
}

TEST(RouteWithFewestTurnsTest, ALateralGoalIsReachedBackingUpInsteadOfTurningAQuarter) {
  // 3 cm to the left, same heading: the IK's way is a quarter turn, 3 cm, a
  // quarter turn back.
  const BaseMove lateral{M_PI / 2, 3.0, -M_PI / 2};
  const BaseRoute r = RouteWithFewestTurns(lateral, 20.0, 0.2);
  EXPECT_EQ(r.then_drive_cm, 20.0);
  EXPECT_LT(r.first.d2_cm, 0.0);  // in reverse, away from the table
  const double turn = std::abs(r.first.theta1_rad) + std::abs(r.first.theta3_rad);
  EXPECT_NEAR(turn, 2.0 * std::atan2(3.0, 20.0), 1e-9);
  EXPECT_LT((EndOfRoute(r) - EndOfBaseMove(lateral)).norm(), 1e-9);
  // No back_cm: the direct move (as FewestTurns drives it).
  const BaseRoute direct = RouteWithFewestTurns(lateral, 0.0, 0.2);
  EXPECT_EQ(direct.then_drive_cm, 0.0);
  EXPECT_NEAR(direct.first.theta1_rad, FewestTurns(lateral).theta1_rad, 1e-12);
  // Straight ahead, or turning in place only: nothing to save, direct.
  for (const BaseMove m : {BaseMove{0.0, 25.0, 0.0}, BaseMove{0.7, 0.0, 0.0}}) {
    const BaseRoute k = RouteWithFewestTurns(m, 20.0, 0.2);
    EXPECT_EQ(k.then_drive_cm, 0.0);
    EXPECT_LT((EndOfRoute(k) - EndOfBaseMove(m)).norm(), 1e-9);
  }
  // Any motion: the same end pose, and never more turning than the direct
  // way less min_saving_rad when the route is taken; with a negative saving
  // (MOVE's bumper recovery) the route is taken up to that much more.
  for (const double saving : {0.2, -1.0}) {
    for (double t1 = -3.1; t1 <= 3.1; t1 += 0.37) {
      for (double t3 = -3.1; t3 <= 3.1; t3 += 0.41) {
        for (const double d2 : {0.0, 4.0, 35.0}) {
          const BaseMove m{t1, d2, t3};
          const BaseRoute k = RouteWithFewestTurns(m, 20.0, saving);
          const Eigen::Vector3d a = EndOfBaseMove(m), b = EndOfRoute(k);
          EXPECT_NEAR((a.head<2>() - b.head<2>()).norm(), 0.0, 1e-9) << t1 << " " << t3;
          EXPECT_NEAR(WrapAngle(a.z() - b.z()), 0.0, 1e-9) << t1 << " " << t3;
          const BaseMove f = FewestTurns(m);
          const double direct_turn = std::abs(f.theta1_rad) + std::abs(f.theta3_rad);
          const double turn = std::abs(k.first.theta1_rad) + std::abs(k.first.theta3_rad);
          if (k.then_drive_cm > 0.0) {
            EXPECT_LE(turn, direct_turn - saving + 1e-9);
          }
        }
      }
    }
  }
}

// The closed form (dual conics) against the ring projected as a 20000-gon,
// over poses from face-on at 15 cm to 60 deg off at 80 cm, off-centre; and
// the in-view answer against the polygon's, wherever the polygon is not
// within half a pixel of the margin.
TEST(DesiredGraspTest, ProjectedRingAreaMatchesADensePolygon) {
  const CameraIntrinsics K;
  const double diameter_mm = 50.0, margin_px = 4.0;
  auto polygon = [&](const Transform& cam_T_mark, double r_cm, double* min_edge_px) {
    constexpr int kSides = 20000;
    double area = 0.0;
    *min_edge_px = 1e300;
    Eigen::Vector2d prev = Eigen::Vector2d::Zero();
    for (int i = 0; i <= kSides; ++i) {
      const double a = 2.0 * M_PI * i / kSides;
      const Eigen::Vector3d p =
          cam_T_mark * Eigen::Vector3d(r_cm * std::cos(a), r_cm * std::sin(a), 0.0);
      const Eigen::Vector2d px = K.PixelFromNormalized({p.x() / p.z(), p.y() / p.z()});
      *min_edge_px =
          std::min({*min_edge_px, px.x(), px.y(), K.width - 1 - px.x(), K.height - 1 - px.y()});
      if (i > 0) area += prev.x() * px.y() - px.x() * prev.y();
      prev = px;
    }
    return 0.5 * std::abs(area);
  };
  int compared = 0, in_view_seen = 0, out_of_view_seen = 0;
  for (double depth_cm : {15.0, 30.0, 80.0}) {
    for (double tilt_rad : {0.0, 0.5, 1.05}) {
      for (double off : {-0.25, 0.0, 0.2}) {
        Transform cam_T_mark = Transform::Identity();
        cam_T_mark.linear() = RotY(tilt_rad) * RotX(0.3 * tilt_rad);
        cam_T_mark.translation() = Eigen::Vector3d(off * depth_cm, -0.5 * off * depth_cm, depth_cm);
        double edge_outer = 0.0, edge_inner = 0.0;
        const double expected = polygon(cam_T_mark, diameter_mm / 20.0, &edge_outer) -
                                polygon(cam_T_mark, 0.4 * diameter_mm / 10.0, &edge_inner);
        bool in_view = false;
        const double area = ProjectedRingArea(cam_T_mark, diameter_mm, K, margin_px, &in_view);
        EXPECT_NEAR(area / expected, 1.0, 1e-6) << depth_cm << " " << tilt_rad << " " << off;
        if (std::abs(edge_outer - margin_px) > 0.5) {
          EXPECT_EQ(in_view, edge_outer >= margin_px) << depth_cm << " " << tilt_rad << " " << off;
          (in_view ? in_view_seen : out_of_view_seen)++;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 27);
  EXPECT_GT(in_view_seen, 5);
  EXPECT_GE(out_of_view_seen, 3);
  // Partly behind the camera: not in view, no area.
  Transform behind = Transform::Identity();
  behind.linear() = RotY(1.5);
  behind.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  bool in_view = true;
  EXPECT_EQ(ProjectedRingArea(behind, diameter_mm, K, margin_px, &in_view), 0.0);
  EXPECT_FALSE(in_view);
}

TEST(DesiredGraspTest, GraspCentreFollowsThePayload) {
  const ServoConfig c;
  test::PlantObject o = test::MakeObject("Bx", '1', 100.0, 0.0, 10.0, 5, 6, 12);
  for (char pos : {'u', 'm', 'b'}) {
    o.payload.position = pos;
    const DesiredGrasp g = MakeGrasp(o, {}, true);
    const double frac = pos == 'u'   ? c.grasp.upper_fraction
                        : pos == 'm' ? c.grasp.middle_fraction
                                     : c.grasp.bottom_fraction;
    // Mark centre at half height; y_m is down.
    EXPECT_NEAR(g.mark_T_ee_grasp.translation().y(), (0.5 - frac) * 12.0, 1e-12);
    EXPECT_NEAR(g.mark_T_ee_grasp.translation().z(), 3.0, 1e-12);  // width / 2 behind the label
    EXPECT_NEAR(g.mark_T_ee_grasp.translation().x(), 0.0, 1e-12);
    EXPECT_NEAR(g.open_width_cm, 5.0 + c.grasp.clearance_cm, 1e-12);
    // The pre-grasp backs off along -z_m (horizontally), by standoff_cm or the whole cm
    // more that keep the ring image_margin_px inside the image at c*.
    const double backoff_cm =
        g.mark_T_ee_grasp.translation().z() - g.mark_T_ee_pregrasp.translation().z();
    EXPECT_GE(backoff_cm, c.grasp.standoff_cm - 1e-9);
    EXPECT_LE(backoff_cm, c.grasp.max_standoff_cm + 1e-9);
    EXPECT_NEAR(backoff_cm, std::round(backoff_cm), 1e-9);
    EXPECT_TRUE(g.ring_in_view);
  }
  double last = 1e9;
  for (char f : {'H', 'L', 'M', 'S', 'T'}) {
    o.payload.force = f;
    const DesiredGrasp g = MakeGrasp(o);
    EXPECT_LT(g.force_n, last);
    EXPECT_GT(g.force_n, 0.0);
    last = g.force_n;
  }
}

TEST(DesiredGraspTest, RejectsWhatItCannotGrasp) {
  const ServoConfig c;
  char reason[kReasonCapacity];
  DesiredGrasp g;
  test::PlantObject o = test::MakeObject("Bx", '1', 100.0, 0.0, 10.0);
  o.payload.orientation = 'l';
  EXPECT_EQ(MakeDesiredGrasp(o.payload, {}, c.ee_T_cam, c.camera, c.grasp, &g, reason),
            DesiredGraspStatus::kUnsupportedOrientation);
  o = test::MakeObject("Bx", '1', 100.0, 0.0, 10.0, 7);
  EXPECT_EQ(MakeDesiredGrasp(o.payload, {}, c.ee_T_cam, c.camera, c.grasp, &g, reason),
            DesiredGraspStatus::kTooWide);
  o = test::MakeObject("Bx", '1', 100.0, 0.0, 10.0);
  o.payload.force = 'X';
  EXPECT_EQ(MakeDesiredGrasp(o.payload, {}, c.ee_T_cam, c.camera, c.grasp, &g, reason),
            DesiredGraspStatus::kBadPayload);
  EXPECT_NE(std::strstr(reason, "force 'X'"), nullptr) << reason;
  o = test::MakeObject("Bx", '1', 100.0, 0.0, 10.0);
  GraspConfig close = c.grasp;
  close.standoff_cm = 0.0;  // the camera 9 cm from the label: the ring overfills the image
  close.max_standoff_cm = 0.0;
  EXPECT_EQ(MakeDesiredGrasp(o.payload, {}, c.ee_T_cam, c.camera, close, &g, reason),
            DesiredGraspStatus::kNotViewable);
  // Allowed to back off, it takes the least standoff that shows the ring.
  close.max_standoff_cm = 30.0;
  ASSERT_EQ(MakeDesiredGrasp(o.payload, {}, c.ee_T_cam, c.camera, close, &g, reason),
            DesiredGraspStatus::kOk)
      << reason;
  EXPECT_TRUE(g.ring_in_view);
  const double standoff = -(g.mark_T_ee_grasp.inverse() * g.mark_T_ee_pregrasp).translation().z();
  EXPECT_GT(standoff, 0.5);
  DesiredGrasp nearer;
  close.standoff_cm = close.max_standoff_cm = standoff - 1.0;
  EXPECT_EQ(MakeDesiredGrasp(o.payload, {}, c.ee_T_cam, c.camera, close, &nearer, reason),
            DesiredGraspStatus::kNotViewable);
}

// Synthetic docs/method.md §4.2: a plane of points seen from {c}, {c'} and {c*}.
TEST(DesiredGraspTest, SomeStyleReachesEveryMarkHeightUpToHalfAMetre) {
  // With horizontal jaws this arm reaches each approach pitch only over a band
  // of heights; the default styles (5 deg steps) must leave no gap from the
  // floor to 56 cm (the coffee-table objects' marks are at 41-48 cm), at any
  // distance (the base drives). A 15 deg grid failed at 16, 24, 34, 38 cm.
  const ServoConfig c;
  const JointLimits limits = IkLimitsFromArm({-1.95, -2.85, -1.95}, {1.95, 2.85, 1.95});
  for (double x_cm : {40.0, 82.0, 150.0}) {
    for (double z_cm = 0.0; z_cm <= 56.0; z_cm += 1.0) {
      test::PlantObject o = test::MakeObject("Wb", '1', x_cm, 20.0, 0.0, 6, 6, 24, 36.0);
      o.world_T_mark.translation().z() = z_cm;
      DesiredGrasp g;
      char reason[kReasonCapacity] = {};
      EXPECT_EQ(SelectGraspStyle(o.payload, o.world_T_mark, c.ee_T_cam, c.camera, c.grasp, limits,
                                 ApproachJointVector(c.search_arm_rad), &g, reason),
                DesiredGraspStatus::kOk)
          << "mark at " << x_cm << " cm, " << z_cm << " cm high: " << reason;
    }
  }
  // Above the wrist's reach, none does, with the reason.
  test::PlantObject high = test::MakeObject("Wb", '1', 82.0, 20.0, 0.0, 6, 6, 24, 36.0);
  high.world_T_mark.translation().z() = 75.0;
  DesiredGrasp g;
  char reason[kReasonCapacity] = {};
  EXPECT_EQ(SelectGraspStyle(high.payload, high.world_T_mark, c.ee_T_cam, c.camera, c.grasp, limits,
                             ApproachJointVector(c.search_arm_rad), &g, reason),
            DesiredGraspStatus::kUnreachable);
  EXPECT_NE(std::strstr(reason, "75 cm high"), nullptr) << reason;
}

TEST(DesiredGraspTest, ChosenStyleInsertsByDrivingStraightAhead) {
  // The kept pre-grasp faces along z_m (the horizontal back-off), and the
  // grasp has the same arm joints: the insertion is a straight drive. On the
  // table heights of the home scene (marks at 41-48 cm) and below them; above
  // ~50 cm no straight insertion keeps the ring GraspConfig::image_margin_px
  // inside the image at c*.
  const ServoConfig c;
  const JointLimits limits = IkLimitsFromArm({-1.95, -2.85, -1.95}, {1.95, 2.85, 1.95});
  for (double z_cm = 30.0; z_cm <= 48.0; z_cm += 3.0) {
    test::PlantObject o = test::MakeObject("Wb", '1', 70.0, -10.0, 0.0, 6, 6, 24, 36.0);
    o.world_T_mark.translation().z() = z_cm;
    DesiredGrasp g;
    JointVector q_pre;
    ASSERT_EQ(SelectGraspStyle(o.payload, o.world_T_mark, c.ee_T_cam, c.camera, c.grasp, limits,
                               ApproachJointVector(c.search_arm_rad), &g, nullptr, &q_pre),
              DesiredGraspStatus::kOk)
        << z_cm;
    // z_m = +x here: the base must face +x.
    EXPECT_LT(std::abs(WrapAngle(q_pre[0] + q_pre[2])), 0.03) << "mark " << z_cm << " cm high";
    // The grasp from the pre-grasp's base frame: the same arm, 15 cm ahead.
    Transform world_T_base_pre = Transform::Identity();
    world_T_base_pre.linear() = RotZ(q_pre[0] + q_pre[2]);
    world_T_base_pre.translation() =
        Eigen::Vector3d(q_pre[1] * std::cos(q_pre[0]), q_pre[1] * std::sin(q_pre[0]), 0.0);
    const IkSolutions grasp = InverseKinematics(
        world_T_base_pre.inverse() * o.world_T_mark * g.mark_T_ee_grasp, limits, q_pre);
    JointVector from = q_pre;
    from.head<3>().setZero();
    const int i = SelectSolution(grasp, from);
    ASSERT_GE(i, 0);
    EXPECT_LT((grasp.solutions[i].q.tail<3>() - q_pre.tail<3>()).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT(std::abs(grasp.solutions[i].q[0]), 0.03) << "mark " << z_cm << " cm high";
    const double backoff_cm =
        g.mark_T_ee_grasp.translation().z() - g.mark_T_ee_pregrasp.translation().z();
    EXPECT_NEAR(grasp.solutions[i].q[1], backoff_cm, 0.5);
  }
}

TEST(LookAndMoveTest, HomographySolverRecoversThePoseAndPlane) {
  const Transform cam_T_mark = TransformFromRpyP({0.1, -0.2, 0.05}, {2.0, 3.0, 40.0});
  const Transform cam_prime_T_cam = TransformFromRpyP({0.02, 0.05, -0.01}, {4.0, -1.0, 2.0});
  const Transform cam_star_T_cam_prime = TransformFromRpyP({-0.05, 0.1, 0.02}, {-1.0, 2.0, 12.0});
  Correspondences c1, c2;
  for (int r = 0; r < 5; ++r)
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d m(-2.0 + k, -2.0 + r, 0.0);
      const Eigen::Vector3d a = cam_T_mark * m;
      const Eigen::Vector3d b = cam_prime_T_cam * a;
      const Eigen::Vector3d s = cam_star_T_cam_prime * b;
      c1.Add(a.head<2>() / a.z(), b.head<2>() / b.z());
      c2.Add(b.head<2>() / b.z(), s.head<2>() / s.z());
    }
  HomographyLookAndMove solver;
  Plane plane;
  ASSERT_EQ(solver.EstimatePlane(c1, cam_prime_T_cam, &plane), LookStatus::kOk);
  const Transform cam_prime_T_mark = cam_prime_T_cam * cam_T_mark;
  const Eigen::Vector3d n_true = -cam_prime_T_mark.linear().col(2);
  EXPECT_NEAR((plane.normal - n_true).norm(), 0.0, 1e-6);
  EXPECT_NEAR(plane.distance_cm, -n_true.dot(cam_prime_T_mark.translation()), 1e-5);
  Transform est;
  ASSERT_EQ(solver.EstimatePose(c2, plane, &est), LookStatus::kOk);
  EXPECT_NEAR((est.translation() - cam_star_T_cam_prime.translation()).norm(), 0.0, 1e-5);
  EXPECT_LT(RotationAngleBetween(est.linear(), cam_star_T_cam_prime.linear()), 1e-7);
  // The same through RANSAC, with one gross outlier.
  HomographyLookAndMoveOptions o;
  o.use_ransac = true;
  HomographyLookAndMove robust(o);
  c2.to[7] += Eigen::Vector2d(0.05, -0.04);
  ASSERT_EQ(robust.EstimatePose(c2, plane, &est), LookStatus::kOk);
  EXPECT_NEAR((est.translation() - cam_star_T_cam_prime.translation()).norm(), 0.0, 1e-4);
  // Too few points.
  Correspondences few;
  for (int i = 0; i < 3; ++i) few.Add(c1.from[i], c1.to[i]);
  EXPECT_EQ(solver.EstimatePlane(few, cam_prime_T_cam, &plane), LookStatus::kTooFewPoints);
}

TEST(LookAndMoveTest, TransformPlaneKeepsPointsOnIt) {
  Plane p;
  p.normal = Eigen::Vector3d(0.1, -0.2, -1.0).normalized();
  p.distance_cm = 30.0;
  const Transform b_T_a = TransformFromRpyP({0.3, -0.1, 0.2}, {5.0, -3.0, 2.0});
  const Plane q = TransformPlane(b_T_a, p);
  // A point on the plane in a: n^T X + d = 0.
  const Eigen::Vector3d x_a =
      -p.distance_cm * p.normal + Eigen::Vector3d(0.3, 0.2, 0.0).cross(p.normal);
  ASSERT_NEAR(p.normal.dot(x_a) + p.distance_cm, 0.0, 1e-9);
  EXPECT_NEAR(q.normal.dot(b_T_a * x_a) + q.distance_cm, 0.0, 1e-9);
}

}  // namespace
}  // namespace vsgrasp
