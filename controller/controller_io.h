#pragma once

// Plain input and output structs of ServoController::Step: what the shell
// (controller_process.cc) copies out of and into the LCM messages, in the math
// core's units (cm, rad, s; image areas in px^2, image points in px and
// normalized coordinates). Fixed-size: no heap, so Step never allocates.
//
// Capacities (documented caps; the shell drops and counts what exceeds them):
//   kMaxMarks       marks per detection frame,
//   kMaxMarkPoints  identified points per mark (QR corners, finder centres and
//                   as many module-grid points as fit; docs/method.md §4.2 needs >= 4).

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace vsgrasp {

inline constexpr int kMaxMarks = 8;
inline constexpr int kMaxMarkPoints = 96;
/// Object names are two letters; the buffer holds that plus room to detect a
/// longer (malformed) name without truncating it to a valid one.
inline constexpr int kNameCapacity = 8;
inline constexpr int kReasonCapacity = 160;

/// One identified point of a mark (mark_point_t).
struct MarkPointInput {
  std::int32_t id = -1;
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  ///< K^-1 applied
  Eigen::Vector2d mark_mm = Eigen::Vector2d::Zero();     ///< on the print; (0,0) unknown
};

/// The decoded payload fields the controller uses (payload_t).
struct PayloadInput {
  bool valid = false;
  char name[3] = {0, 0, 0};
  char serial = 0;
  int length_cm = 0;
  int width_cm = 0;
  int height_cm = 0;
  char force = 0;            ///< H L M S T
  char position = 0;         ///< u m b
  char orientation = 0;      ///< a f b l r
  double diameter_mm = 0.0;  ///< 0 when the payload has no v1 diameter
};

/// One mark of a detection frame (mark_detection_t).
struct MarkInput {
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d center_normalized = Eigen::Vector2d::Zero();
  double m00_px = 0.0;
  /// Minor over major semi-axis of the outer ellipse: ~cos of the angle the
  /// ring is seen at off its normal (1 face-on, the default when unknown).
  double axis_ratio = 1.0;
  std::int32_t flags = 0;
  bool code_failed = false;  ///< a code was seen but not decoded
  PayloadInput payload;
  int num_points = 0;
  std::array<MarkPointInput, kMaxMarkPoints> points{};
};

/// The newest MARK_DETECTIONS frame.
struct DetectionsInput {
  /// Capture time of the frame (image_t.utime), -1 before the first frame.
  std::int64_t image_utime = -1;
  std::int64_t image_seq = -1;
  int num_marks = 0;
  std::array<MarkInput, kMaxMarks> marks{};
};

/// BASE_STATUS, in cm and rad. utime < 0: none received yet.
struct BaseStatusInput {
  std::int64_t utime = -1;
  double x_cm = 0.0;
  double y_cm = 0.0;
  double yaw_rad = 0.0;
  double v_cm_s = 0.0;
  double w_rad_s = 0.0;
  bool motors_enabled = false;
  bool estopped = false;  ///< the driver latched an e-stop (cleared by ENABLE)
  bool motor_fault = false;
  bool bumper = false;       ///< either bumper in contact
  bool bumper_rear = false;  ///< the rear one (behind the turning centre)
};

/// One controlled arm module (arm_module_status_t); index 0..2 = theta4..6.
struct ArmModuleInput {
  bool present = false;
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  std::int32_t state = 0;  ///< M5 state word (arm_module_status_t.STATE_*)
  std::int32_t error_code = 0;
};

struct ArmStatusInput {
  std::int64_t utime = -1;
  std::array<ArmModuleInput, 3> modules{};
};

struct GripperStatusInput {
  std::int64_t utime = -1;
  double width_cm = 0.0;
  double velocity_cm_s = 0.0;
  double force_n = 0.0;
  std::int32_t state = 0;
  std::int32_t error_code = 0;
  bool object_detected = false;
};

enum class TaskAction : std::int8_t { kNone = 0, kFetch = 1, kCancel = 2 };

/// A TASK_REQUEST, presented to Step exactly once (fresh = true on that cycle).
struct TaskInput {
  bool fresh = false;
  std::int64_t task_id = 0;
  std::int8_t action = 0;  ///< raw task_request_t.action (validated by Step)
  char name[kNameCapacity] = {};
  int name_length = 0;  ///< the name's full length, also when it did not fit
  std::int8_t serial = 0;
  double deliver_x_cm = 0.0;
  double deliver_y_cm = 0.0;
  double deliver_yaw_rad = 0.0;
};

struct EstopInput {
  bool engaged = false;
};

struct ControllerInputs {
  std::int64_t now_utime = 0;
  DetectionsInput detections;
  BaseStatusInput base;
  ArmStatusInput arm;
  GripperStatusInput gripper;
  TaskInput task;
  EstopInput estop;
};

// ---------------------------------------------------------------------------

enum class BaseMode : std::int8_t { kVelocity = 0, kStop = 1, kEnable = 2 };

struct BaseCommandOutput {
  BaseMode mode = BaseMode::kStop;
  double v_cm_s = 0.0;
  double w_rad_s = 0.0;
};

/// Values are arm_module_command_t.MODE_*.
enum class ArmMode : std::int8_t {
  kNone = -1,
  kReset = 0,
  kHome = 1,
  kHalt = 2,
  kPositionRamp = 4,
  kVelocity = 7,
};

struct ArmModuleCommandOutput {
  ArmMode mode = ArmMode::kVelocity;
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double max_velocity_rad_s = 0.0;
  double max_acceleration_rad_s2 = 0.0;
};

/// Values are gripper_command_t.MODE_*.
enum class GripperMode : std::int8_t { kHalt = 0, kMove = 1, kGrip = 2, kReset = 3, kHome = 4 };

struct GripperCommandOutput {
  /// false: send nothing new this cycle (the shell repeats the last at 10 Hz).
  bool active = false;
  GripperMode mode = GripperMode::kHalt;
  double width_cm = 0.0;
  double speed_cm_s = 0.0;
  double force_n = 0.0;
};

/// The controller's part of servo_status_t (the shell adds the loop timing).
struct ServoStatusOutput {
  std::int64_t task_id = 0;
  std::int8_t phase = 0;  ///< Phase as its protocol value
  Eigen::Vector2d e1 = Eigen::Vector2d::Zero();
  double e2_px = 0.0;
  double m00_px = 0.0;
  double m00_goal_px = 0.0;
  double depth_estimate_cm = 0.0;
  double detection_age_ms = 0.0;
  /// Commanded generalized rates: theta1 rad/s, d2 cm/s, theta3..6 rad/s.
  Eigen::Matrix<double, 6, 1> qdot = Eigen::Matrix<double, 6, 1>::Zero();
  /// The controller's own estimate of the camera's error to c* at the
  /// pre-grasp (from the verification snapshot; -1 until measured).
  double cam_error_cm = -1.0;
  double cam_error_rad = -1.0;
  /// The goal of the look-and-move: the desired camera pose {c*} in the mark's
  /// frame {m} (desired_grasp.h: x right, y down as printed, z into the
  /// label), translation in cm; has_goal once the mark is identified (and
  /// never with a taught image, whose c* is not a pose).
  bool has_goal = false;
  Eigen::Matrix4d mark_T_cam_goal = Eigen::Matrix4d::Identity();
  int search_attempts = 0;
  /// The track odometry's measured yaw scale (true / odometric turn; 1 until
  /// SEARCH's survey turn measured it).
  double odom_yaw_scale = 1.0;
  char failure_reason[kReasonCapacity] = {};
  /// Non-finite values replaced by 0 at the output, since start.
  std::int64_t sanitized = 0;
  /// Why motion is held this cycle ("" if it is not): stale detection, stale
  /// status, e-stop.
  const char* hold_reason = "";
};

struct ControllerOutputs {
  BaseCommandOutput base;
  std::array<ArmModuleCommandOutput, 3> arm{};
  GripperCommandOutput gripper;
  ServoStatusOutput status;
};

}  // namespace vsgrasp
