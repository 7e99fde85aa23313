// In-process tests of the controller process's protocol pieces: the enum values
// agree with the LCM constants, messages convert with the right units and ids,
// malformed messages are rejected with a reason, loop statistics, and the
// --camera / --handeye files.

#include "controller/lcm_convert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>

#include "controller/driver_bits.h"
#include "controller/phase.h"
#include "controller/servo_controller.h"
#include "vsgrasp_lcm/arm_module_command_t.hpp"
#include "vsgrasp_lcm/arm_module_status_t.hpp"

namespace vsgrasp::controller_lcm {
namespace {

using vsgrasp_lcm::servo_status_t;

TEST(LcmConvertTest, EnumValuesAreTheProtocolConstants) {
  EXPECT_EQ(static_cast<int>(Phase::kIdle), servo_status_t::PHASE_IDLE);
  EXPECT_EQ(static_cast<int>(Phase::kSearch), servo_status_t::PHASE_SEARCH);
  EXPECT_EQ(static_cast<int>(Phase::kApproach), servo_status_t::PHASE_APPROACH);
  EXPECT_EQ(static_cast<int>(Phase::kLook), servo_status_t::PHASE_LOOK);
  EXPECT_EQ(static_cast<int>(Phase::kMove), servo_status_t::PHASE_MOVE);
  EXPECT_EQ(static_cast<int>(Phase::kGrasp), servo_status_t::PHASE_GRASP);
  EXPECT_EQ(static_cast<int>(Phase::kLift), servo_status_t::PHASE_LIFT);
  EXPECT_EQ(static_cast<int>(Phase::kDeliver), servo_status_t::PHASE_DELIVER);
  EXPECT_EQ(static_cast<int>(Phase::kDone), servo_status_t::PHASE_DONE);
  EXPECT_EQ(static_cast<int>(Phase::kFailed), servo_status_t::PHASE_FAILED);
  using AC = vsgrasp_lcm::arm_module_command_t;
  EXPECT_EQ(static_cast<int>(ArmMode::kNone), AC::MODE_NONE);
  EXPECT_EQ(static_cast<int>(ArmMode::kReset), AC::MODE_RESET);
  EXPECT_EQ(static_cast<int>(ArmMode::kHome), AC::MODE_HOME);
  EXPECT_EQ(static_cast<int>(ArmMode::kHalt), AC::MODE_HALT);
  EXPECT_EQ(static_cast<int>(ArmMode::kPositionRamp), AC::MODE_POSITION_RAMP);
  EXPECT_EQ(static_cast<int>(ArmMode::kVelocity), AC::MODE_VELOCITY);
  using G = vsgrasp_lcm::gripper_command_t;
  EXPECT_EQ(static_cast<int>(GripperMode::kHalt), G::MODE_HALT);
  EXPECT_EQ(static_cast<int>(GripperMode::kMove), G::MODE_MOVE);
  EXPECT_EQ(static_cast<int>(GripperMode::kGrip), G::MODE_GRIP);
  EXPECT_EQ(static_cast<int>(GripperMode::kReset), G::MODE_RESET);
  EXPECT_EQ(static_cast<int>(GripperMode::kHome), G::MODE_HOME);
  using B = vsgrasp_lcm::base_command_t;
  EXPECT_EQ(static_cast<int>(BaseMode::kVelocity), B::MODE_VELOCITY);
  EXPECT_EQ(static_cast<int>(BaseMode::kStop), B::MODE_STOP);
  EXPECT_EQ(static_cast<int>(BaseMode::kEnable), B::MODE_ENABLE);
  // The bits controller/driver_bits.h copies.
  using S = vsgrasp_lcm::arm_module_status_t;
  EXPECT_EQ(S::STATE_ERROR, kModuleStateError);
  EXPECT_EQ(vsgrasp_lcm::mark_detection_t::FLAG_BORDER_CUT, kMarkFlagBorderCut);
  EXPECT_EQ(S::STATE_HOME, kModuleStateHome);
  EXPECT_EQ(S::STATE_HALT, kModuleStateHalt);
  EXPECT_EQ(S::STATE_MOTION, kModuleStateMotion);
  EXPECT_STREQ(ArmErrorName(S::ERROR_TRACKING), "tracking");
  EXPECT_STREQ(ArmErrorName(S::ERROR_COMMUNICATION), "communication");
}

vsgrasp_lcm::mark_detections_t OneMark() {
  vsgrasp_lcm::mark_detections_t msg{};
  msg.image_utime = 123456;
  msg.num_marks = 1;
  msg.marks.resize(1);
  auto& m = msg.marks[0];
  m.center_px[0] = 391.05409 + 81.609924;  // normalized x = 0.1
  m.center_px[1] = 221.07601;
  m.center_norm[0] = 0.1;
  m.center_norm[1] = 0.0;
  m.m00_px = 1500;
  m.outer.semi_axes_px[0] = 40.0;
  m.outer.semi_axes_px[1] = 30.0;
  m.flags = vsgrasp_lcm::mark_detection_t::FLAG_CODE_FAILED;
  m.payload.valid = true;
  m.payload.name = "Cu";
  m.payload.serial = '1';
  m.payload.length_cm = 6;
  m.payload.force = 'M';
  m.payload.diameter_mm = 80;
  m.num_points = 2;
  m.points.resize(2);
  m.points[0].id = 0;
  m.points[0].px[0] = 391.05409;
  m.points[0].px[1] = 221.07601 + 80.056461;  // normalized y = 0.1
  m.points[0].mark_mm[0] = -10;
  m.points[1].id = 11;
  return msg;
}

TEST(LcmConvertTest, DetectionsConvertAndNormalizeThePoints) {
  DetectionsInput d;
  char why[kReasonCapacity] = {};
  ASSERT_TRUE(DetectionsFromLcm(OneMark(), CameraIntrinsics{}, &d, why)) << why;
  EXPECT_EQ(d.image_utime, 123456);
  ASSERT_EQ(d.num_marks, 1);
  const MarkInput& m = d.marks[0];
  EXPECT_TRUE(m.code_failed);
  EXPECT_TRUE(m.payload.valid);
  EXPECT_EQ(m.payload.name[0], 'C');
  EXPECT_EQ(m.payload.name[1], 'u');
  EXPECT_EQ(m.payload.serial, '1');
  EXPECT_EQ(m.payload.diameter_mm, 80);
  EXPECT_EQ(m.num_points, 2);
  EXPECT_NEAR(m.points[0].normalized.x(), 0.0, 1e-12);
  EXPECT_NEAR(m.points[0].normalized.y(), 0.1, 1e-9);
  EXPECT_EQ(m.points[0].mark_mm.x(), -10);
  EXPECT_EQ(m.points[1].id, 11);
  EXPECT_NEAR(m.axis_ratio, 0.75, 1e-12);  // minor / major of the outer ellipse
  // An ellipse without axes (not fitted) or with non-finite ones: face-on.
  for (const double bad : {0.0, std::nan(""), -1.0}) {
    vsgrasp_lcm::mark_detections_t msg = OneMark();
    msg.marks[0].outer.semi_axes_px[0] = bad;
    ASSERT_TRUE(DetectionsFromLcm(msg, CameraIntrinsics{}, &d, why)) << why;
    EXPECT_EQ(d.marks[0].axis_ratio, 1.0) << bad;
  }
}

TEST(LcmConvertTest, MalformedDetectionsAreRejectedWhole) {
  DetectionsInput d;
  d.image_utime = 7;  // the previous frame must survive a rejected one
  char why[kReasonCapacity] = {};
  auto bad = OneMark();
  bad.marks[0].m00_px = std::nan("");
  EXPECT_FALSE(DetectionsFromLcm(bad, CameraIntrinsics{}, &d, why));
  EXPECT_NE(std::string(why).find("non-finite"), std::string::npos) << why;
  bad = OneMark();
  bad.marks[0].points[1].px[0] = INFINITY;
  EXPECT_FALSE(DetectionsFromLcm(bad, CameraIntrinsics{}, &d, why));
  bad = OneMark();
  bad.num_marks = 3;
  EXPECT_FALSE(DetectionsFromLcm(bad, CameraIntrinsics{}, &d, why));
  EXPECT_NE(std::string(why).find("num_marks"), std::string::npos) << why;
  EXPECT_EQ(d.image_utime, 7);
  // A payload name that is not two letters is kept as undecoded.
  auto odd = OneMark();
  odd.marks[0].payload.name = "Cup";
  ASSERT_TRUE(DetectionsFromLcm(odd, CameraIntrinsics{}, &d, why));
  EXPECT_FALSE(d.marks[0].payload.valid);
}

TEST(LcmConvertTest, DetectionsBeyondTheCapsAreTruncated) {
  auto msg = OneMark();
  msg.num_marks = kMaxMarks + 3;
  msg.marks.resize(msg.num_marks, msg.marks[0]);
  msg.marks[0].num_points = kMaxMarkPoints + 10;
  msg.marks[0].points.resize(msg.marks[0].num_points);
  DetectionsInput d;
  char why[kReasonCapacity] = {};
  ASSERT_TRUE(DetectionsFromLcm(msg, CameraIntrinsics{}, &d, why)) << why;
  EXPECT_EQ(d.num_marks, kMaxMarks);
  EXPECT_EQ(d.marks[0].num_points, kMaxMarkPoints);
}

TEST(LcmConvertTest, StatusesConvertUnitsIdsAndFlags) {
  vsgrasp_lcm::base_status_t b{};
  b.utime = 5;
  b.x_m = 1.5;
  b.v_m_s = 0.1;
  b.flags = vsgrasp_lcm::base_status_t::FLAG_MOTORS_ENABLED |
            vsgrasp_lcm::base_status_t::FLAG_BUMPER_REAR;
  BaseStatusInput base;
  char why[kReasonCapacity] = {};
  ASSERT_TRUE(BaseStatusFromLcm(b, &base, why));
  EXPECT_DOUBLE_EQ(base.x_cm, 150.0);
  EXPECT_DOUBLE_EQ(base.v_cm_s, 10.0);
  EXPECT_TRUE(base.motors_enabled);
  EXPECT_TRUE(base.bumper);
  EXPECT_FALSE(base.estopped);
  b.yaw_rad = std::nan("");
  EXPECT_FALSE(BaseStatusFromLcm(b, &base, why));
  EXPECT_DOUBLE_EQ(base.x_cm, 150.0);

  vsgrasp_lcm::arm_status_t a{};
  a.utime = 9;
  a.num_modules = 3;
  a.modules.resize(3);
  a.modules[0].module_id = 1;  // the held vertical joint: ignored
  a.modules[1].module_id = 4;
  a.modules[1].position_rad = 0.4;
  a.modules[1].state = 1;
  a.modules[1].error_code = 4;
  a.modules[2].module_id = 2;
  a.modules[2].position_rad = 0.2;
  ArmStatusInput arm;
  ASSERT_TRUE(ArmStatusFromLcm(a, &arm, why));
  EXPECT_TRUE(arm.modules[0].present);
  EXPECT_DOUBLE_EQ(arm.modules[0].position_rad, 0.2);
  EXPECT_FALSE(arm.modules[1].present);  // id 3 missing
  EXPECT_TRUE(arm.modules[2].present);
  EXPECT_EQ(arm.modules[2].error_code, 4);
  a.modules[2].velocity_rad_s = INFINITY;
  EXPECT_FALSE(ArmStatusFromLcm(a, &arm, why));

  vsgrasp_lcm::gripper_status_t g{};
  g.width_m = 0.05;
  g.object_detected = true;
  GripperStatusInput grip;
  ASSERT_TRUE(GripperStatusFromLcm(g, &grip, why));
  EXPECT_DOUBLE_EQ(grip.width_cm, 5.0);
  EXPECT_TRUE(grip.object_detected);
}

TEST(LcmConvertTest, TasksKeepTheirFullNameLengthForValidation) {
  vsgrasp_lcm::task_request_t t{};
  t.task_id = 3;
  t.action = vsgrasp_lcm::task_request_t::ACTION_FETCH;
  t.object_name = "Cuppa-too-long";
  t.object_serial = '1';
  t.deliver_x_m = 0.5;
  TaskInput task;
  TaskFromLcm(t, &task);
  EXPECT_TRUE(task.fresh);
  EXPECT_EQ(task.name_length, 14);
  EXPECT_DOUBLE_EQ(task.deliver_x_cm, 50.0);
  char why[kReasonCapacity];
  EXPECT_FALSE(ValidateTask(task, why));
  t.object_name = "Cu";
  TaskFromLcm(t, &task);
  EXPECT_TRUE(ValidateTask(task, why)) << why;
}

TEST(LcmConvertTest, CommandsAndStatusGoOutInSI) {
  vsgrasp_lcm::base_command_t b{};
  BaseCommandToLcm(BaseCommandOutput{BaseMode::kVelocity, 12.0, 0.3}, 10, 2, &b);
  EXPECT_DOUBLE_EQ(b.v_m_s, 0.12);
  EXPECT_DOUBLE_EQ(b.w_rad_s, 0.3);
  EXPECT_EQ(b.mode, vsgrasp_lcm::base_command_t::MODE_VELOCITY);
  std::array<ArmModuleCommandOutput, 3> arm{};
  arm[1].mode = ArmMode::kPositionRamp;
  arm[1].position_rad = 0.7;
  vsgrasp_lcm::arm_command_t a{};
  ArmCommandToLcm(arm, 10, 2, &a);
  ASSERT_EQ(a.num_modules, 3);
  EXPECT_EQ(a.modules[0].module_id, 2);
  EXPECT_EQ(a.modules[1].module_id, 3);
  EXPECT_EQ(a.modules[2].module_id, 4);
  EXPECT_EQ(a.modules[1].mode, vsgrasp_lcm::arm_module_command_t::MODE_POSITION_RAMP);
  EXPECT_DOUBLE_EQ(a.modules[1].position_rad, 0.7);
  vsgrasp_lcm::gripper_command_t g{};
  GripperCommandToLcm(GripperCommandOutput{true, GripperMode::kGrip, 3.0, 4.0, 60.0}, 1, 1, &g);
  EXPECT_DOUBLE_EQ(g.width_m, 0.03);
  EXPECT_DOUBLE_EQ(g.speed_m_s, 0.04);
  EXPECT_DOUBLE_EQ(g.force_n, 60.0);

  ServoStatusOutput s;
  s.phase = static_cast<std::int8_t>(Phase::kFailed);
  s.qdot << 0.1, 10.0, 0, 0.2, 0.3, 0.4;
  s.depth_estimate_cm = 31.0;
  s.cam_error_cm = 0.5;
  std::snprintf(s.failure_reason, kReasonCapacity, "arm module 3 error 4 (tracking)");
  LoopStats::Summary loop;
  loop.overruns = 2;
  servo_status_t msg{};
  ServoStatusToLcm(s, loop, 77, &msg);
  EXPECT_EQ(msg.phase_name, "FAILED");
  EXPECT_EQ(msg.failure_reason, "arm module 3 error 4 (tracking)");
  EXPECT_DOUBLE_EQ(msg.qdot[1], 0.1);  // d2 rate in m/s
  EXPECT_DOUBLE_EQ(msg.qdot[3], 0.2);
  EXPECT_DOUBLE_EQ(msg.depth_estimate_m, 0.31);
  EXPECT_DOUBLE_EQ(msg.cam_error_m, 0.005);
  EXPECT_EQ(msg.overruns, 2);
  EXPECT_FALSE(msg.has_goal);

  // The goal pose: cm to m, rotation to a unit quaternion (w, x, y, z).
  Transform goal = Transform::Identity();
  goal.linear() = RotX(0.3) * RotZ(-1.1);
  goal.translation() = Eigen::Vector3d(4.0, -6.0, -25.0);
  s.has_goal = true;
  s.mark_T_cam_goal = goal.matrix();
  ServoStatusToLcm(s, loop, 78, &msg);
  EXPECT_TRUE(msg.has_goal);
  EXPECT_DOUBLE_EQ(msg.mark_T_cam_goal.position_m[0], 0.04);
  EXPECT_DOUBLE_EQ(msg.mark_T_cam_goal.position_m[2], -0.25);
  const Eigen::Quaterniond q(
      msg.mark_T_cam_goal.orientation_wxyz[0], msg.mark_T_cam_goal.orientation_wxyz[1],
      msg.mark_T_cam_goal.orientation_wxyz[2], msg.mark_T_cam_goal.orientation_wxyz[3]);
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  EXPECT_LT((q.toRotationMatrix() - goal.linear()).norm(), 1e-12);
}

TEST(LcmConvertTest, LoopStatsPercentilesRateAndOverruns) {
  LoopStats stats;
  for (int i = 0; i < 100; ++i)
    stats.Record(0.01 * (i + 1), i == 99 ? 5.0 : 0.05, i == 99, 1000000 + i * 10000);
  const LoopStats::Summary s = stats.Summarize();
  EXPECT_EQ(s.cycles, 100);
  EXPECT_EQ(s.overruns, 1);
  EXPECT_NEAR(s.compute_ms_p50, 0.50, 1e-12);
  EXPECT_NEAR(s.compute_ms_p99, 0.99, 1e-12);
  EXPECT_NEAR(s.compute_ms_max, 1.00, 1e-12);
  EXPECT_NEAR(s.lateness_ms_max, 5.0, 1e-12);
  EXPECT_NEAR(s.lateness_ms_p99, 0.05, 1e-12);
  EXPECT_NEAR(s.rate_hz, 100.0, 1e-9);
  // The window slides: old samples leave it.
  for (int i = 0; i < 2 * LoopStats::kWindow; ++i)
    stats.Record(0.2, 0.0, false, 3000000 + i * 10000);
  EXPECT_NEAR(stats.Summarize().compute_ms_max, 0.2, 1e-12);
}

TEST(LcmConvertTest, CameraAndHandEyeFiles) {
  const std::string dir = ::testing::TempDir();
  const std::string yaml = dir + "/vsgrasp_camera.yaml";
  {
    cv::FileStorage fs(yaml, cv::FileStorage::WRITE);
    fs << "image_width" << 800 << "image_height" << 600;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 700, 0, 400, 0, 710, 300, 0, 0, 1);
  }
  const CameraIntrinsics K = CameraFromYamlFile(yaml);
  EXPECT_DOUBLE_EQ(K.fx, 700);
  EXPECT_DOUBLE_EQ(K.fy, 710);
  EXPECT_DOUBLE_EQ(K.cy, 300);
  EXPECT_EQ(K.width, 800);
  EXPECT_THROW(CameraFromYamlFile(dir + "/missing.yaml"), std::invalid_argument);

  const std::string json = dir + "/vsgrasp_handeye.json";
  std::ofstream(json)
      << R"({"ee_T_cam": {"rpy": [0.1, 0, 0], "p": [0, -6, -12]}, "method": "refined"})";
  const Transform T = EeTCamFromJsonFile(json);
  EXPECT_NEAR(T.translation().z(), -12.0, 1e-12);
  EXPECT_NEAR(RotationAngleBetween(T.linear(), RotX(0.1)), 0.0, 1e-12);
  std::ofstream(json) << R"({"rpy": [0, 0, 0], "p": [1, 2, 3]})";
  EXPECT_NEAR(EeTCamFromJsonFile(json).translation().y(), 2.0, 1e-12);
  std::ofstream(json) << R"({"ee_T_cam": {"p": [1, 2]}})";
  EXPECT_THROW(EeTCamFromJsonFile(json), std::invalid_argument);
  std::ofstream(json) << "not json";
  EXPECT_THROW(EeTCamFromJsonFile(json), std::invalid_argument);
}

}  // namespace
}  // namespace vsgrasp::controller_lcm
