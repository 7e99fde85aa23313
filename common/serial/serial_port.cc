#include "common/serial/serial_port.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>
#include <utility>

namespace vsgrasp {
namespace {

struct BaudEntry {
  int baud;
  speed_t speed;
};

// The rates termios names on Linux. Others would need the BOTHER ioctl; no device
// the project drives needs one.
constexpr BaudEntry kBauds[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
    {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
    {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
    {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
    {4000000, B4000000},
};

bool SpeedFor(int baud, speed_t* speed) {
  for (const BaudEntry& e : kBauds) {
    if (e.baud == baud) {
      *speed = e.speed;
      return true;
    }
  }
  return false;
}

std::string SupportedList() {
  std::string s;
  for (const BaudEntry& e : kBauds) s += (s.empty() ? "" : " ") + std::to_string(e.baud);
  return s;
}

[[noreturn]] void ThrowErrno(const std::string& path, const char* what, int error_number) {
  throw SerialError(path + ": " + what + ": " + std::strerror(error_number), error_number);
}

}  // namespace

bool SerialBaudSupported(int baud) {
  speed_t unused;
  return SpeedFor(baud, &unused);
}

SerialPort SerialPort::Open(const std::string& path, int baud) {
  speed_t speed;
  if (!SpeedFor(baud, &speed)) {
    throw std::invalid_argument("serial port " + path + ": unsupported baud rate " +
                                std::to_string(baud) + " (supported: " + SupportedList() + ")");
  }
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) ThrowErrno(path, "cannot open", errno);
  SerialPort port(fd, path);  // closes fd if configuring throws
  termios tio;
  if (::tcgetattr(fd, &tio) != 0) ThrowErrno(path, "not a terminal (tcgetattr)", errno);
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 1;  // with O_NONBLOCK: an empty read is EAGAIN, and poll() waits
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) {
    ThrowErrno(path, "cannot set the baud rate", errno);
  }
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) ThrowErrno(path, "cannot configure (tcsetattr)", errno);
  ::tcflush(fd, TCIOFLUSH);  // drop what arrived before we were listening
  return port;
}

SerialPort SerialPort::Adopt(int fd, const std::string& name) {
  if (fd < 0) throw SerialError(name + ": invalid descriptor", EBADF);
  SerialPort port(fd, name);
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) {
    ThrowErrno(name, "cannot make non-blocking", errno);
  }
  return port;
}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
  }
  return *this;
}

SerialPort::~SerialPort() { Close(); }

void SerialPort::Close() {
  if (fd_ >= 0) ::close(fd_);  // not retried on EINTR: Linux has closed it anyway
  fd_ = -1;
}

size_t SerialPort::Read(uint8_t* data, size_t size, std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw SerialError(path_ + ": read on a closed port", EBADF);
  if (size == 0) return 0;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const ssize_t n = ::read(fd_, data, size);
    if (n > 0) return static_cast<size_t>(n);
    // n == 0 is "nothing yet" on a terminal whose VMIN is 0 (not an end of file, as on
    // a pipe); a hang-up shows as EIO (a pty whose other end closed) or POLLHUP below.
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EIO) throw SerialError(path_ + ": hung up: " + std::strerror(EIO), EIO);
      if (errno != EAGAIN && errno != EWOULDBLOCK) ThrowErrno(path_, "read failed", errno);
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return 0;
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno != EINTR) ThrowErrno(path_, "poll failed", errno);
    if (r == 0) return 0;
    // The read just found nothing, so a hang-up flag means no more input will come
    // (a hung-up tty also reports POLLIN, for the read that returns 0).
    if (r > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL))) {
      throw SerialError(path_ + ": hung up (poll reports no more input)", 0);
    }
  }
}

void SerialPort::Write(const uint8_t* data, size_t size) {
  if (fd_ < 0) throw SerialError(path_ + ": write on a closed port", EBADF);
  size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, data + done, size - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) ThrowErrno(path_, "write failed", errno);
    pollfd p{fd_, POLLOUT, 0};
    const int r = ::poll(&p, 1, 1000);
    if (r < 0 && errno != EINTR) ThrowErrno(path_, "poll failed", errno);
    if (r == 0) {
      throw SerialError(path_ + ": write stalled for 1 s (" + std::to_string(size - done) + " of " +
                            std::to_string(size) + " bytes not written)",
                        EAGAIN);
    }
    if (p.revents & (POLLERR | POLLHUP)) {
      throw SerialError(path_ + ": hung up while writing", EIO);
    }
  }
}

}  // namespace vsgrasp
