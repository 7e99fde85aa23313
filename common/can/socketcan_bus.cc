#include "common/can/socketcan_bus.h"

#include <errno.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

#include "common/can/socketcan_frame.h"

namespace vsgrasp {
namespace {

std::string Errno(const std::string& interface, const char* what, int error_number) {
  return "socketcan " + interface + ": " + what + ": " + std::strerror(error_number);
}

}  // namespace

std::unique_ptr<SocketCanBus> SocketCanBus::Open(const std::string& interface) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    throw std::invalid_argument("socketcan: interface name \"" + interface + "\" must be 1 to " +
                                std::to_string(IFNAMSIZ - 1) + " characters");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    throw CanBusError(Errno(interface, "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed", e) +
                      (e == EAFNOSUPPORT ? " (this kernel has no CAN support)" : ""));
  }
  std::unique_ptr<SocketCanBus> bus(new SocketCanBus(fd, interface));
  const unsigned index = ::if_nametoindex(interface.c_str());
  if (index == 0) throw CanBusError(Errno(interface, "no such network interface", errno));
  sockaddr_can address;
  std::memset(&address, 0, sizeof(address));
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    throw CanBusError(Errno(interface, "bind failed", errno));
  }
  return bus;
}

SocketCanBus::~SocketCanBus() { ::close(fd_); }

CanResult SocketCanBus::Send(const CanFrame& frame) {
  if (!IsValidCanFrame(frame)) return CanResult::Error("socketcan: invalid frame (id or dlc)");
  const struct can_frame out = ToSocketCanFrame(frame);
  for (;;) {
    const ssize_t n = ::write(fd_, &out, sizeof(out));
    if (n == static_cast<ssize_t>(sizeof(out))) return CanResult::Ok();
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == ENOBUFS)) {
      return CanResult::Error(Errno(interface_,
                                    "transmit queue full (is the bus up, "
                                    "is anything acknowledging?)",
                                    errno));
    }
    return CanResult::Error(n < 0 ? Errno(interface_, "write failed", errno)
                                  : "socketcan " + interface_ + ": short write");
  }
}

CanResult SocketCanBus::Receive(CanFrame* frame, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    struct can_frame in;
    const ssize_t n = ::read(fd_, &in, sizeof(in));
    if (n == static_cast<ssize_t>(sizeof(in))) {
      const SocketCanFrameError e = FromSocketCanFrame(in, frame);
      if (e == SocketCanFrameError::kNone) return CanResult::Ok();
      return CanResult::Error("socketcan " + interface_ + ": " + SocketCanFrameErrorName(e));
    }
    if (n >= 0) return CanResult::Error("socketcan " + interface_ + ": short read");
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      return CanResult::Error(Errno(interface_, "read failed", errno));
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return CanResult::Timeout();
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno != EINTR) return CanResult::Error(Errno(interface_, "poll failed", errno));
    if (r == 0) return CanResult::Timeout();
  }
}

}  // namespace vsgrasp
