#pragma once

// Channel names of the vsgrasp LCM protocol, in one place so no process spells
// one differently. lcmtypes/README.md documents type, publisher, rate and units
// of each.

namespace vsgrasp::channels {

inline constexpr char kCameraImage[] = "CAMERA_IMAGE";
inline constexpr char kCameraInfo[] = "CAMERA_INFO";
inline constexpr char kMarkDetections[] = "MARK_DETECTIONS";
inline constexpr char kBaseCommand[] = "BASE_COMMAND";
inline constexpr char kBaseStatus[] = "BASE_STATUS";
inline constexpr char kArmCommand[] = "ARM_COMMAND";
inline constexpr char kArmStatus[] = "ARM_STATUS";
inline constexpr char kGripperCommand[] = "GRIPPER_COMMAND";
inline constexpr char kGripperStatus[] = "GRIPPER_STATUS";
inline constexpr char kTaskRequest[] = "TASK_REQUEST";
inline constexpr char kServoStatus[] = "SERVO_STATUS";
inline constexpr char kEstop[] = "ESTOP";
inline constexpr char kSimClock[] = "SIM_CLOCK";
inline constexpr char kSimClockAck[] = "SIM_CLOCK_ACK";
inline constexpr char kSimGroundTruth[] = "SIM_GROUND_TRUTH";
/// Heartbeats go to kHeartbeatPrefix + process name, e.g. "HEARTBEAT_SIM".
inline constexpr char kHeartbeatPrefix[] = "HEARTBEAT_";

/// The default LCM URL: UDP multicast on loopback (ttl=0) with a 4 MiB receive
/// buffer, without which most 921,600-byte images are dropped (PLATFORM.md).
inline constexpr char kDefaultLcmUrl[] = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";

}  // namespace vsgrasp::channels
