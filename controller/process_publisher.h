#pragma once

// What the controller process's cycle sends, and how. Wall clock: through a
// runtime::PublishQueue to its sender thread, which publishes on `send_lcm`
// (vsgrasp-controller's is publish-only: no receive socket), so the cycle
// makes no system call to send. Simulated clock: encoded into a preallocated
// buffer and published at once on the process's lcm::LCM, the socket
// SIM_CLOCK_ACK leaves on, so commands precede the tick's ack. Internal to the
// process (controller_process.cc).

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "common/runtime/publish_queue.h"
#include "controller/controller_process.h"

namespace vsgrasp::controller_process {

class Publisher {
 public:
  enum Channel { kBase, kArm, kGripper, kStatus, kHeartbeat, kChannels };

  /// `threaded`: through the sender thread (on `send_lcm`, or `lcm` when
  /// nullptr); else at once on `lcm`.
  Publisher(lcm::LCM* lcm, lcm::LCM* send_lcm, bool threaded, const std::string& heartbeat_channel);
  /// Starts the sender, after the process took its real-time priority (the
  /// sender runs one below it).
  void Start();
  template <typename Msg>
  void Publish(Channel c, const Msg& msg) {
    if (queue_ != nullptr) {
      queue_->Publish(ids_[c], msg);  // false: larger than a slot, counted in too_large
      return;
    }
    const int n = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    if (n > 0) lcm_->publish(names_[c], buffer_.data(), static_cast<unsigned>(n));
  }
  /// Sends what is queued and stops the sender (at exit).
  void Close();
  /// The sender's figures and scheduling (policy -1 on the simulated clock).
  void Report(ControllerRunSummary* s) const;
  /// For the exit line: "" on the simulated clock.
  std::string Describe() const;

 private:
  lcm::LCM* lcm_;
  std::vector<std::uint8_t> buffer_;
  std::string names_[kChannels];
  std::unique_ptr<runtime::PublishQueue> queue_;
  int ids_[kChannels] = {};
};

}  // namespace vsgrasp::controller_process
