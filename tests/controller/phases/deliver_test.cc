// DeliverPhase (controller/phases/deliver.h) on its own: the route it plans
// back along the breadcrumbs, its stages, and what fails it.

#include "controller/phases/deliver.h"

#include <gtest/gtest.h>

#include "tests/controller/phases/phase_fixture.h"

namespace vsgrasp {
namespace {

using Stage = DeliverPhase::Stage;

class DeliverPhaseTest : public PhaseTest {
 protected:
  // The task began at the origin; the base drove 100 cm out along x, then
  // 60 cm along y, and holds the object there.
  void DriveOut() {
    ctx_->task.deliver_x_cm = -50.0;
    ctx_->task.deliver_y_cm = 0.0;
    ctx_->task.deliver_yaw_rad = M_PI;
    ctx_->path.Reset(Eigen::Vector2d::Zero());
    for (int x = 0; x <= 100; ++x) ctx_->path.Add(Eigen::Vector2d(x, 0.0));
    for (int y = 0; y <= 60; ++y) ctx_->path.Add(Eigen::Vector2d(100.0, y));
    ctx_->odometry.base_pose = PlanarPose{100.0, 60.0, M_PI / 2};
    in_->gripper.object_detected = true;
    in_->gripper.width_cm = 2.0;
  }
};

TEST_F(DeliverPhaseTest, TheRouteRetracesThePathAndEndsAtTheDeliveryPoint) {
  DriveOut();
  phases_->deliver.Enter(*ctx_);
  EXPECT_EQ(ctx_->clock.phase, Phase::kDeliver);
  EXPECT_EQ(phases_->deliver.stage(), Stage::kDrive);
  const int n = phases_->deliver.route_size();
  ASSERT_GE(n, 2);
  // By the corner, not across the diagonal; the delivery point last.
  bool by_corner = false;
  for (int i = 0; i + 1 < n; ++i)
    by_corner |= (phases_->deliver.waypoint_cm(i) - Eigen::Vector2d(100.0, 0.0)).norm() <
                 config_.retrace_tolerance_cm + 1.0;
  EXPECT_TRUE(by_corner);
  EXPECT_NEAR((phases_->deliver.waypoint_cm(n - 1) - Eigen::Vector2d(-50.0, 0.0)).norm(), 0.0,
              1e-9);
  // The first leg is a coarse waypoint, reversed to (it lies behind the base).
  EXPECT_TRUE(ctx_->base_goal.coarse());
  EXPECT_NEAR(ctx_->base_goal.path_heading_rad(), M_PI / 2, 1e-6);

  config_.deliver_retrace = false;
  Rebuild();
  DriveOut();
  phases_->deliver.Enter(*ctx_);
  ASSERT_EQ(phases_->deliver.route_size(), 1);
  EXPECT_FALSE(ctx_->base_goal.coarse());
  EXPECT_NEAR(ctx_->base_goal.final_heading_rad(), M_PI, 1e-9);
}

TEST_F(DeliverPhaseTest, AtTheDeliveryPointItLowersReleasesAndIsDone) {
  DriveOut();
  ctx_->path.Reset(Eigen::Vector2d(100.0, 60.0));  // nothing to retrace
  ctx_->task.deliver_x_cm = 100.0;
  ctx_->task.deliver_y_cm = 60.0;
  ctx_->task.deliver_yaw_rad = M_PI / 2;
  ctx_->grasp.arm_at_grasp_rad = Eigen::Vector3d(0.5, 0.1, -0.2);
  ctx_->grasp.desired.open_width_cm = 9.0;
  ctx_->arm_target_rad = Eigen::Vector3d(0.7, 0.1, -0.2);  // lifted
  phases_->deliver.Enter(*ctx_);
  SetArm(ctx_->arm_target_rad);
  StepAt(0.1);  // already there: lower to the grasp's joints
  EXPECT_EQ(phases_->deliver.stage(), Stage::kLower);
  EXPECT_EQ(ctx_->arm_target_rad, ctx_->grasp.arm_at_grasp_rad);
  StepAt(0.2);
  EXPECT_EQ(phases_->deliver.stage(), Stage::kLower);
  SetArm(ctx_->grasp.arm_at_grasp_rad);
  StepAt(0.3);
  EXPECT_EQ(phases_->deliver.stage(), Stage::kRelease);
  in_->gripper.object_detected = false;  // released: no longer a loss
  StepAt(0.4);
  EXPECT_EQ(ctx_->commands.gripper.mode, GripperMode::kMove);
  EXPECT_EQ(ctx_->commands.gripper.width_cm, 9.0);
  EXPECT_EQ(ctx_->clock.phase, Phase::kDeliver);
  in_->gripper.width_cm = 9.0;
  StepAt(0.5);
  EXPECT_EQ(ctx_->clock.phase, Phase::kDone);
  EXPECT_FALSE(ctx_->task.active);
}

TEST_F(DeliverPhaseTest, LosingTheObjectOnTheWayFails) {
  DriveOut();
  phases_->deliver.Enter(*ctx_);
  StepAt(0.1);
  EXPECT_EQ(ctx_->clock.phase, Phase::kDeliver);
  in_->gripper.object_detected = false;
  StepAt(0.2);
  EXPECT_EQ(ctx_->clock.phase, Phase::kFailed);
  EXPECT_STREQ(ctx_->reason, "object lost from the gripper during DELIVER");
}

}  // namespace
}  // namespace vsgrasp
