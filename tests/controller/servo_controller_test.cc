// Closed-loop tests of the phase machine on the kinematic plant of plant.h:
// every phase transition, the failure paths, and the fault tests of issue 5.

#include "controller/servo_controller.h"

#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "tests/controller/plant.h"

namespace vsgrasp {
namespace {

using test::FetchTask;
using test::Loop;
using test::MakeObject;

ServoConfig TestConfig() {
  ServoConfig c;
  return c;
}

std::string Reason(const Loop& loop) { return loop.out.status.failure_reason; }

// Records the sequence of phases a run goes through.
struct PhaseTrace {
  std::string text;
  Phase last = Phase::kIdle;
  void Add(Phase p) {
    if (p != last || text.empty()) text += std::string(text.empty() ? "" : ">") + PhaseName(p);
    last = p;
  }
};

bool RunTraced(Loop* loop, Phase goal, double max_s, PhaseTrace* trace) {
  const int n = static_cast<int>(max_s / loop->dt);
  for (int i = 0; i < n; ++i) {
    loop->Cycle();
    trace->Add(loop->controller.phase());
    if (loop->controller.phase() == goal) return true;
    if (loop->controller.phase() == Phase::kFailed) return goal == Phase::kFailed;
  }
  return false;
}

// Standard scene: the object to fetch 1.5 m ahead, 20 cm to the left, on a
// 10 cm stool; the robot at the origin facing +x.
void StandardScene(Loop* loop, double y_cm = 20.0) {
  loop->plant.objects.push_back(MakeObject("Bx", '1', 150.0, y_cm, 10.0));
  loop->plant.Start();
}

TEST(ServoControllerTest, IdleWithoutTaskCommandsZero) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  for (int i = 0; i < 50; ++i) loop.Cycle();
  EXPECT_EQ(loop.controller.phase(), Phase::kIdle);
  EXPECT_EQ(loop.out.base.v_cm_s, 0.0);
  EXPECT_EQ(loop.out.base.w_rad_s, 0.0);
  for (const auto& a : loop.out.arm) {
    EXPECT_EQ(a.mode, ArmMode::kVelocity);
    EXPECT_EQ(a.velocity_rad_s, 0.0);
  }
  EXPECT_EQ(loop.out.status.phase, static_cast<int>(Phase::kIdle));
}

TEST(ServoControllerTest, FullTaskSearchToDone) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  StandardScene(&loop);
  loop.plant.yaw = 0.6;  // start facing away: SEARCH must turn to find it
  loop.Send(FetchTask("Bx", '1', -50.0, 0.0, M_PI));
  PhaseTrace trace;
  const bool done = RunTraced(&loop, Phase::kDone, 300.0, &trace);
  EXPECT_TRUE(done) << trace.text << " reason: " << Reason(loop);
  EXPECT_EQ(trace.text,
            "SEARCH>APPROACH>LOOK>MOVE>GRASP>LIFT>DELIVER>DONE")
      << Reason(loop);
  EXPECT_GT(loop.plant.max_lift_cm, config.lift_cm - 0.5);
  EXPECT_LT(std::hypot(loop.plant.x_cm + 50.0, loop.plant.y_cm), 1.0);
  EXPECT_LT(std::abs(WrapAngle(loop.plant.yaw - M_PI)), 0.02);
  // The verification snapshot measured the camera at c*.
  EXPECT_GE(loop.out.status.cam_error_cm, 0.0);
  EXPECT_LT(loop.out.status.cam_error_cm, 1.0);
  EXPECT_LT(loop.out.status.cam_error_rad, 2.0 * M_PI / 180.0);
  EXPECT_EQ(loop.out.status.sanitized, 0);
}

}  // namespace
}  // namespace vsgrasp
