#include "controller/process_inputs.h"

#include <cstdio>

#include "controller/lcm_convert.h"
#include "lcmtypes/channels.h"

namespace vsgrasp::controller_process {

using namespace controller_lcm;
namespace ch = channels;

void Inputs::Subscribe(lcm::LCM* lcm) {
  lcm->subscribe(ch::kMarkDetections, &Inputs::OnDetections, this);
  lcm->subscribe(ch::kBaseStatus, &Inputs::OnBase, this);
  lcm->subscribe(ch::kArmStatus, &Inputs::OnArm, this);
  lcm->subscribe(ch::kGripperStatus, &Inputs::OnGripper, this);
  lcm->subscribe(ch::kTaskRequest, &Inputs::OnTask, this);
  lcm->subscribe(ch::kEstop, &Inputs::OnEstop, this);
  lcm->subscribe(ch::kCameraInfo, &Inputs::OnCameraInfo, this);
}

std::vector<std::string> Inputs::Channels() {
  return {ch::kMarkDetections, ch::kBaseStatus, ch::kArmStatus,  ch::kGripperStatus,
          ch::kTaskRequest,    ch::kEstop,      ch::kCameraInfo, ch::kSimClock};
}

void Inputs::Reject(const char* why) {
  hb_->CountError();
  // Log the first few and then every 100th, so a flood cannot stall the loop.
  if (hb_->errors() <= 5 || hb_->errors() % 100 == 0)
    std::fprintf(stderr, "vsgrasp-controller: rejected (%lld so far): %s\n",
                 static_cast<long long>(hb_->errors()), why);
}

void Inputs::OnDetections(const lcm::ReceiveBuffer* rbuf, const std::string&,
                          const vsgrasp_lcm::mark_detections_t* m) {
  if (!DetectionsFromLcm(*m, *K_, &in.detections, why_)) {
    Reject(why_);
    return;
  }
  detection_handled_utime = runtime::WallUtime();
  // LCM stamps with gettimeofday, the wall clock; a missing or future stamp
  // (impossible on udpm) falls back to the handling time.
  detection_recv_utime = rbuf->recv_utime > 0 && rbuf->recv_utime <= detection_handled_utime
                             ? rbuf->recv_utime
                             : detection_handled_utime;
}

void Inputs::OnBase(const lcm::ReceiveBuffer*, const std::string&,
                    const vsgrasp_lcm::base_status_t* m) {
  if (!BaseStatusFromLcm(*m, &in.base, why_)) Reject(why_);
}

void Inputs::OnArm(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::arm_status_t* m) {
  if (!ArmStatusFromLcm(*m, &in.arm, why_)) Reject(why_);
}

void Inputs::OnGripper(const lcm::ReceiveBuffer*, const std::string&,
                       const vsgrasp_lcm::gripper_status_t* m) {
  if (!GripperStatusFromLcm(*m, &in.gripper, why_)) Reject(why_);
}

void Inputs::OnTask(const lcm::ReceiveBuffer*, const std::string&,
                    const vsgrasp_lcm::task_request_t* m) {
  TaskFromLcm(*m, &in.task);  // validated by the controller, answered on SERVO_STATUS
}

void Inputs::OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* m) {
  EstopFromLcm(*m, &in.estop);
  std::fprintf(stderr, "vsgrasp-controller: e-stop %s by '%s': %s\n",
               m->engaged ? "ENGAGED" : "released", m->source.c_str(), m->reason.c_str());
}

void Inputs::OnCameraInfo(const lcm::ReceiveBuffer*, const std::string&,
                          const vsgrasp_lcm::camera_info_t* m) {
  if (!CameraFromLcm(*m, K_, why_)) Reject(why_);
}

}  // namespace vsgrasp::controller_process
