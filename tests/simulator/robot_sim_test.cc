// The drivers acting on the simulated world: the gripper holds an object while the
// arm moves (and drops nothing it does not hold), the arm follows module ramps, the
// base obeys (v, w) with small slip that odometry does not see.

#include "simulator/robot_sim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "common/math/rotation.h"
#include "tests/simulator/test_scene.h"

namespace vsgrasp::sim {
namespace {

// Arm pose with the approach axis pointing straight down (theta4 - theta6 = pi), the
// TCP in front of the base and 10 cm below its ground plane: the test scene has no
// floor, so the block's pedestal can stand there, clear of the base.
const std::array<double, 4> kArmDown = {0.0, 1.6, 0.0, 1.6 - M_PI};

// A 4 x 4 x 6 cm block (0.15 kg) between the open jaws at the TCP, on a pedestal.
std::string BlockScene(const Transform& world_T_ee_cm) {
  const Eigen::Vector3d p = world_T_ee_cm.translation() / 100.0;
  // Upright block, turned about z so its x axis follows the jaws' closing axis x_E.
  const Eigen::Vector3d x_e = world_T_ee_cm.linear().col(0);
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(std::atan2(x_e.y(), x_e.x()), Eigen::Vector3d::UnitZ()));
  std::ostringstream xml;
  xml << "<body name=\"block\" pos=\"" << p.x() << " " << p.y() << " " << p.z() << "\" quat=\""
      << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << "\"><freejoint/>"
      << "<geom name=\"block\" type=\"box\" size=\"0.02 0.02 0.03\" mass=\"0.15\" friction=\"1 "
         "0.01 0.001\" condim=\"4\"/></body>\n"
      << "<geom name=\"pedestal\" type=\"box\" pos=\"" << p.x() << " " << p.y() << " "
      << p.z() - 0.13 << "\" size=\"0.05 0.05 0.1\"/>\n";
  return xml.str();
}

class GripperHoldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Transform world_T_ee;
    {
      World probe(test::WriteTestScene(""));
      probe.SetArmPositions(kArmDown);
      world_T_ee = probe.world_T_ee_cm();
    }
    world_ = std::make_unique<World>(test::WriteTestScene(BlockScene(world_T_ee)));
    world_->SetArmPositions(kArmDown);
    world_->SetGripperWidth(0.06);
    sim_ = std::make_unique<RobotSim>(world_.get(), true);
    sim_->gripper().Move(0.06, 0);
    for (int i = 0; i < 100; ++i) sim_->Step();  // settle
  }
  void Run(double seconds) {
    const double end = sim_->now_s() + seconds;
    while (sim_->now_s() < end) sim_->Step();
  }
  std::unique_ptr<World> world_;
  std::unique_ptr<RobotSim> sim_;
};

TEST_F(GripperHoldTest, HoldsTheBlockWhileTheArmMoves) {
  ASSERT_FALSE(world_->IsHeld("block"));
  ASSERT_EQ(sim_->gripper().Grip(40.0, 0.05), GripperCommandStatus::kAccepted);
  Run(1.5);
  ASSERT_TRUE(sim_->gripper().object_detected());
  ASSERT_TRUE(world_->IsHeld("block"));
  EXPECT_TRUE(world_->TouchesOtherThanJaws("block"));  // still on the pedestal
  EXPECT_NEAR(world_->GripperWidth(), 0.04, 0.003);    // soft contact: ~1 mm per pad
  // The motor force is the force limit; with both jaws on the block each presses
  // with it (the coupling carries the reaction to the other jaw).
  EXPECT_NEAR(std::abs(world_->GripperMotorForce()), 40.0, 1.0);
  EXPECT_NEAR(world_->GripperContactForce(), 20.0, 2.0);  // per jaw

  const Transform ee_T_block0 =
      world_->world_T_ee_cm().inverse() * world_->world_T_body_cm("block");
  const double z0 = world_->world_T_body_cm("block").translation().z();
  // Lift and swing: shoulder back 0.6 rad, roll 1 rad, wrist 0.4 rad, with ramps.
  sim_->module(1).MoveRamp(0.6, 1.0, 2.0, sim_->now_s());
  sim_->module(2).MoveRamp(1.0, 1.0, 2.0, sim_->now_s());
  sim_->module(3).MoveRamp(kArmDown[3] + 0.4, 1.0, 2.0, sim_->now_s());
  double worst_cm = 0, worst_deg = 0;
  for (int i = 0; i < 1500; ++i) {
    sim_->Step();
    const Transform ee_T_block =
        world_->world_T_ee_cm().inverse() * world_->world_T_body_cm("block");
    worst_cm = std::max(worst_cm, (ee_T_block.translation() - ee_T_block0.translation()).norm());
    worst_deg = std::max(
        worst_deg, RotationAngleBetween(ee_T_block.linear(), ee_T_block0.linear()) * 180 / M_PI);
    ASSERT_TRUE(world_->IsHeld("block")) << "dropped at t = " << sim_->now_s();
  }
  for (int i = 1; i < 4; ++i) EXPECT_TRUE(sim_->module(i).state() & M5State::kRampEnd) << i;
  EXPECT_GT(world_->world_T_body_cm("block").translation().z() - z0, 10.0);  // lifted > 10 cm
  EXPECT_FALSE(world_->TouchesOtherThanJaws("block"));                       // off its pedestal
  // Ground truth's object frame: the centre of the block's bottom face.
  const Transform bottom = world_->world_T_object_bottom_cm("block");
  const Transform centre = world_->world_T_body_cm("block");
  EXPECT_LT(((centre.inverse() * bottom).translation() - Eigen::Vector3d(0, 0, -3)).norm(), 1e-9);
  EXPECT_LT(worst_cm, 0.5);
  EXPECT_LT(worst_deg, 3.0);
}

// Holding is friction, not glue: opening the jaws of a lifted block drops it.
TEST_F(GripperHoldTest, OpeningTheJawsDropsTheLiftedBlock) {
  sim_->gripper().Grip(40.0, 0.05);
  Run(1.5);
  ASSERT_TRUE(world_->IsHeld("block"));
  sim_->module(1).MoveRamp(1.2, 1.0, 2.0, sim_->now_s());
  Run(1.5);
  ASSERT_TRUE(world_->IsHeld("block"));
  const double z_held = world_->world_T_body_cm("block").translation().z();
  ASSERT_EQ(sim_->gripper().Move(0.068, 0.08), GripperCommandStatus::kAccepted);
  Run(0.5);
  EXPECT_FALSE(world_->IsHeld("block"));
  EXPECT_LT(world_->world_T_body_cm("block").translation().z(), z_held - 20.0);
  EXPECT_GT(world_->GripperWidth(), 0.06);
}

TEST(RobotSimTest, ArmJointsFollowTheModuleRamps) {
  World world(test::WriteTestScene(""));
  RobotSim sim(&world, true);
  sim.module(1).MoveRamp(1.0, 1.0, 2.0, sim.now_s());
  sim.module(3).MoveRamp(-1.0, 1.5, 3.0, sim.now_s());
  double worst = 0;
  for (int i = 0; i < 1500; ++i) {
    sim.Step();
    for (int j = 0; j < 4; ++j) {
      worst =
          std::max(worst, std::abs(world.ArmPosition(j) - sim.module(j).setpoint_position_rad()));
    }
  }
  EXPECT_NEAR(world.ArmPosition(1), 1.0, 0.002);
  EXPECT_NEAR(world.ArmPosition(3), -1.0, 0.002);
  EXPECT_LT(worst, 0.02);  // the servo tracks within 20 mrad during the motion
  for (int j = 0; j < 4; ++j) EXPECT_FALSE(sim.module(j).state() & M5State::kError) << j;
}

TEST(RobotSimTest, BaseObeysVelocityCommandsWithSmallSlip) {
  World world(test::WriteTestScene(""));
  RobotSim sim(&world, true);
  sim.base().CommandEnable(0);
  // Drive 0.4 m/s for 3 s, then turn at 0.8 rad/s for 2 s (commands at 100 Hz).
  int i = 0;
  while (sim.now_s() < 5.0) {
    if (i++ % 5 == 0) {
      if (sim.now_s() < 3.0)
        sim.base().CommandVelocity(0.4, 0.0, sim.now_s());
      else
        sim.base().CommandVelocity(0.0, 0.8, sim.now_s());
    }
    sim.Step();
  }
  const BasePose2d truth = world.BasePose();
  const double odom_dist = std::hypot(sim.base().odom_x_m(), sim.base().odom_y_m());
  const double true_dist = std::hypot(truth.x_m, truth.y_m);
  // Odometry sees the commanded motion; the truth is short by the slip (1 % forward,
  // 5 % in turns by default) and the tracks' dynamics.
  // 3 s at 0.4 m/s, less 0.1 m for the 0.5 s acceleration ramp, plus 0.1 m while
  // decelerating into the turn.
  EXPECT_NEAR(odom_dist, 1.2, 0.02);
  EXPECT_LT(true_dist, odom_dist);
  EXPECT_GT(true_dist, 0.95 * odom_dist);
  EXPECT_LT(std::abs(truth.yaw_rad), std::abs(sim.base().odom_yaw_rad()));
  EXPECT_GT(std::abs(truth.yaw_rad), 0.9 * std::abs(sim.base().odom_yaw_rad()));
  EXPECT_NEAR(truth.y_m, 0.0, 0.01);  // no sideways sliding while driving straight
  // Without commands the base stops by itself (watchdog) and stays.
  while (sim.now_s() < 7.0) sim.Step();
  EXPECT_NEAR(world.BaseForwardSpeed(), 0.0, 1e-3);
  EXPECT_NEAR(world.BaseYawRate(), 0.0, 1e-3);
}

TEST(RobotSimTest, SameInputsGiveTheSameTrajectoryBitForBit) {
  auto run = [] {
    World world(World::DefaultSceneFile());
    RobotSim sim(&world, true);
    sim.base().CommandEnable(0);
    sim.module(1).MoveRamp(0.8, 0, 0, 0);
    int i = 0;
    while (sim.now_s() < 1.0) {
      if (i++ % 5 == 0) sim.base().CommandVelocity(0.3, 0.2, sim.now_s());
      sim.Step();
    }
    std::vector<double> state(world.data()->qpos, world.data()->qpos + world.model()->nq);
    return state;
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace vsgrasp::sim
