#pragma once

// The controller process's inputs: every subscribed channel decoded into the
// plain structs the controller steps on (ControllerInputs), malformed messages
// rejected (logged, rate-limited, counted in the heartbeat's errors) with the
// last good value kept. Internal to the process (controller_process.cc).

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "common/runtime/runtime.h"
#include "controller/controller_io.h"
#include "controller/desired_grasp.h"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/camera_info_t.hpp"
#include "vsgrasp_lcm/estop_t.hpp"
#include "vsgrasp_lcm/gripper_status_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp::controller_process {

/// Receives every input channel into the plain structs; rejects malformed ones.
class Inputs {
 public:
  /// Rejections are counted on `hb`; CAMERA_INFO replaces `*K`, with which the
  /// detections are normalized.
  Inputs(runtime::HeartbeatPublisher* hb, CameraIntrinsics* K) : hb_(hb), K_(K) {}
  void Subscribe(lcm::LCM* lcm);
  /// Every channel the process subscribes to: the above and runtime::Clock's.
  static std::vector<std::string> Channels();

  ControllerInputs in;
  /// The newest accepted MARK_DETECTIONS: LCM's receive stamp (its receive
  /// thread read the datagram) and when this process decoded it, wall clock.
  std::int64_t detection_recv_utime = 0, detection_handled_utime = 0;

 private:
  void Reject(const char* why);
  void OnDetections(const lcm::ReceiveBuffer* rbuf, const std::string&,
                    const vsgrasp_lcm::mark_detections_t* m);
  void OnBase(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::base_status_t* m);
  void OnArm(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::arm_status_t* m);
  void OnGripper(const lcm::ReceiveBuffer*, const std::string&,
                 const vsgrasp_lcm::gripper_status_t* m);
  void OnTask(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::task_request_t* m);
  void OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* m);
  void OnCameraInfo(const lcm::ReceiveBuffer*, const std::string&,
                    const vsgrasp_lcm::camera_info_t* m);

  runtime::HeartbeatPublisher* hb_;
  CameraIntrinsics* K_;
  char why_[kReasonCapacity] = {};
};

}  // namespace vsgrasp::controller_process
