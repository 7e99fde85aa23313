// How a task ended, from SERVO_STATUS: the first DONE or FAILED ends it and
// stands; the furthest phase before it; the reason as the episode judge and
// vsgrasp-task both print it.

#include "common/task/task_progress.h"

#include <gtest/gtest.h>

namespace vsgrasp {
namespace {

using vsgrasp_lcm::servo_status_t;

servo_status_t Status(int phase, const std::string& reason = "") {
  servo_status_t s{};
  s.task_id = 3;
  s.phase = static_cast<int8_t>(phase);
  s.failure_reason = reason;
  return s;
}

TEST(TaskProgress, DoneIsSuccessAndTheEndingStands) {
  TaskProgress p;
  EXPECT_FALSE(p.seen());
  EXPECT_FALSE(p.OnServoStatus(Status(servo_status_t::PHASE_SEARCH)));
  EXPECT_FALSE(p.OnServoStatus(Status(servo_status_t::PHASE_GRASP)));
  EXPECT_FALSE(p.ended());
  EXPECT_TRUE(p.OnServoStatus(Status(servo_status_t::PHASE_DONE)));
  EXPECT_TRUE(p.ended());
  EXPECT_TRUE(p.succeeded());
  EXPECT_EQ(p.Reason(), "");
  // A later FAILED (or IDLE) does not change the ending.
  EXPECT_FALSE(p.OnServoStatus(Status(servo_status_t::PHASE_FAILED, "late")));
  EXPECT_TRUE(p.succeeded());
  EXPECT_EQ(p.last_phase(), servo_status_t::PHASE_DONE);
  EXPECT_EQ(p.highest_phase(), servo_status_t::PHASE_DONE);
}

TEST(TaskProgress, FailedCarriesTheControllersReason) {
  TaskProgress p;
  p.OnServoStatus(Status(servo_status_t::PHASE_APPROACH));
  EXPECT_TRUE(p.OnServoStatus(Status(servo_status_t::PHASE_FAILED, "mark lost")));
  EXPECT_FALSE(p.succeeded());
  EXPECT_EQ(p.failure_reason(), "mark lost");
  EXPECT_EQ(p.Reason(), "controller FAILED: mark lost");
  EXPECT_EQ(p.highest_phase(), servo_status_t::PHASE_APPROACH);  // FAILED is not "further"
  EXPECT_STREQ(ServoPhaseName(p.last_phase()), "FAILED");
  TaskProgress q;
  q.OnServoStatus(Status(servo_status_t::PHASE_FAILED));
  EXPECT_EQ(q.Reason(), "controller FAILED without a reason");
}

TEST(TaskProgress, UnknownPhasesAreIgnored) {
  TaskProgress p;
  EXPECT_FALSE(p.OnServoStatus(Status(42)));
  EXPECT_FALSE(p.OnServoStatus(Status(-1)));
  EXPECT_FALSE(p.seen());
  EXPECT_STREQ(ServoPhaseName(42), "UNKNOWN");
  EXPECT_STREQ(ServoPhaseName(servo_status_t::PHASE_LOOK), "LOOK");
  EXPECT_TRUE(IsEndPhase(servo_status_t::PHASE_DONE));
  EXPECT_FALSE(IsEndPhase(servo_status_t::PHASE_IDLE));
}

}  // namespace
}  // namespace vsgrasp
