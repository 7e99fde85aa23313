#include "common/serial/pseudo_terminal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>

#include <cstring>

namespace vsgrasp {
namespace {

[[noreturn]] void ThrowErrno(const char* what, int error_number) {
  throw SerialError(std::string("pseudo-terminal: ") + what + ": " + std::strerror(error_number),
                    error_number);
}

void MakeRaw(int fd, const char* which) {
  termios tio;
  if (::tcgetattr(fd, &tio) != 0) ThrowErrno(which, errno);
  ::cfmakeraw(&tio);
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) ThrowErrno(which, errno);
}

}  // namespace

PseudoTerminal PseudoTerminal::Open() {
  const int master_fd = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_fd < 0) ThrowErrno("posix_openpt", errno);
  SerialPort master = SerialPort::Adopt(master_fd, "pty master");
  if (::grantpt(master_fd) != 0) ThrowErrno("grantpt", errno);
  if (::unlockpt(master_fd) != 0) ThrowErrno("unlockpt", errno);
  char name[128];
  if (::ptsname_r(master_fd, name, sizeof(name)) != 0) ThrowErrno("ptsname", errno);
  const std::string slave_path = name;
  const int slave_fd = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_fd < 0) ThrowErrno(("open " + slave_path).c_str(), errno);
  SerialPort slave = SerialPort::Adopt(slave_fd, slave_path);
  MakeRaw(slave_fd, "raw mode on the slave");
  MakeRaw(master_fd, "raw mode on the master");
  return PseudoTerminal(std::move(master), std::move(slave), slave_path);
}

}  // namespace vsgrasp
