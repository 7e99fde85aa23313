// Tests of the simulated world: the robot model's kinematics against docs/method.md §2's
// ForwardKinematics, the robot configuration, the marks the home scene wears.

#include "simulator/world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/mark/payload.h"
#include "common/math/kinematics.h"
#include "common/math/rotation.h"

namespace vsgrasp::sim {
namespace {

// For random joint values the simulated end-effector pose equals docs/method.md's
// forward kinematics (from the base's pose) within 1 mm and 0.1 degree. The base
// pose (x, y, yaw) is expressed as the generalized joints theta1 = atan2(y, x),
// d2 = |(x, y)|, theta3 = yaw - theta1 with the world as frame 0; the held arm_j1
// adds to theta3 (same vertical axis).
TEST(WorldTest, EndEffectorPoseMatchesMethodForwardKinematics) {
  World world(World::DefaultSceneFile());
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> xy(-1.0, 1.0), yaw(-M_PI, M_PI), j1(-0.5, 0.5);
  std::uniform_real_distribution<double> q4(-2.0, 2.0), q5(-2.9, 2.9), q6(-2.0, 2.0);
  double worst_mm = 0, worst_deg = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const BasePose2d base{xy(rng), xy(rng), yaw(rng)};
    const std::array<double, 4> arm = {trial % 2 == 0 ? 0.0 : j1(rng), q4(rng), q5(rng), q6(rng)};
    world.SetBasePose(base);
    world.SetArmPositions(arm);
    JointVector q;
    const double theta1 = std::atan2(base.y_m, base.x_m);
    q << theta1, 100.0 * std::hypot(base.x_m, base.y_m), base.yaw_rad + arm[0] - theta1, arm[1],
        arm[2], arm[3];
    const Transform fk = ForwardKinematics(q);
    const Transform sim = world.world_T_ee_cm();
    const double err_mm = 10.0 * (fk.translation() - sim.translation()).norm();
    const double err_deg = RotationAngleBetween(fk.linear(), sim.linear()) * 180.0 / M_PI;
    worst_mm = std::max(worst_mm, err_mm);
    worst_deg = std::max(worst_deg, err_deg);
    ASSERT_LT(err_mm, 1.0) << "trial " << trial;
    ASSERT_LT(err_deg, 0.1) << "trial " << trial;
    // The world's own conversion to generalized joints gives the same FK.
    const Transform fk2 = ForwardKinematics(world.GeneralizedJoints());
    ASSERT_LT((fk2.translation() - sim.translation()).norm(), 0.1);
  }
  // MuJoCo composes the same rigid transforms in double precision.
  EXPECT_LT(worst_mm, 1e-6);
  EXPECT_LT(worst_deg, 1e-6);
}

TEST(WorldTest, ArmBaseSitsAt25cmAboveTheBaseFrame) {
  World world(World::DefaultSceneFile());
  world.SetBasePose({0.3, -0.2, 0.7});
  const Transform base_T_mount =
      world.world_T_base_cm().inverse() * world.world_T_body_cm("arm_mount");
  EXPECT_NEAR((base_T_mount.translation() - Eigen::Vector3d(0, 0, 25)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(RotationAngleBetween(base_T_mount.linear(), Eigen::Matrix3d::Identity()), 0.0, 1e-9);
}

TEST(WorldTest, RobotConfigIsReadFromTheModel) {
  World world(World::DefaultSceneFile());
  const RobotConfig& c = world.config();
  EXPECT_DOUBLE_EQ(c.base_watchdog_s, 0.25);
  EXPECT_GT(c.base_max_v_m_s, 0.0);
  EXPECT_NEAR(c.grip_max_width_m, 0.068, 1e-12);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(c.arm_hard_min_rad[i], c.arm_soft_min_rad[i]);
    EXPECT_GT(c.arm_hard_max_rad[i], c.arm_soft_max_rad[i]);
    EXPECT_GT(c.arm_max_vel_rad_s[i], 0.0);
  }
}

TEST(WorldTest, CameraIsRigidlyMountedOnTheEndEffector) {
  World world(World::DefaultSceneFile());
  world.SetArmPositions({0, 0.3, 0.4, -1.2});
  const Transform a = world.ee_T_cam_cm();
  world.SetArmPositions({0, -0.8, 1.4, 0.9});
  world.SetBasePose({1.0, 0.5, 2.0});
  const Transform b = world.ee_T_cam_cm();
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-9);
  EXPECT_LT(RotationAngleBetween(a.linear(), b.linear()), 1e-9);
  // As documented in robot.xml: 6 cm along -x_E, 10 cm behind the TCP.
  EXPECT_LT((a.translation() - Eigen::Vector3d(-6, 0, -10)).norm(), 1e-9);
  // Optical axis tilted 5 degrees from the approach axis (the MJCF quat has 8 digits).
  EXPECT_NEAR(std::acos(a.linear()(2, 2)) * 180 / M_PI, 5.0, 1e-4);
}

// The same while the world steps: after each Step() the camera (what is rendered,
// and world_T_cam) and the end effector are poses of one instant. The camera's
// pose is mj_camlight's, which mj_kinematics alone does not update: without it
// the camera lags a step behind the geoms (8 mm / 1.1 deg here, the arm slewing
// and the base turning).
TEST(WorldTest, CameraAndEndEffectorPosesAreOfTheSameInstantWhileMoving) {
  World world(World::DefaultSceneFile());
  world.SetBasePose({0.5, 0.15, 0.0});
  world.SetArmPositions({0, 0.25, 0, -1.75});
  const Transform mount = world.ee_T_cam_cm();
  world.SetBaseTrackSpeeds(0.4, 1.0);
  world.SetArmSetpoint(1, 1.0, 1.5);
  for (int i = 0; i < 200; ++i) {
    world.Step();
    const Transform now = world.ee_T_cam_cm();
    ASSERT_LT((now.translation() - mount.translation()).norm(), 1e-9) << "step " << i;
    ASSERT_LT(RotationAngleBetween(now.linear(), mount.linear()), 1e-9) << "step " << i;
  }
  // The raw state hands out current poses too (the renderer reads data()).
  const mjData* d = world.data();
  const int ee = mj_name2id(world.model(), mjOBJ_SITE, "ee");
  EXPECT_LT(
      (Eigen::Vector3d(d->site_xpos[3 * ee], d->site_xpos[3 * ee + 1], d->site_xpos[3 * ee + 2]) *
           100.0 -
       world.world_T_ee_cm().translation())
          .norm(),
      1e-12);
}

TEST(WorldTest, HomeSceneHasFourMarkedObjectsWithValidPayloadsAndDistractors) {
  World world(World::DefaultSceneFile());
  ASSERT_EQ(world.marks().size(), 4u);
  for (const MarkInfo& mark : world.marks()) {
    const PayloadDecodeResult decoded = DecodePayload(mark.payload_text);
    EXPECT_TRUE(decoded.ok) << mark.object_body << ": " << decoded.error;
    ASSERT_TRUE(decoded.payload.diameter_mm.has_value());
    EXPECT_EQ(*decoded.payload.diameter_mm, static_cast<int>(mark.diameter_mm));
  }
  const std::vector<std::string> bodies = world.FreeBodies();
  for (const char* name :
       {"cup", "bottle", "box", "book", "blue_ball", "blue_coaster", "blue_cushion"}) {
    EXPECT_NE(std::find(bodies.begin(), bodies.end(), name), bodies.end()) << name;
  }
}

TEST(WorldTest, ObjectsRestOnTheirSupports) {
  World world(World::DefaultSceneFile());
  std::map<std::string, Eigen::Vector3d> start;
  for (const std::string& b : world.FreeBodies()) start[b] = world.world_T_body_cm(b).translation();
  for (int i = 0; i < 1000; ++i) world.Step();  // 2 s
  for (const std::string& b : world.FreeBodies()) {
    const Eigen::Vector3d moved = world.world_T_body_cm(b).translation() - start[b];
    EXPECT_LT(moved.norm(), 1.0) << b << " moved " << moved.transpose() << " cm";
  }
}

TEST(WorldTest, BumpersReportTheBaseTouchingFurniture) {
  // The coffee table's leg at (1.04, 0.46), met by the right track's front
  // corner with the base at (0.666, 0.411), yaw 0.647: a contact the bumpers
  // must report, since the tracks keep turning against it and odometry moves
  // while the base stands still.
  World world(World::DefaultSceneFile());
  world.SetBasePose({0.0, 0.0, 0.0});
  world.Forward();
  EXPECT_EQ(world.BaseBumperContacts(), 0);  // on the floor only
  world.SetBasePose({0.666, 0.411, 0.647});
  world.Forward();
  EXPECT_EQ(world.BaseBumperContacts(), 1);  // front
  // Backed into it: the same corner position with the base turned round.
  const double yaw = 0.647 + M_PI;
  const double c0 = std::cos(0.647), s0 = std::sin(0.647), c1 = std::cos(yaw), s1 = std::sin(yaw);
  // Front-right corner (0.30, -0.25) in the base frame -> rear-left (-0.30, 0.25) after the turn.
  const double cx = 0.666 + 0.30 * c0 + 0.25 * s0, cy = 0.411 + 0.30 * s0 - 0.25 * c0;
  world.SetBasePose({cx - (-0.30 * c1 - 0.25 * s1), cy - (-0.30 * s1 + 0.25 * c1), yaw});
  world.Forward();
  EXPECT_EQ(world.BaseBumperContacts(), 2);  // rear
}

TEST(WorldTest, BadSceneFileGivesAClearError) {
  try {
    World world("/nonexistent/scene.xml");
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.xml"), std::string::npos);
  }
}

}  // namespace
}  // namespace vsgrasp::sim
