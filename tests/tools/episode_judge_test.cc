// The episode verdict: success only when ground truth shows the object lifted
// >= 5 cm, held 2 s and released at the delivery pose; every other ending gets
// its reason.

#include "tools/episode/episode_judge.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace vsgrasp {
namespace {

vsgrasp_lcm::pose_t Pose(double x, double y, double z, double yaw = 0) {
  vsgrasp_lcm::pose_t p{};
  p.position_m[0] = x;
  p.position_m[1] = y;
  p.position_m[2] = z;
  p.orientation_wxyz[0] = std::cos(yaw / 2);
  p.orientation_wxyz[3] = std::sin(yaw / 2);
  return p;
}

// A scripted episode: the base starts at (1, 2), yaw 0.3 in the world.
class Script {
 public:
  explicit Script(EpisodeJudge* judge) : judge_(judge) {}

  // Advances to `until_s` at 50 Hz with the given state.
  void Run(double until_s, int phase, bool held, double lift_m, double base_fwd_m = 0) {
    for (; t_s_ < until_s; t_s_ += 0.02) {
      vsgrasp_lcm::servo_status_t s{};
      s.utime = Utime();
      s.task_id = 1;
      s.phase = static_cast<int8_t>(phase);
      s.failure_reason = failure_reason;
      s.has_goal = true;
      s.mark_T_cam_goal = Pose(0, 0, -0.30);
      judge_->OnServoStatus(s);
      vsgrasp_lcm::ground_truth_t gt{};
      gt.utime = Utime();
      // Base: start pose, moved base_fwd_m along its heading.
      gt.world_T_base =
          Pose(1 + base_fwd_m * std::cos(0.3), 2 + base_fwd_m * std::sin(0.3), 0, 0.3);
      // The camera is 31 cm in front of the mark (goal: 30 cm): 1 cm error.
      gt.world_T_camera = Pose(5, 0, -0.31);
      vsgrasp_lcm::object_state_t o{};
      o.id = "Cu1";
      o.world_T_mark = Pose(5, 0, 0);
      o.held = held;
      o.lift_m = lift_m;
      gt.objects.push_back(o);
      gt.num_objects = 1;
      judge_->OnGroundTruth(gt);
    }
  }
  int64_t Utime() const { return static_cast<int64_t>(std::llround(t_s_ * 1e6)) + 1000000; }
  std::string failure_reason;

 private:
  EpisodeJudge* judge_;
  double t_s_ = 0;
};

TEST(EpisodeJudgeTest, FullFetchAndDeliverSucceeds) {
  EpisodeJudge judge("Cu1", 0, 0, 0);
  Script s(&judge);
  judge.TaskSent(s.Utime());
  s.Run(1, 1, false, 0, 0.0);     // SEARCH at the start pose (the odometry origin)
  s.Run(5, 2, false, 0, 1.0);     // APPROACH, driving away from the start
  s.Run(8, 5, false, 0, 1.0);     // GRASP starts: the camera error is judged here
  s.Run(9, 5, true, 0.0, 1.0);    // closed on it
  s.Run(12, 6, true, 0.08, 1.0);  // LIFT: 8 cm, for 3 s
  s.Run(20, 7, true, 0.08, 0.0);  // DELIVER: back to the start pose
  s.Run(21, 7, false, 0.0, 0.0);  // released there
  s.Run(22, 8, false, 0.0, 0.0);  // DONE
  EXPECT_TRUE(judge.Finished());
  const EpisodeResult r = judge.Result();
  EXPECT_TRUE(r.success) << r.reason.value_or("");
  EXPECT_TRUE(r.grasped);
  EXPECT_TRUE(r.delivered);
  EXPECT_EQ(r.phase_reached, "DONE");
  EXPECT_NEAR(r.time_s, 21.5, 0.1);
  ASSERT_TRUE(r.final_cam_error_cm.has_value());
  EXPECT_NEAR(*r.final_cam_error_cm, 1.0, 1e-6);
  EXPECT_NEAR(*r.final_cam_error_deg, 0.0, 1e-6);
  EXPECT_FALSE(r.reason.has_value());

  const auto j = nlohmann::json::parse(EpisodeResultJson(r));
  for (const char* key : {"success", "phase_reached", "time_s", "grasped", "delivered",
                          "final_cam_error", "reason"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  // One extra key beside the verdict's seven: when the object was first held
  // (closed on it at t = 8 s after the task).
  EXPECT_EQ(j.size(), 8u);
  ASSERT_TRUE(r.time_to_grasp_s.has_value());
  EXPECT_NEAR(*r.time_to_grasp_s, 8.0, 0.03);
  EXPECT_DOUBLE_EQ(j["time_to_grasp_s"].get<double>(), *r.time_to_grasp_s);
  EXPECT_TRUE(j["reason"].is_null());
  EXPECT_DOUBLE_EQ(j["final_cam_error"]["cm"].get<double>(), *r.final_cam_error_cm);
}

TEST(EpisodeJudgeTest, TheControllersDoneIsNotEnoughWithoutGroundTruth) {
  EpisodeJudge judge("Cu1", 0, 0, 0);
  Script s(&judge);
  judge.TaskSent(s.Utime());
  s.Run(1.5, 5, true, 0.08);  // held and lifted, but only for 1.5 s
  s.Run(4, 7, false, 0.0);    // dropped at the delivery pose
  s.Run(5, 8, false, 0.0);    // the controller says DONE
  const EpisodeResult r = judge.Result();
  EXPECT_TRUE(judge.Finished());
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.grasped);
  EXPECT_FALSE(r.delivered);
  EXPECT_EQ(r.reason.value_or(""), "the object was not held lifted >= 5 cm for 2 s");
}

TEST(EpisodeJudgeTest, ReleaseAwayFromTheDeliveryPoseFails) {
  EpisodeJudge judge("Cu1", 0, 0, 0);
  Script s(&judge);
  judge.TaskSent(s.Utime());
  s.Run(0.5, 1, false, 0.0, 0.0);
  s.Run(4, 6, true, 0.1, 1.0);
  s.Run(5, 7, false, 0.0, 1.0);  // released 1 m from the delivery pose
  s.Run(6, 8, false, 0.0, 1.0);
  const EpisodeResult r = judge.Result();
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.delivered);
  // The base stood 1 m along its heading from the delivery pose, heading unchanged.
  EXPECT_EQ(
      r.reason.value_or(""),
      "the object was released away from the delivery pose (base 1.00 m and 0.0 deg from it)");
}

TEST(EpisodeJudgeTest, ControllerFailureCarriesItsReason) {
  EpisodeJudge judge("Cu1", 0, 0, 0);
  Script s(&judge);
  judge.TaskSent(s.Utime());
  s.Run(2, 2, false, 0);
  s.failure_reason = "arm module 3 error 1";
  s.Run(3, 9, false, 0);
  const EpisodeResult r = judge.Result();
  EXPECT_TRUE(judge.Finished());
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.phase_reached, "APPROACH");  // FAILED is not a phase reached
  EXPECT_EQ(r.reason.value_or(""), "controller FAILED: arm module 3 error 1");
  EXPECT_FALSE(r.final_cam_error_cm.has_value());
  const auto j = nlohmann::json::parse(EpisodeResultJson(r));
  EXPECT_TRUE(j["final_cam_error"]["cm"].is_null());  // not measured, not faked
  EXPECT_TRUE(j["time_to_grasp_s"].is_null());        // never held
}

TEST(EpisodeJudgeTest, TimeoutAndUnknownObject) {
  EpisodeCriteria criteria;
  criteria.timeout_s = 3;
  EpisodeJudge judge("Cu1", 0, 0, 0, criteria);
  Script s(&judge);
  judge.TaskSent(s.Utime());
  s.Run(4, 1, false, 0);
  EXPECT_TRUE(judge.Finished());
  EXPECT_EQ(judge.Result().reason.value_or(""), "timeout after 3 s in phase SEARCH");

  // Asked for an object the scene does not have (Bo2, where the scripted scene
  // has only Cu1): the verdict comes at the first ground truth after the task,
  // naming what the scene has, not at the timeout.
  EpisodeJudge other("Bo2", 0, 0, 0, criteria);
  Script s2(&other);
  s2.Run(0.5, 0, false, 0);  // before the task: nothing to judge
  EXPECT_FALSE(other.Finished());
  other.TaskSent(s2.Utime());
  s2.Run(0.6, 1, false, 0);
  ASSERT_TRUE(other.Finished());
  EXPECT_EQ(other.Result().reason.value_or(""), "object Bo2 is not in the scene (it has Cu1)");
  EXPECT_LT(other.Result().time_s, 0.1);
}

}  // namespace
}  // namespace vsgrasp
