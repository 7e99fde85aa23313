// Closed-loop tests of the phase machine on the kinematic plant of plant.h:
// every phase transition, the failure paths, and the fault tests (e-stop, stale
// inputs, module errors, bumpers).

#include "controller/servo_controller.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>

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

bool Contains(const std::string& text, const char* part) {
  return text.find(part) != std::string::npos;
}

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
  loop.plant.yaw = 0.6;  // start facing away: SEARCH must turn to find it
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1', -50.0, 0.0, M_PI));
  PhaseTrace trace;
  const bool done = RunTraced(&loop, Phase::kDone, 300.0, &trace);
  EXPECT_TRUE(done) << trace.text << " reason: " << Reason(loop);
  EXPECT_EQ(trace.text, "SEARCH>APPROACH>LOOK>MOVE>GRASP>LIFT>DELIVER>DONE") << Reason(loop);
  // The grasp centre rises lift_cm; the mark, a few cm from it, a little less
  // (PlanLift leaves the wrist's attitude free).
  EXPECT_GT(loop.plant.max_lift_cm, config.lift_cm - 1.0);
  EXPECT_LT(std::hypot(loop.plant.x_cm + 50.0, loop.plant.y_cm), 1.0);
  EXPECT_LT(std::abs(WrapAngle(loop.plant.yaw - M_PI)), 0.02);
  // No slip: the survey turn measured a yaw scale of 1.
  EXPECT_NEAR(loop.controller.odometry_yaw_scale(), 1.0, 2e-4);
  // The verification snapshot measured the camera at c*.
  EXPECT_GE(loop.out.status.cam_error_cm, 0.0);
  EXPECT_LT(loop.out.status.cam_error_cm, 1.0);
  EXPECT_LT(loop.out.status.cam_error_rad, 2.0 * M_PI / 180.0);
  EXPECT_EQ(loop.out.status.sanitized, 0);
}

// After the grasp the base stands at the table; turning in place there to
// face the delivery pose sweeps its front corner into the table. DELIVER
// reverses along the path it came by and turns only where it started.
// Delivering where the task began (the campaigns' case) the route is the way
// back alone, and must be reversed too (a way back of one straight leg would
// otherwise start with a turn in place at the table).
TEST(ServoControllerTest, DeliverRetracesThePathInsteadOfTurningAtTheTable) {
  for (const bool retrace : {true, false})
    for (const bool at_start : {false, true}) {
      SCOPED_TRACE(std::string(retrace ? "retrace" : "straight line") +
                   (at_start ? ", delivered at the start" : ", delivered behind it"));
      ServoConfig config = TestConfig();
      config.deliver_retrace = retrace;
      // Where the task began, on its heading; or behind it, turned round.
      const double deliver_x_cm = at_start ? 0.0 : -50.0;
      const double deliver_yaw = at_start ? 0.0 : M_PI;
      if (at_start) config.retrace_tolerance_cm = 100.0;  // the way back: one leg
      Loop loop(config);
      loop.plant.table_zone_x_cm = 40.0;
      loop.plant.table_zone_max_yaw = 2.0;  // MOVE turns up to ~70 deg here: allowed
      StandardScene(&loop);
      loop.Send(FetchTask("Bx", '1', deliver_x_cm, 0.0, deliver_yaw));
      PhaseTrace trace;
      ASSERT_TRUE(RunTraced(&loop, Phase::kDeliver, 200.0, &trace)) << trace.text << Reason(loop);
      ASSERT_GT(loop.plant.x_cm, loop.plant.table_zone_x_cm);  // it grasped from inside the zone
      const bool done = RunTraced(&loop, Phase::kDone, 200.0, &trace);
      if (retrace) {
        EXPECT_TRUE(done) << trace.text << " " << Reason(loop);
        EXPECT_LT(std::hypot(loop.plant.x_cm - deliver_x_cm, loop.plant.y_cm), 1.0);
        EXPECT_LT(std::abs(WrapAngle(loop.plant.yaw - deliver_yaw)), 0.02);
      } else {
        EXPECT_EQ(loop.controller.phase(), Phase::kFailed);
        EXPECT_TRUE(Contains(Reason(loop), "bumper contact in DELIVER")) << Reason(loop);
      }
    }
}

// Tracks that lose 7 % of every turn: the survey turn measures it, and the
// delivery (two half turns and a drive) lands on the pose; without it the
// same task ends well beside the pose (the driver's odometry believes it is
// there).
TEST(ServoControllerTest, SurveyTurnTakesTheTrackSlipOutOfTheDelivery) {
  for (const bool survey : {true, false}) {
    SCOPED_TRACE(survey ? "survey" : "no survey");
    ServoConfig config = TestConfig();
    config.survey_turn = survey;
    Loop loop(config);
    loop.plant.yaw_slip = 0.07;
    loop.plant.yaw = 0.6;
    StandardScene(&loop);
    loop.Send(FetchTask("Bx", '1', -50.0, 0.0, M_PI));
    PhaseTrace trace;
    const bool done = RunTraced(&loop, Phase::kDone, 300.0, &trace);
    const double miss_cm = std::hypot(loop.plant.x_cm + 50.0, loop.plant.y_cm);
    if (survey) {
      ASSERT_TRUE(done) << trace.text << " reason: " << Reason(loop);
      EXPECT_NEAR(loop.controller.odometry_yaw_scale(), 0.93, 0.002);
      EXPECT_NEAR(loop.out.status.odom_yaw_scale, 0.93, 0.002);
      EXPECT_LT(miss_cm, 2.0);
      EXPECT_LT(std::abs(WrapAngle(loop.plant.yaw - M_PI)), 0.02);
    } else {
      EXPECT_EQ(loop.controller.odometry_yaw_scale(), 1.0);
      if (done) {
        EXPECT_GT(miss_cm, 5.0);
      }
    }
  }
}

// A base that reports every 100 ms (an ARCOS SIP, stamped when measured), as
// the real base driver publishes it, with most frames captured after the
// newest report: the survey still measures the slip, nothing is held for a
// stale status, and the delivery is as good as with a report every cycle.
TEST(ServoControllerTest, ABaseReportingAt10HzStillMeasuresTheSlip) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  loop.plant.base_report_period_s = 0.1;
  loop.plant.latency_s = 0.025;  // most frames are captured after the newest report
  loop.plant.yaw_slip = 0.07;
  loop.plant.yaw = 0.6;
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1', -50.0, 0.0, M_PI));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kDone, 300.0, &trace))
      << trace.text << " reason: " << Reason(loop);
  EXPECT_NEAR(loop.controller.odometry_yaw_scale(), 0.93, 0.005);
  EXPECT_LT(std::hypot(loop.plant.x_cm + 50.0, loop.plant.y_cm), 2.0);
  EXPECT_LT(std::abs(WrapAngle(loop.plant.yaw - M_PI)), 0.03);
}

// The survey turn stalls for 3 s (the arm brushing furniture, the tracks
// spinning) while no ring is in view, and measures a yaw scale ~0.1 low.
// Only another object's mark is in the room, so SEARCH goes on turning in
// place: that turn measures the scale the tracks' slip gives (0.94) and,
// being larger, it replaces the survey's. (Kept, the low scale would make
// every later turn in place drift ~35 deg a revolution, SEARCH's memory of
// the rings with it.)
TEST(ServoControllerTest, ALaterTurnInPlaceCorrectsASurveyThatStalled) {
  for (const bool resurvey : {true, false}) {
    SCOPED_TRACE(resurvey ? "resurvey" : "survey only");
    ServoConfig config = TestConfig();
    config.resurvey_turns = resurvey;
    Loop loop(config);
    loop.plant.yaw_slip = 0.06;
    loop.plant.decode_min_area_px = 0.0;
    loop.plant.objects.push_back(MakeObject("Cu", '2', 150.0, 20.0, 10.0));
    loop.plant.Start();
    loop.Send(FetchTask("Bx", '1'));
    double turning_s = 0.0;
    for (int i = 0; i < 6000 && loop.controller.odometry_yaw_scale() == 1.0; ++i) {
      loop.Cycle();
      if (std::abs(loop.out.base.w_rad_s) > 0.1) turning_s += loop.dt;
      loop.plant.yaw_slip = turning_s > 4.0 && turning_s < 7.0 ? 0.6 : 0.06;
    }
    const double k_survey = loop.controller.odometry_yaw_scale();
    EXPECT_LT(k_survey, 0.9);
    EXPECT_GT(k_survey, 0.7);
    PhaseTrace trace;
    double k_max = 0.0;
    for (int i = 0; i < 20000 && loop.controller.phase() != Phase::kFailed; ++i) {
      loop.Cycle();
      trace.Add(loop.controller.phase());
      k_max = std::max(k_max, loop.controller.odometry_yaw_scale());
    }
    EXPECT_EQ(trace.text, "SEARCH>FAILED") << Reason(loop);
    EXPECT_TRUE(Contains(Reason(loop), "not found")) << Reason(loop);
    if (resurvey) {
      EXPECT_NEAR(k_max, 0.94, 0.005);
    } else {
      EXPECT_EQ(k_max, k_survey);
    }
  }
}

// Two undecoded rings in view: a big one seen 60 degrees off its normal (the
// book on the shelf, seen from beside the coffee table) and a smaller one seen
// face-on. The face-on one is approached; with both oblique rules off, the big
// one; with only the choice rule off, the big one is chosen, then left for the
// face-on one. (The survey turn ends when the big ring comes round to the
// image centre a second time; the face-on ring is then in view too.)
TEST(ServoControllerTest, AnObliqueRingIsApproachedOnlyWhenNothingElseIsInView) {
  for (const int mode : {0, 1, 2}) {
    const bool rule = mode != 1;
    SCOPED_TRACE(mode == 0 ? "oblique rules" : mode == 1 ? "largest ring" : "leave when oblique");
    ServoConfig config = TestConfig();
    if (mode != 0) config.oblique_candidate_rad = M_PI / 2;
    if (mode == 1) config.oblique_abandon_rad = M_PI / 2;
    Loop loop(config);
    loop.plant.objects.push_back(MakeObject("Bx", '1', 150.0, -10.5, 10.0));
    test::PlantObject big = MakeObject("Cu", '2', 130.0, 13.7, 10.0, 6, 6, 10, 90.0);
    const Eigen::Vector3d at = big.world_T_mark.translation();
    big.world_T_mark.linear() = RotZ(-54.0 * M_PI / 180.0) * big.world_T_mark.linear();
    big.world_T_mark.translation() = at;
    loop.plant.objects.push_back(big);
    loop.plant.Start();
    loop.Send(FetchTask("Bx", '1'));
    PhaseTrace trace;
    ASSERT_TRUE(RunTraced(&loop, Phase::kApproach, 80.0, &trace)) << Reason(loop);
    for (int i = 0; i < 300; ++i) {
      loop.Cycle();
      trace.Add(loop.controller.phase());
    }
    // Leaving the oblique ring switches to the face-on one in the same frame.
    // (With both rules off the plant decodes the big ring within the 3 s,
    // which sends it back to SEARCH: not checked.)
    if (mode != 1) {
      EXPECT_EQ(trace.text, "SEARCH>APPROACH");
    }
    // The ring being approached is the one the law keeps at the image centre.
    const DetectionsInput& d = loop.in.detections;
    int centred = -1;
    for (int i = 0; i < d.num_marks; ++i)
      if (centred < 0 || std::abs(d.marks[i].center_px.x() - config.camera.cx) <
                             std::abs(d.marks[centred].center_px.x() - config.camera.cx))
        centred = i;
    ASSERT_GE(centred, 0);
    EXPECT_LT(std::abs(d.marks[centred].center_px.x() - config.camera.cx), 160.0);
    if (rule) {
      EXPECT_GT(d.marks[centred].axis_ratio, 0.9);  // Bx, face-on
    } else {
      EXPECT_LT(d.marks[centred].axis_ratio, 0.6);  // Cu, 60 deg off
    }
  }
}

// The survey turn sweeps a corner of the base into furniture: it backs off,
// turns the other way, measures the slip all the same and goes on.
TEST(ServoControllerTest, ABumperContactWhileTurningInPlaceIsBackedOffFrom) {
  for (const bool rear : {false, true}) {
    SCOPED_TRACE(rear ? "rear corner" : "front corner");
    ServoConfig config = TestConfig();
    Loop loop(config);
    loop.plant.yaw_slip = 0.05;
    loop.plant.blocked_yaw_lo = 0.8;  // turning left from 0 meets it at 0.8 rad
    loop.plant.blocked_yaw_hi = 1.4;
    loop.plant.blocked_by_rear = rear;
    StandardScene(&loop);
    loop.Send(FetchTask("Bx", '1'));
    PhaseTrace trace;
    bool bumped = false;
    double x_after = 0.0;
    for (int i = 0; i < static_cast<int>(120.0 / loop.dt); ++i) {
      loop.Cycle();
      trace.Add(loop.controller.phase());
      if (!bumped && (loop.plant.bumper_front || loop.plant.bumper_rear)) bumped = true;
      // Where the base went to get clear: back from a front contact, forward
      // from a rear one (along the blocked heading, ~0.8 rad).
      if (bumped && x_after == 0.0 && std::hypot(loop.plant.x_cm, loop.plant.y_cm) > 10.0)
        x_after = loop.plant.x_cm;
      if (loop.controller.phase() == Phase::kFailed || loop.controller.phase() == Phase::kLook)
        break;
    }
    EXPECT_TRUE(bumped);
    EXPECT_EQ(loop.controller.phase(), Phase::kLook) << Reason(loop) << " " << trace.text;
    EXPECT_NEAR(loop.controller.odometry_yaw_scale(), 0.95, 0.002);
    if (rear) {
      EXPECT_GT(x_after, 0.0);
    } else {
      EXPECT_LT(x_after, 0.0);
    }
  }
}

// The survey turn drags the gripper along a wall the base clears (no bumper
// sees it): the base turns at 40 % of the tracks' rate for a while. The held
// arm, pushed off its position, tells the controller: it backs off, turns
// the other way, surveys again (re-basing the yaw from the first survey's
// start) and delivers on the pose. Unnoticed (the check
// off), the survey measures the yaw scale across the stall and the heading
// ends far off the delivery pose (tens of degrees).
TEST(ServoControllerTest, AnArmContactWhileTurningInPlaceIsBackedOffFrom) {
  for (const bool check : {true, false}) {
    SCOPED_TRACE(check ? "arm contact check" : "no check");
    ServoConfig config = TestConfig();
    if (!check) config.arm_contact_rad = 0.0;
    Loop loop(config);
    loop.plant.yaw_slip = 0.05;
    loop.plant.arm_blocked_yaw_lo = 0.8;  // turning left from 0 meets it at 0.8 rad
    loop.plant.arm_blocked_yaw_hi = 1.4;
    loop.plant.arm_blocked_turn_fraction = 0.4;
    StandardScene(&loop);
    loop.Send(FetchTask("Bx", '1', -50.0, 0.0, M_PI));
    PhaseTrace trace;
    bool touched = false;
    double touched_s = 0.0;
    const int n = static_cast<int>(300.0 / loop.dt);
    for (int i = 0; i < n; ++i) {
      loop.Cycle();
      trace.Add(loop.controller.phase());
      // The gripper reaches the wall in the search posture only (not in
      // DELIVER's turn at the start, with the object held up).
      if (loop.controller.phase() != Phase::kSearch) loop.plant.arm_blocked_yaw_lo = 1e9;
      // Time spent turning at speed against it (the controller's commanded
      // rate still above most of the survey's).
      if (loop.plant.arm_contact) {
        touched = true;
        if (std::abs(loop.out.base.w_rad_s) > 0.3) touched_s += loop.dt;
      }
      if (loop.controller.phase() == Phase::kDone || loop.controller.phase() == Phase::kFailed)
        break;
    }
    EXPECT_TRUE(touched);
    EXPECT_FALSE(loop.plant.bumper_front || loop.plant.bumper_rear);
    const double yaw_error = std::abs(WrapAngle(loop.plant.yaw - M_PI));
    const double miss_cm = std::hypot(loop.plant.x_cm + 50.0, loop.plant.y_cm);
    if (check) {
      ASSERT_EQ(loop.controller.phase(), Phase::kDone) << Reason(loop) << " " << trace.text;
      EXPECT_LT(touched_s, 0.15);  // braking within a few cycles
      EXPECT_NEAR(loop.controller.odometry_yaw_scale(), 0.95, 0.002);
      // The survey started over re-bases the yaw from where the first one
      // began: the 0.8 rad turned before the contact on the raw scale is
      // corrected too (re-based from the restart instead, 0.044 rad remain).
      EXPECT_LT(yaw_error, 0.01);
      EXPECT_LT(miss_cm, 2.0);
    } else {
      EXPECT_GT(touched_s, 1.0);
      EXPECT_LT(loop.controller.odometry_yaw_scale(), 0.92);
      if (loop.controller.phase() == Phase::kDone) {
        EXPECT_GT(yaw_error, 0.1);
      }
    }
  }
}

// A held arm pushed off its position in every turn in place (something
// always in the gripper's way) uses up the recoveries and fails with the
// reason.
TEST(ServoControllerTest, RepeatedArmContactsWhileTurningFailWithTheReason) {
  ServoConfig config = TestConfig();
  config.max_bumper_recoveries = 0;
  Loop loop(config);
  loop.plant.arm_blocked_yaw_lo = 0.3;
  loop.plant.arm_blocked_yaw_hi = 0.6;
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kFailed, 60.0, &trace)) << trace.text;
  EXPECT_EQ(trace.text, "SEARCH>FAILED");
  EXPECT_TRUE(Contains(Reason(loop), "arm contact while turning in SEARCH")) << Reason(loop);
  EXPECT_EQ(loop.out.base.v_cm_s, 0.0);
}

// MOVE turns in place beside the table to face the mark's normal (the direct
// move: move_via_back_cm 0), and a front corner of the base meets the table:
// the base backs off 15 cm, plans again from there, where turning is free,
// and the grasp goes on. With the recoveries used up, the same contact fails
// the task with its reason ("bumper contact in MOVE").
TEST(ServoControllerTest, ABumperContactWhileMovingToThePregraspIsBackedOffFrom) {
  for (const int recoveries : {3, 0}) {
    SCOPED_TRACE(recoveries > 0 ? "recovers" : "no recoveries left");
    ServoConfig config = TestConfig();
    config.max_bumper_recoveries = recoveries;
    config.move_via_back_cm = 0.0;  // MOVE turns in place where LOOK stood
    Loop loop(config);
    // The mark faces 0.6 rad off the way the robot comes: MOVE turns there.
    test::PlantObject bx = MakeObject("Bx", '1', 150.0, 20.0, 10.0);
    const Eigen::Vector3d at = bx.world_T_mark.translation();
    bx.world_T_mark.linear() = RotZ(-0.6) * bx.world_T_mark.linear();
    bx.world_T_mark.translation() = at;
    loop.plant.objects.push_back(bx);
    loop.plant.Start();
    loop.Send(FetchTask("Bx", '1'));
    PhaseTrace trace;
    bool bumped_in_move = false, blocked = false;
    for (int i = 0; i < static_cast<int>(200.0 / loop.dt); ++i) {
      const Phase before = loop.controller.phase();
      loop.Cycle();
      trace.Add(loop.controller.phase());
      if (loop.controller.phase() == Phase::kLook && !blocked) {
        // Where the approach ended, a turn of more than 0.1 rad either way
        // meets the table; 15 cm back, none does.
        blocked = true;
        loop.plant.BlockTurnsHere(loop.plant.yaw + 0.1, loop.plant.yaw + 2.0 * M_PI - 0.1);
      }
      bumped_in_move |= before == Phase::kMove && loop.plant.bumper_front;
      const Phase p = loop.controller.phase();
      if (p == Phase::kFailed || p == Phase::kLift) break;
    }
    EXPECT_TRUE(bumped_in_move) << trace.text << " " << Reason(loop);
    if (recoveries > 0) {
      EXPECT_EQ(loop.controller.phase(), Phase::kLift) << Reason(loop) << " " << trace.text;
    } else {
      EXPECT_EQ(loop.controller.phase(), Phase::kFailed);
      EXPECT_TRUE(Contains(Reason(loop), "bumper contact in MOVE")) << Reason(loop);
    }
  }
}

// LOOK's two views are a few cm apart, so with 0.3 px of noise on the points
// of a 5 cm mark the plane from the two views and the arm's movement (docs/method.md
// §4.2 step 1) puts the pre-grasp cm off; the second view alone, with the
// printed size, puts it within a cm (look_plane_from_view, the default).
TEST(ServoControllerTest, LookTakesThePlaneFromOneViewWhenThePrintIsMetric) {
  for (const bool one_view : {true, false}) {
    SCOPED_TRACE(one_view ? "one view" : "two views");
    ServoConfig config = TestConfig();
    config.look_plane_from_view = one_view;
    Loop loop(config);
    loop.plant.pixel_noise = 0.3;
    StandardScene(&loop);
    loop.Send(FetchTask("Bx", '1'));
    ASSERT_TRUE(loop.RunUntil(Phase::kMove, 150.0)) << Reason(loop);
    const Transform truth =
        loop.plant.objects[0].world_T_mark * loop.controller.desired_grasp().mark_T_ee_pregrasp;
    const double error_cm =
        (loop.controller.odom_T_ee_pregrasp().translation() - truth.translation()).norm();
    if (one_view) {
      EXPECT_LT(error_cm, 1.0);
    } else {
      EXPECT_GT(error_cm, 3.0);  // what the option is for
    }
  }
}

// The mark moves after LOOK (here: the object slides 4 cm sideways, or rises
// 5 cm, as MOVE starts), as if LOOK had it that far off, so at the pre-grasp
// the border cuts the ring and its code is unread. The controller takes the
// cut ring for the mark, plans again for the mark shifted by the ring's offset
// from c*'s image of it, verifies from a whole view, and grasps. The back-off
// and turns that follow when no view comes are off here, so that without
// recentring the task fails where it stood.
TEST(ServoControllerTest, AMarkCutByTheBorderAtThePregraspIsRecentred) {
  struct Shift {
    const char* what;
    int axis;  // of the world frame: 1 across the view, 2 up
    double cm;
  };
  for (const Shift shift : {Shift{"sideways", 1, -4.0}, Shift{"up", 2, 5.0}}) {
    for (const int recenters : {3, 0}) {
      SCOPED_TRACE(std::string(shift.what) + (recenters > 0 ? ", recentred" : ", no recentring"));
      ServoConfig config = TestConfig();
      config.max_recenters = recenters;
      config.verify_backoff_cm = 0.0;
      config.verify_sweep_steps = 0;
      Loop loop(config);
      loop.plant.report_cut_rings = true;
      StandardScene(&loop);
      loop.Send(FetchTask("Bx", '1'));
      PhaseTrace trace;
      bool moved = false, cut_seen_in_move = false;
      for (int i = 0; i < static_cast<int>(200.0 / loop.dt); ++i) {
        loop.Cycle();
        trace.Add(loop.controller.phase());
        const Phase p = loop.controller.phase();
        if (p == Phase::kMove && !moved) {
          moved = true;
          loop.plant.objects[0].world_T_mark.translation()[shift.axis] += shift.cm;
        }
        if (p == Phase::kMove && loop.in.detections.num_marks > 0 &&
            (loop.in.detections.marks[0].flags & 1))
          cut_seen_in_move = true;
        if (p == Phase::kFailed || p == Phase::kLift) break;
      }
      EXPECT_TRUE(cut_seen_in_move) << trace.text;
      if (recenters > 0) {
        EXPECT_EQ(loop.controller.phase(), Phase::kLift) << Reason(loop) << " " << trace.text;
        EXPECT_LT(loop.out.status.cam_error_cm, 1.0);
      } else {
        EXPECT_EQ(loop.controller.phase(), Phase::kFailed) << trace.text;
        EXPECT_TRUE(Contains(Reason(loop), "not in view at the pre-grasp")) << Reason(loop);
      }
    }
  }
}

// Furniture the camera cannot see stands between the robot and the first ring
// it approaches (not decoded yet): the front bumper touches it. The base
// backs off, that ring is given up, and the search goes on to the other ring;
// a second contact with the recoveries used up fails the task.
TEST(ServoControllerTest, ABumperContactOnTheWayToAnUndecodedRingIsBackedOffFrom) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  // A big ring straight ahead behind a wall at x = 60 cm, and the target to
  // the left, clear of it.
  loop.plant.objects.push_back(MakeObject("Cu", '2', 150.0, 0.0, 10.0, 6, 6, 10, 90.0));
  test::PlantObject bx = MakeObject("Bx", '1', 60.0, 110.0, 10.0);
  const Eigen::Vector3d at = bx.world_T_mark.translation();
  bx.world_T_mark.linear() = RotZ(M_PI / 2) * bx.world_T_mark.linear();  // facing -y
  bx.world_T_mark.translation() = at;
  loop.plant.objects.push_back(bx);
  loop.plant.wall_x_cm = 40.0;
  loop.plant.wall_half_width_cm = 40.0;
  loop.plant.decode_min_area_px = 5000.0;
  loop.plant.Start();
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  bool bumped = false;
  double x_at_bump = 0.0, x_min_after = 1e9;
  for (int i = 0; i < static_cast<int>(120.0 / loop.dt); ++i) {
    loop.Cycle();
    trace.Add(loop.controller.phase());
    if (loop.plant.bumper_front && !bumped) {
      bumped = true;
      x_at_bump = loop.plant.x_cm;
    }
    if (bumped) x_min_after = std::min(x_min_after, loop.plant.x_cm);
    if (loop.controller.phase() == Phase::kFailed || loop.controller.phase() == Phase::kLook) break;
  }
  ASSERT_TRUE(bumped) << trace.text;
  EXPECT_NE(loop.controller.phase(), Phase::kFailed) << Reason(loop) << " " << trace.text;
  // It backed off, then searched and approached the other ring, as far as LOOK.
  EXPECT_LT(x_min_after, x_at_bump - config.backoff_cm + 2.0);
  EXPECT_EQ(trace.text, "SEARCH>APPROACH>SEARCH>APPROACH>LOOK") << Reason(loop);

  // With no recoveries allowed, the same contact fails the task, saying so.
  config.max_bumper_recoveries = 0;
  Loop strict(config);
  strict.plant.objects = loop.plant.objects;
  strict.plant.objects[1] = bx;
  strict.plant.objects[0] = MakeObject("Cu", '2', 150.0, 0.0, 10.0, 6, 6, 10, 90.0);
  strict.plant.wall_x_cm = 40.0;
  strict.plant.wall_half_width_cm = 40.0;
  strict.plant.decode_min_area_px = 5000.0;
  strict.plant.Start();
  strict.Send(FetchTask("Bx", '1'));
  ASSERT_TRUE(strict.RunUntil(Phase::kFailed, 120.0));
  EXPECT_TRUE(Contains(Reason(strict), "bumper contact in APPROACH")) << Reason(strict);
}

// Runs until APPROACH has driven for `drive_s` seconds.
void RunIntoApproach(Loop* loop, double drive_s) {
  ASSERT_TRUE(loop->RunUntil(Phase::kApproach, 60.0)) << Reason(*loop);
  for (int i = 0; i < static_cast<int>(drive_s / loop->dt); ++i) loop->Cycle();
  ASSERT_EQ(loop->controller.phase(), Phase::kApproach) << Reason(*loop);
}

TEST(ServoControllerTest, WrongDepthGuessStillReachesTheSwitchCentred) {
  // A standoff that makes the true Z* = 31 cm, while the law uses the
  // reference's guess Z* = 25 cm (docs/method.md §5).
  ServoConfig config = TestConfig();
  const JointLimits limits = IkLimitsFromArm({-1.95, -2.85, -1.95}, {1.95, 2.85, 1.95});
  // A mark 35 cm high at 1.5 m; the style SelectGraspStyle picks at its true
  // pose, and the standoff that gives that style Z* = 31 cm (Z* grows about
  // 1:1 with the standoff; the pick may change with it, hence the loop).
  test::PlantObject object = MakeObject("Bx", '1', 150.0, 20.0, 30.0);
  DesiredGrasp g;
  for (int it = 0; it < 8; ++it) {
    ASSERT_EQ(
        SelectGraspStyle(object.payload, object.world_T_mark, config.ee_T_cam, config.camera,
                         config.grasp, limits, ApproachJointVector(config.search_arm_rad), &g),
        DesiredGraspStatus::kOk);
    if (std::abs(g.depth_cm - 31.0) < 0.1) break;
    config.grasp.standoff_cm += 31.0 - g.depth_cm;
  }
  ASSERT_NEAR(g.depth_cm, 31.0, 0.1);
  config.depth_from_desired_grasp = false;
  config.gains.desired_depth_cm = 25.0;

  Loop loop(config);
  loop.plant.objects.push_back(object);
  loop.plant.decode_min_area_px = 800.0;  // identified well before the switch
  loop.plant.Start();
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kLook, 120.0, &trace)) << trace.text << Reason(loop);
  EXPECT_EQ(trace.text, "SEARCH>APPROACH>LOOK");
  const ServoStatusOutput& s = loop.out.status;
  EXPECT_GE(s.m00_px, s.m00_goal_px);                // switched at m00 >= alpha m00*
  EXPECT_LT(s.m00_px, 1.15 * s.m00_goal_px);         // and not long after
  EXPECT_LT(s.e1.norm(), 0.02) << s.e1.transpose();  // centred despite the wrong Z*
  // The law ran on the wrong guess: Z_hat = 25 sqrt(m00*/m00), ~20% short.
  // (The style chosen at run time, from a rough estimate of the mark's pose,
  // may be a neighbour of the one tuned above: its Z* is within ~1 cm of 31.)
  const double true_z_star = loop.controller.desired_grasp().depth_cm;
  EXPECT_NEAR(true_z_star, 31.0, 1.5);
  const double true_depth =
      (loop.plant.WorldTCam().inverse() * loop.plant.objects[0].world_T_mark).translation().z();
  EXPECT_NEAR(s.depth_estimate_cm / true_depth, 25.0 / true_z_star, 0.05);
}

// LOOK takes the mark's points in two snapshots, so it waits for the ring
// wholly in view: one the detector flags as cut by the border is servoed on
// (the law's e2 >= 0 backs the base off a little) until it is not.
TEST(ServoControllerTest, LookWaitsWhileTheRingIsCutByTheBorder) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  loop.plant.flag_border_cut = true;
  PhaseTrace trace;
  EXPECT_FALSE(RunTraced(&loop, Phase::kLook, 60.0, &trace)) << trace.text;
  EXPECT_EQ(loop.controller.phase(), Phase::kApproach) << trace.text << " " << Reason(loop);
  EXPECT_TRUE(loop.controller.target_identified());
  // The area has long reached its goal: only the border held LOOK back.
  EXPECT_GE(loop.out.status.e2_px, -0.05 * loop.out.status.m00_goal_px);
  loop.plant.flag_border_cut = false;
  EXPECT_TRUE(RunTraced(&loop, Phase::kLook, 3.0, &trace)) << trace.text << " " << Reason(loop);
}

TEST(ServoControllerTest, DetectionsStopMidApproachStopsBaseWithinThreeCycles) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  RunIntoApproach(&loop, 2.0);
  ASSERT_GT(loop.out.base.v_cm_s, 1.0);  // it was driving
  loop.plant.perception_alive = false;
  const std::int64_t last_image = [&] {
    // Frames already in flight still arrive; let them.
    for (int i = 0; i < 10; ++i) loop.Cycle();
    return loop.in.detections.image_utime;
  }();
  int stale_cycle = -1;
  for (int i = 0; i < 150; ++i) {
    loop.Cycle();
    const double age_s = (loop.in.now_utime - last_image) * 1e-6;
    if (stale_cycle < 0 && age_s > 0.2) stale_cycle = i;
    if (stale_cycle >= 0 && i >= stale_cycle + 3) {
      // Stopped, in APPROACH and after it: SEARCH does not turn blind either.
      EXPECT_EQ(loop.out.base.v_cm_s, 0.0) << "cycle " << i;
      EXPECT_EQ(loop.out.base.w_rad_s, 0.0) << "cycle " << i;
      for (const auto& a : loop.out.arm) EXPECT_EQ(a.velocity_rad_s, 0.0);
    }
  }
  ASSERT_GE(stale_cycle, 0);
  // Before the 200 ms, it still drove on the last detection.
  EXPECT_GT(stale_cycle, 5);
  // After lost_timeout_s without the mark it returns to SEARCH.
  EXPECT_EQ(loop.controller.phase(), Phase::kSearch);
  EXPECT_EQ(loop.out.status.search_attempts, 1);
}

TEST(ServoControllerTest, ThirtyPercentOfFramesDroppedStillConverges) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.plant.drop_fraction = 0.3;
  loop.plant.rng.seed(12345);
  loop.Send(FetchTask("Bx", '1', 0.0, 0.0, 0.0));
  PhaseTrace trace;
  EXPECT_TRUE(RunTraced(&loop, Phase::kDone, 300.0, &trace)) << trace.text << Reason(loop);
  // The grasp centre rises lift_cm = 8; the mark (on the front face, a few cm
  // from it) a little less, as PlanLift leaves the wrist's attitude free.
  EXPECT_GT(loop.plant.max_lift_cm, 7.0);
  // Grasped within the jaws' tolerance (GraspConfig: ~1 cm each side).
  EXPECT_LT(loop.out.status.cam_error_cm, ServoConfig().grasp_max_error_cm);
}

TEST(ServoControllerTest, ArmModuleErrorEndsInSafeStopWithItsReason) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  RunIntoApproach(&loop, 1.0);
  loop.plant.state[1] |= 1;  // module id 3 (theta5): tracking error
  loop.plant.error[1] = 4;
  loop.Cycle();
  ASSERT_EQ(loop.controller.phase(), Phase::kFailed);
  const std::string reason = Reason(loop);
  EXPECT_TRUE(Contains(reason, "arm module 3")) << reason;
  EXPECT_TRUE(Contains(reason, "error 4 (tracking)")) << reason;
  EXPECT_EQ(loop.out.base.mode, BaseMode::kStop);
  for (const auto& a : loop.out.arm) EXPECT_EQ(a.mode, ArmMode::kHalt);
  for (int i = 0; i < 20; ++i) loop.Cycle();  // and it stays stopped
  EXPECT_EQ(loop.out.base.mode, BaseMode::kStop);
  EXPECT_EQ(loop.out.status.phase, static_cast<int>(Phase::kFailed));
}

TEST(ServoControllerTest, MalformedTasksAreRejectedWithAReason) {
  struct Case {
    TaskInput task;
    const char* expect;
  };
  TaskInput long_name = FetchTask("Bxy", '1');
  TaskInput digit_name = FetchTask("B2", '1');
  TaskInput bad_serial = FetchTask("Bx", '#');
  TaskInput nan_pose = FetchTask("Bx", '1', std::nan(""), 0.0, 0.0);
  TaskInput inf_yaw = FetchTask("Bx", '1', 0.0, 0.0, INFINITY);
  TaskInput bad_id = FetchTask("Bx", '1', 0.0, 0.0, 0.0, 0);
  TaskInput bad_action = FetchTask("Bx", '1');
  bad_action.action = 7;
  const Case cases[] = {
      {long_name, "two letters"},       {digit_name, "two letters"}, {bad_serial, "serial"},
      {nan_pose, "not finite"},         {inf_yaw, "not finite"},     {bad_id, "task_id"},
      {bad_action, "unknown action 7"},
  };
  for (const Case& c : cases) {
    Loop loop(TestConfig());
    StandardScene(&loop);
    loop.Send(c.task);
    loop.Cycle();
    EXPECT_EQ(loop.controller.phase(), Phase::kFailed) << c.expect;
    EXPECT_TRUE(Contains(Reason(loop), "task rejected")) << Reason(loop);
    EXPECT_TRUE(Contains(Reason(loop), c.expect)) << Reason(loop);
    EXPECT_EQ(loop.out.base.v_cm_s, 0.0);
    EXPECT_EQ(loop.out.status.task_id, c.task.task_id);
  }
}

TEST(ServoControllerTest, EstopStopsEverythingWithinOneCycle) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  RunIntoApproach(&loop, 2.0);
  ASSERT_GT(std::abs(loop.out.base.v_cm_s), 0.0);
  loop.in.estop.engaged = true;
  loop.Cycle();
  EXPECT_EQ(loop.out.base.mode, BaseMode::kStop);
  EXPECT_EQ(loop.out.base.v_cm_s, 0.0);
  for (const auto& a : loop.out.arm) EXPECT_EQ(a.mode, ArmMode::kHalt);
  EXPECT_TRUE(loop.out.gripper.active);
  EXPECT_EQ(loop.out.gripper.mode, GripperMode::kHalt);
  EXPECT_EQ(loop.controller.phase(), Phase::kFailed);
  EXPECT_TRUE(Contains(Reason(loop), "e-stop")) << Reason(loop);
  // A task while it is engaged is refused.
  loop.Send(FetchTask("Bx", '1', 0, 0, 0, 2));
  loop.Cycle();
  EXPECT_TRUE(Contains(Reason(loop), "e-stop engaged")) << Reason(loop);
  EXPECT_EQ(loop.out.base.mode, BaseMode::kStop);
}

TEST(ServoControllerTest, StaleArmStatusHaltsMotionThenFails) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  RunIntoApproach(&loop, 2.0);
  loop.plant.arm_status_alive = false;
  const std::int64_t t0 = loop.in.arm.utime;
  bool held = false;
  for (int i = 0; i < 300 && loop.controller.phase() != Phase::kFailed; ++i) {
    loop.Cycle();
    if ((loop.in.now_utime - t0) * 1e-6 > config.max_arm_status_age_s &&
        loop.controller.phase() != Phase::kFailed) {
      held = true;
      EXPECT_EQ(loop.out.base.v_cm_s, 0.0);
      EXPECT_EQ(loop.out.base.w_rad_s, 0.0);
      for (const auto& a : loop.out.arm) EXPECT_EQ(a.velocity_rad_s, 0.0);
      EXPECT_STREQ(loop.out.status.hold_reason, "arm status stale");
    }
  }
  EXPECT_TRUE(held);
  ASSERT_EQ(loop.controller.phase(), Phase::kFailed);
  EXPECT_TRUE(Contains(Reason(loop), "arm status stale")) << Reason(loop);
}

TEST(ServoControllerTest, SearchTimesOutWithoutTheMark) {
  ServoConfig config = TestConfig();
  config.search_timeout_s = 10.0;
  Loop loop(config);
  loop.plant.Start();
  loop.Send(FetchTask("Bx", '1'));
  ASSERT_TRUE(loop.RunUntil(Phase::kFailed, 60.0));
  EXPECT_TRUE(Contains(Reason(loop), "Bx1 not found in 10 s")) << Reason(loop);
  // It turned: the survey's revolution for the slowest plausible yaw scale
  // (no ring crossed, so it stopped there, scale 1), then 10 s of search.
  EXPECT_EQ(loop.controller.odometry_yaw_scale(), 1.0);
  EXPECT_NEAR(loop.plant.yaw,
              WrapAngle(2.0 * M_PI / config.survey.min_k + 10.0 * config.search_w_rad_s), 0.2);
}

TEST(ServoControllerTest, AnotherObjectsMarkIsNotGrasped) {
  ServoConfig config = TestConfig();
  config.search_timeout_s = 20.0;
  Loop loop(config);
  loop.plant.objects.push_back(MakeObject("Cu", '2', 150.0, 20.0, 10.0));
  loop.plant.Start();
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kFailed, 200.0, &trace)) << trace.text;
  // It may approach the undecoded ring, but never goes past APPROACH.
  EXPECT_FALSE(Contains(trace.text, "LOOK")) << trace.text;
  EXPECT_TRUE(Contains(Reason(loop), "Bx1")) << Reason(loop);
}

TEST(ServoControllerTest, OtherObjectsDecodedOnTheWayAreSkippedWithoutCountingAsLosses) {
  // Three marks on one table, as in the simulator's home scene: two larger
  // ones (decoded from farther away) to the left, the requested one, smallest,
  // to the right. The robot approaches the largest undecoded ring, skips each
  // ring that decodes as another object, and ends on the requested one.
  ServoConfig config = TestConfig();
  Loop loop(config);
  loop.plant.objects.push_back(MakeObject("Cu", '2', 150.0, 25.0, 30.0, 6, 6, 10, 60.0));
  loop.plant.objects.push_back(MakeObject("Bx", '3', 160.0, 50.0, 30.0, 6, 6, 10, 70.0));
  loop.plant.objects.push_back(MakeObject("Bx", '1', 150.0, -15.0, 30.0, 6, 6, 10, 40.0));
  loop.plant.Start();
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kLook, 120.0, &trace)) << trace.text << " " << Reason(loop);
  EXPECT_TRUE(loop.controller.target_identified());
  EXPECT_EQ(loop.out.status.search_attempts, 0);  // rejections are not losses
  // It servoed on Bx1: the camera sees it near its desired image position,
  // from close by.
  const Transform cam_T_mark =
      loop.plant.WorldTCam().inverse() * loop.plant.objects[2].world_T_mark;
  const Eigen::Vector3d p = cam_T_mark.translation();
  const Eigen::Vector2d c_m(p.x() / p.z(), p.y() / p.z());
  EXPECT_LT((c_m - loop.controller.desired_grasp().features.center_normalized).norm(), 0.03)
      << c_m.transpose();
  EXPECT_LT(p.z(), 60.0);
}

// A requested mark that goes out of view: the robot drives to the
// largest undecoded ring (here a big mark on a shelf, 1.5 m ahead), reads
// another object's code, and the requested mark, low on the floor beside it,
// is now below the camera's view. Turning in place there never finds it; the
// ring was seen from where SEARCH began, so the controller drives back there
// and turns toward it.
TEST(ServoControllerTest, AfterARejectionTheNextRingIsLookedForFromTheVantagePoint) {
  for (const bool vantage : {true, false}) {
    SCOPED_TRACE(vantage ? "return to the vantage point" : "turn in place only");
    ServoConfig config = TestConfig();
    if (!vantage) config.vantage_return_cm = 1e9;
    Loop loop(config);
    loop.plant.objects.push_back(MakeObject("Cu", '2', 130.0, 0.0, 40.0, 6, 6, 10, 50.0));
    loop.plant.objects.push_back(MakeObject("Bx", '1', 100.0, 50.0, 10.0, 6, 6, 10, 40.0));
    loop.plant.Start();
    loop.Send(FetchTask("Bx", '1'));
    PhaseTrace trace;
    const bool looked = RunTraced(&loop, Phase::kLook, 150.0, &trace);
    if (vantage) {
      ASSERT_TRUE(looked) << trace.text << " " << Reason(loop);
      EXPECT_TRUE(loop.controller.target_identified());
      EXPECT_EQ(loop.out.status.search_attempts, 0);  // a rejection is not a loss
      // It approached Cu2 first (the larger ring), then Bx1.
      EXPECT_EQ(trace.text, "SEARCH>APPROACH>SEARCH>APPROACH>LOOK");
    } else {
      EXPECT_EQ(loop.controller.phase(), Phase::kFailed) << trace.text;
      EXPECT_TRUE(Contains(Reason(loop), "not found")) << Reason(loop);
    }
  }
}

TEST(ServoControllerTest, LostMarkReturnsToSearchABoundedNumberOfTimes) {
  ServoConfig config = TestConfig();
  config.max_search_returns = 2;
  Loop loop(config);
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  for (int round = 1; round <= 3; ++round) {
    RunIntoApproach(&loop, 0.5);
    loop.plant.hide_marks = true;  // occluded
    for (int i = 0; i < 200 && loop.controller.phase() == Phase::kApproach; ++i) loop.Cycle();
    if (round <= 2) {
      ASSERT_EQ(loop.controller.phase(), Phase::kSearch) << Reason(loop);
      EXPECT_EQ(loop.out.status.search_attempts, round);
      loop.plant.hide_marks = false;
    }
  }
  EXPECT_EQ(loop.controller.phase(), Phase::kFailed);
  EXPECT_TRUE(Contains(Reason(loop), "lost 3 times")) << Reason(loop);
}

// The target, once identified, is lost and its code no longer decodes from
// where SEARCH finds its ring again: the ring on a ray through where the
// target was seen is taken up again (counting only a decoded mark, the search
// would time out: "not found ... after losing it").
TEST(ServoControllerTest, ALostTargetIsTakenUpAgainByItsPositionWhenItsCodeNoLongerDecodes) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  loop.plant.decode_min_area_px = 300.0;  // identified from the start
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  RunIntoApproach(&loop, 1.0);
  ASSERT_TRUE(loop.controller.target_identified());
  loop.plant.hide_marks = true;         // occluded: lost
  loop.plant.decode_min_area_px = 1e9;  // and from now on never decoded
  for (int i = 0; i < 300 && loop.controller.phase() == Phase::kApproach; ++i) loop.Cycle();
  ASSERT_EQ(loop.controller.phase(), Phase::kSearch) << Reason(loop);
  loop.plant.hide_marks = false;
  ASSERT_TRUE(loop.RunUntil(Phase::kLook, 60.0)) << Reason(loop);
  EXPECT_EQ(loop.out.status.search_attempts, 1);
}

TEST(ServoControllerTest, UnsupportedOrTooWideObjectsFailWithReason) {
  struct Case {
    test::PlantObject object;
    const char* expect;
  };
  const Case cases[] = {
      {MakeObject("Bx", '1', 150, 20, 10, 6, 6, 10, 50, 'a'), "orientation 'a'"},
      {MakeObject("Bx", '1', 150, 20, 10, 8, 6, 10, 50, 'f'), "gripper opens 6.8 cm"},
  };
  for (const Case& c : cases) {
    Loop loop(TestConfig());
    loop.plant.objects.push_back(c.object);
    loop.plant.Start();
    loop.Send(FetchTask("Bx", '1'));
    PhaseTrace trace;
    ASSERT_TRUE(RunTraced(&loop, Phase::kFailed, 120.0, &trace)) << trace.text;
    EXPECT_TRUE(Contains(Reason(loop), c.expect)) << Reason(loop);
    EXPECT_FALSE(Contains(trace.text, "LOOK")) << trace.text;
  }
}

// A fake docs/method.md §4.2: fails step 1, or answers with the true pose.
class FakeSolver : public LookAndMoveSolver {
 public:
  LookStatus plane_status = LookStatus::kOk;
  int plane_calls = 0, pose_calls = 0;
  test::Plant* plant = nullptr;
  const ServoController* controller = nullptr;

  LookStatus EstimatePlane(const Correspondences& c, const Transform&, Plane* plane) override {
    ++plane_calls;
    EXPECT_GE(c.count, 4);
    if (plane_status != LookStatus::kOk) return plane_status;
    // The true plane in the current camera (= {c'} at the call).
    const Transform cam_T_mark = plant->WorldTCam().inverse() * plant->objects[0].world_T_mark;
    plane->normal = -cam_T_mark.linear().col(2);
    plane->distance_cm = -plane->normal.dot(cam_T_mark.translation());
    return LookStatus::kOk;
  }
  LookStatus EstimatePose(const Correspondences& c, const Plane&,
                          Transform* cam_star_T_cam) override {
    ++pose_calls;
    EXPECT_GE(c.count, 4);
    // Which grasp style is asked for: the one whose c* sees the true mark
    // points where the desired points (c.to) are. The mark points come from
    // the current view (c.from) on the true plane.
    const Transform cam_T_mark = plant->WorldTCam().inverse() * plant->objects[0].world_T_mark;
    const Transform mark_T_cam = cam_T_mark.inverse();
    const ServoConfig config;
    double best = 1e300;
    for (const GraspStyle& style : config.grasp.candidate_styles) {
      DesiredGrasp g;
      if (MakeDesiredGrasp(plant->objects[0].payload, style, config.ee_T_cam, config.camera,
                           config.grasp, &g) != DesiredGraspStatus::kOk)
        continue;
      double err = 0;
      for (int k = 0; k < c.count; ++k) {
        const Eigen::Vector3d ray =
            mark_T_cam.linear() * Eigen::Vector3d(c.from[k].x(), c.from[k].y(), 1);
        const Eigen::Vector3d o = mark_T_cam.translation();
        const Eigen::Vector3d X = o - (o.z() / ray.z()) * ray;  // on the mark plane z = 0
        const Eigen::Vector3d p = g.cam_star_T_mark * X;
        err += (Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()) - c.to[k]).norm();
      }
      if (err < best) {
        best = err;
        *cam_star_T_cam = g.cam_star_T_mark * cam_T_mark.inverse();
      }
    }
    return LookStatus::kOk;
  }
};

TEST(ServoControllerTest, LookAndMoveStepOneFailureFails) {
  FakeSolver fake;
  fake.plane_status = LookStatus::kPlaneFailed;
  ServoConfig config = TestConfig();
  config.look_plane_from_view = false;  // step 1 from the two views
  Loop loop(config, &fake);
  fake.plant = &loop.plant;
  fake.controller = &loop.controller;
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kFailed, 120.0, &trace)) << trace.text;
  EXPECT_EQ(trace.text, "SEARCH>APPROACH>LOOK>FAILED");
  EXPECT_TRUE(Contains(Reason(loop), "step 1: plane_failed")) << Reason(loop);
  EXPECT_EQ(fake.plane_calls, 1);
}

TEST(ServoControllerTest, MoveFollowsTheLookAndMoveAnswer) {
  FakeSolver fake;  // answers with the true pose: MOVE must put {E} at the pre-grasp
  Loop loop(TestConfig(), &fake);
  fake.plant = &loop.plant;
  fake.controller = &loop.controller;
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  ASSERT_TRUE(loop.RunUntil(Phase::kGrasp, 150.0)) << Reason(loop);
  const Transform truth =
      loop.plant.objects[0].world_T_mark * loop.controller.desired_grasp().mark_T_ee_pregrasp;
  const Transform ee = loop.plant.WorldTEe();
  EXPECT_LT((ee.translation() - truth.translation()).norm(), 0.5);
  // Within the verification's tolerance (below it no correction is made).
  EXPECT_LT(RotationAngleBetween(ee.linear(), truth.linear()),
            ServoConfig().correction_tolerance_rad);
  EXPECT_GE(fake.pose_calls, 2);  // LOOK, then the verification
}

// The move ends with the mark out of view. "heading off": at its start the
// base turned 0.35 rad more than its odometry says (as a turn's slip does),
// so it drives and turns on a wrong heading. "beside": the base is 12 cm to
// the side of where its odometry has it (in the simulator such a miss left
// the mark out of view with the base turned 34 deg toward it, and backing
// off found it; in this plant turning would do too). The verification looks
// around, finds the mark, corrects from that view and the task completes.
// With the mark gone the task fails with the reason instead of grasping blind.
TEST(ServoControllerTest, VerificationWithoutAViewLooksAroundThenCorrects) {
  for (const char* mode : {"heading off", "beside", "mark gone"}) {
    SCOPED_TRACE(mode);
    const std::string m = mode;
    Loop loop(TestConfig());
    StandardScene(&loop);
    loop.Send(FetchTask("Bx", '1'));
    ASSERT_TRUE(loop.RunUntil(Phase::kMove, 150.0)) << Reason(loop);
    if (m == "mark gone") {
      loop.plant.objects.clear();
    } else if (m == "heading off") {
      loop.plant.yaw += 0.35;  // the true pose only: the odometry does not see it
    } else {
      loop.plant.x_cm -= 12.0 * std::sin(loop.plant.yaw);
      loop.plant.y_cm += 12.0 * std::cos(loop.plant.yaw);
    }
    PhaseTrace trace;
    if (m == "mark gone") {
      ASSERT_TRUE(RunTraced(&loop, Phase::kFailed, 150.0, &trace)) << trace.text;
      EXPECT_EQ(trace.text, "MOVE>FAILED");
      EXPECT_TRUE(Contains(Reason(loop), "not in view at the pre-grasp")) << Reason(loop);
    } else {
      ASSERT_TRUE(RunTraced(&loop, Phase::kGrasp, 150.0, &trace)) << trace.text << Reason(loop);
      EXPECT_EQ(trace.text, "MOVE>GRASP");
      EXPECT_LT(loop.out.status.cam_error_cm, 1.0);
      ASSERT_TRUE(loop.RunUntil(Phase::kDone, 200.0)) << Reason(loop);
    }
  }
}

TEST(ServoControllerTest, GripIsSentOnceNotRepeatedWhileTheGripperObeys) {
  // A repeated GRIP restarts the gripper's ramp (the simulated PG70 never
  // built up its force at 10 Hz): sent once, then quiet while the jaws move
  // and once the object is detected, through LIFT.
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.plant.objects[0].payload.length_cm = 4;  // the jaws close 2.5 cm: ~0.6 s
  loop.Send(FetchTask("Bx", '1'));
  ASSERT_TRUE(loop.RunUntil(Phase::kGrasp, 150.0)) << Reason(loop);
  int grips = 0;
  for (int i = 0; i < 3000 && loop.controller.phase() != Phase::kDeliver; ++i) {
    loop.Cycle();
    if (loop.out.gripper.active && loop.out.gripper.mode == GripperMode::kGrip) ++grips;
    ASSERT_NE(loop.controller.phase(), Phase::kFailed) << Reason(loop);
  }
  EXPECT_EQ(loop.controller.phase(), Phase::kDeliver);
  EXPECT_EQ(grips, 1);
}

TEST(ServoControllerTest, GripperClosingOnNothingFails) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.plant.objects[0].graspable = false;
  loop.Send(FetchTask("Bx", '1'));
  PhaseTrace trace;
  ASSERT_TRUE(RunTraced(&loop, Phase::kFailed, 200.0, &trace)) << trace.text;
  EXPECT_EQ(trace.text, "SEARCH>APPROACH>LOOK>MOVE>GRASP>FAILED");
  EXPECT_TRUE(Contains(Reason(loop), "without an object")) << Reason(loop);
}

TEST(ServoControllerTest, PrepareResetsAndHomesModulesAndEnablesTheBase) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.plant.state = {0, 1 | 2, 2};  // theta4 not homed, theta5 in error
  loop.plant.error[1] = 5;
  loop.plant.motors_enabled = false;
  loop.Send(FetchTask("Bx", '1'));
  loop.Cycle();
  EXPECT_EQ(loop.out.arm[0].mode, ArmMode::kHome);
  EXPECT_EQ(loop.out.arm[1].mode, ArmMode::kReset);
  EXPECT_EQ(loop.out.base.mode, BaseMode::kEnable);
  ASSERT_TRUE(loop.RunUntil(Phase::kApproach, 60.0)) << Reason(loop);
  EXPECT_TRUE(loop.plant.motors_enabled);
}

TEST(ServoControllerTest, NonFiniteInputsNeverReachACommand) {
  ServoConfig config = TestConfig();
  config.gains.alpha = std::nan("");  // a broken configuration: status fields go NaN
  Loop loop(config);
  // A mark 35 cm high, mid-band for the 15 deg-up style: identified from
  // 1.5 m, its rough height estimate must still find a reachable style.
  loop.plant.objects.push_back(MakeObject("Bx", '1', 150.0, 20.0, 30.0));
  loop.plant.Start();
  loop.plant.decode_min_area_px = 0.0;  // identified at first sight: m00* * alpha is NaN
  loop.Send(FetchTask("Bx", '1'));
  bool saw_nan_input = false;
  for (int i = 0; i < 3000 && loop.controller.phase() != Phase::kFailed; ++i) {
    loop.Cycle();
    if (i == 50) {  // a corrupted arm status sample, while the arm ramps
      loop.in.arm.modules[2].velocity_rad_s = std::nan("");
      loop.in.arm.modules[2].position_rad = INFINITY;
      loop.out = loop.controller.Step(loop.in);
      saw_nan_input = true;
    }
    const ControllerOutputs& o = loop.out;
    ASSERT_TRUE(std::isfinite(o.base.v_cm_s) && std::isfinite(o.base.w_rad_s));
    for (const auto& a : o.arm)
      ASSERT_TRUE(std::isfinite(a.position_rad) && std::isfinite(a.velocity_rad_s) &&
                  std::isfinite(a.max_velocity_rad_s) && std::isfinite(a.max_acceleration_rad_s2));
    ASSERT_TRUE(o.status.qdot.allFinite() && std::isfinite(o.status.m00_goal_px) &&
                std::isfinite(o.status.depth_estimate_cm));
  }
  EXPECT_TRUE(saw_nan_input);
  EXPECT_GT(loop.out.status.sanitized, 0);
  EXPECT_EQ(loop.controller.phase(), Phase::kFailed);
  EXPECT_TRUE(Contains(Reason(loop), "bad_gains")) << Reason(loop);
}

// vsgrasp-controller runs a period's cycle early when a detection arrives, so
// a command may follow the previous one by 1 ms instead of 10: the
// acceleration limits must act over the time that passed, not over a period.
TEST(ServoControllerTest, AccelerationLimitsActOverTheTimeSinceTheLastCommand) {
  ServoConfig config = TestConfig();
  Loop loop(config);
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  ASSERT_TRUE(loop.RunUntil(Phase::kApproach, 60.0)) << Reason(loop);
  // The base speeds up from rest into the approach: each command is the last
  // one plus at most max_acc * dt.
  const BaseLimits& lim = config.base_limits;
  const double a_v = lim.max_acc_cm_s2;
  int accelerating = 0;
  for (int i = 0; i < 200; ++i) {
    const double v0 = loop.out.base.v_cm_s, w0 = loop.out.base.w_rad_s;
    // A cycle 1 ms after the last: the inputs as they are, the time 1 ms on.
    ControllerInputs early = loop.in;
    early.now_utime += 1000;
    loop.in = early;
    loop.out = loop.controller.Step(loop.in);
    EXPECT_LE(std::abs(loop.out.base.v_cm_s - v0), a_v * 0.001 + 1e-9) << i;
    EXPECT_LE(std::abs(loop.out.base.w_rad_s - w0), lim.max_wacc_rad_s2 * 0.001 + 1e-9) << i;
    accelerating += std::abs(loop.out.base.v_cm_s - v0) > 0.5 * a_v * 0.001;
    loop.Cycle();  // and a regular one, 10 ms on
  }
  EXPECT_GT(accelerating, 10);  // the limit was what bounded the change
}

TEST(ServoControllerTest, CancelReturnsToIdle) {
  Loop loop(TestConfig());
  StandardScene(&loop);
  loop.Send(FetchTask("Bx", '1'));
  RunIntoApproach(&loop, 1.0);
  TaskInput cancel = FetchTask("Bx", '1');
  cancel.action = 2;
  loop.Send(cancel);
  loop.Cycle();
  EXPECT_EQ(loop.controller.phase(), Phase::kIdle);
  EXPECT_EQ(loop.out.base.v_cm_s, 0.0);
  EXPECT_EQ(loop.out.base.w_rad_s, 0.0);
}

}  // namespace
}  // namespace vsgrasp
