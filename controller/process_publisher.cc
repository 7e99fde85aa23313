#include "controller/process_publisher.h"

#include <sched.h>

#include <cstdio>

#include "lcmtypes/channels.h"

namespace vsgrasp::controller_process {

namespace ch = channels;

Publisher::Publisher(lcm::LCM* lcm, lcm::LCM* send_lcm, bool threaded,
                     const std::string& heartbeat_channel)
    : lcm_(lcm), buffer_(1 << 16) {
  names_[kBase] = ch::kBaseCommand;
  names_[kArm] = ch::kArmCommand;
  names_[kGripper] = ch::kGripperCommand;
  names_[kStatus] = ch::kServoStatus;
  names_[kHeartbeat] = heartbeat_channel;
  if (!threaded) return;
  runtime::PublishQueue::Options o;
  // 5 messages a cycle at most: 64 slots ride out 120 ms of a starved sender
  // at 100 Hz before a channel's older messages give way to its newest.
  o.slots = 64;
  o.slot_bytes = 4096;  // servo_status_t with a full reason: under 600 bytes
  o.log_name = "vsgrasp-controller";
  queue_ = std::make_unique<runtime::PublishQueue>(send_lcm != nullptr ? send_lcm : lcm, o);
  for (int c = 0; c < kChannels; ++c) ids_[c] = queue_->AddChannel(names_[c]);
}

void Publisher::Start() {
  if (queue_ == nullptr) return;
  queue_->Start();
}

void Publisher::Close() {
  if (queue_ != nullptr) queue_->Close();
}

void Publisher::Report(ControllerRunSummary* s) const {
  if (queue_ == nullptr) return;
  s->sender = queue_->counters();
  s->sender_policy = queue_->sender_policy();
  s->sender_priority = queue_->sender_priority();
}

std::string Publisher::Describe() const {
  if (queue_ == nullptr) return "";
  const runtime::PublishQueue::Counters k = queue_->counters();
  char line[256];
  std::snprintf(line, sizeof(line),
                "; sender thread (%s %d): %lld sent, %lld failed, %lld held (queue full), %lld "
                "superseded, %lld too large",
                queue_->sender_policy() == SCHED_FIFO ? "SCHED_FIFO" : "normal",
                queue_->sender_priority(), static_cast<long long>(k.published),
                static_cast<long long>(k.failed), static_cast<long long>(k.held),
                static_cast<long long>(k.superseded), static_cast<long long>(k.too_large));
  return line;
}

}  // namespace vsgrasp::controller_process
