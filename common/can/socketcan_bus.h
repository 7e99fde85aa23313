#pragma once

// CanBus on a Linux SocketCAN interface (can0, or slcan0 made by slcand): a raw
// socket, socket(PF_CAN, SOCK_RAW, CAN_RAW), bound to the interface by name. The bit
// rate is the interface's (`ip link set can0 type can bitrate 1000000`), not ours.
//
// Open throws CanBusError naming the interface and strerror(errno): creating the
// socket fails on a kernel without CAN support (as on the project's development and
// CI machines, docs/hardware.md §2), binding fails for an interface that does not
// exist. Send and Receive (poll, then one read of a struct can_frame) never throw.
// The bus owns the socket and closes it when destroyed.

#include <chrono>
#include <memory>
#include <string>

#include "common/can/can_bus.h"

namespace vsgrasp {

class SocketCanBus : public CanBus {
 public:
  /// Throws std::invalid_argument for an empty or overlong (>= IFNAMSIZ) name,
  /// CanBusError when the socket cannot be made or bound.
  static std::unique_ptr<SocketCanBus> Open(const std::string& interface);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  CanResult Send(const CanFrame& frame) override;
  CanResult Receive(CanFrame* frame, std::chrono::milliseconds timeout) override;
  std::string Describe() const override { return "socketcan:" + interface_; }

 private:
  SocketCanBus(int fd, std::string interface) : fd_(fd), interface_(std::move(interface)) {}
  int fd_;
  std::string interface_;
};

}  // namespace vsgrasp
