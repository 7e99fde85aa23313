#pragma once

// The controller process's pieces that touch the protocol (lcmtypes/README.md):
// message <-> plain-struct conversion (SI on the wire, cm in the controller),
// the loop statistics published in servo_status_t, and the --camera and
// --handeye files. The loop (controller_process.h) uses them; they are tested
// on their own in tests/controller/lcm_convert_test.cc.
//
// Conversions that read a message validate it first: a message with a
// non-finite value or an impossible size is rejected whole (the function
// returns false and writes a one-line reason) and the caller keeps its last
// state, as the protocol asks of every receiver.

#include <array>
#include <cstdint>
#include <string>

#include "controller/controller_io.h"
#include "controller/desired_grasp.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/camera_info_t.hpp"
#include "vsgrasp_lcm/estop_t.hpp"
#include "vsgrasp_lcm/gripper_command_t.hpp"
#include "vsgrasp_lcm/gripper_status_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp::controller_lcm {

inline constexpr double kCmPerM = 100.0;
/// M5 ids of theta4, theta5, theta6 (arm_module_command_t).
inline constexpr std::array<int, 3> kArmModuleIds = {2, 3, 4};

/// Reason buffers are kReasonCapacity chars.
bool DetectionsFromLcm(const vsgrasp_lcm::mark_detections_t& msg, const CameraIntrinsics& K,
                       DetectionsInput* out, char* why);
bool BaseStatusFromLcm(const vsgrasp_lcm::base_status_t& msg, BaseStatusInput* out, char* why);
/// Modules other than ids 2, 3, 4 are ignored; a controlled module missing
/// from the message is marked not present.
bool ArmStatusFromLcm(const vsgrasp_lcm::arm_status_t& msg, ArmStatusInput* out, char* why);
bool GripperStatusFromLcm(const vsgrasp_lcm::gripper_status_t& msg, GripperStatusInput* out,
                          char* why);
/// Copies the request; its content is validated by the controller (ValidateTask),
/// which answers on SERVO_STATUS rather than dropping it.
void TaskFromLcm(const vsgrasp_lcm::task_request_t& msg, TaskInput* out);
void EstopFromLcm(const vsgrasp_lcm::estop_t& msg, EstopInput* out);
/// K from CAMERA_INFO; false for a non-finite or non-positive focal length.
bool CameraFromLcm(const vsgrasp_lcm::camera_info_t& msg, CameraIntrinsics* out, char* why);

void BaseCommandToLcm(const BaseCommandOutput& cmd, std::int64_t utime, std::int64_t seq,
                      vsgrasp_lcm::base_command_t* msg);
/// Fills msg->modules (resized to 3 once; reuse msg to avoid reallocating).
void ArmCommandToLcm(const std::array<ArmModuleCommandOutput, 3>& cmd, std::int64_t utime,
                     std::int64_t seq, vsgrasp_lcm::arm_command_t* msg);
void GripperCommandToLcm(const GripperCommandOutput& cmd, std::int64_t utime, std::int64_t seq,
                         vsgrasp_lcm::gripper_command_t* msg);

/// Loop timing over a sliding window of the last kWindow cycles (one second at
/// 100 Hz), fixed-size so recording and summarizing never allocate.
class LoopStats {
 public:
  static constexpr int kWindow = 128;
  void Record(double compute_ms, double lateness_ms, bool overrun, std::int64_t utime);
  struct Summary {
    double rate_hz = 0.0;
    double compute_ms_p50 = 0.0, compute_ms_p99 = 0.0, compute_ms_max = 0.0;
    double lateness_ms_p99 = 0.0, lateness_ms_max = 0.0;
    std::int64_t cycles = 0;
    std::int64_t overruns = 0;
  };
  Summary Summarize() const;

 private:
  std::array<double, kWindow> compute_{};
  std::array<double, kWindow> lateness_{};
  std::array<std::int64_t, kWindow> utime_{};
  int count_ = 0;  // filled entries, <= kWindow
  int next_ = 0;
  std::int64_t cycles_ = 0;
  std::int64_t overruns_ = 0;
};

/// servo_status_t from the controller's status and the loop statistics.
/// Assigns the strings in place (reserve msg->failure_reason once to keep
/// them off the heap).
void ServoStatusToLcm(const ServoStatusOutput& status, const LoopStats::Summary& loop,
                      std::int64_t utime, vsgrasp_lcm::servo_status_t* msg);

/// --camera FILE: OpenCV YAML/XML as written by cv::FileStorage (calibrateCamera
/// tools): a 3x3 "camera_matrix" (or "K"), and "image_width"/"image_height"
/// if present (else 640 x 480). Throws std::invalid_argument with the file and
/// the problem.
CameraIntrinsics CameraFromYamlFile(const std::string& path);

/// --handeye FILE: the JSON vsgrasp-handeye prints ({"ee_T_cam": POSE, ...}) or
/// a bare POSE ({"rpy": [..], "p": [..]} or {"T": 4x4}); cm and rad. Throws
/// std::invalid_argument with the file and the problem.
Transform EeTCamFromJsonFile(const std::string& path);

}  // namespace vsgrasp::controller_lcm
