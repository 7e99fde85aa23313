#include "simulator/hil_port.h"

#include <errno.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>

namespace vsgrasp::sim {
namespace {

std::string Errno() { return std::strerror(errno); }

// Makes `link` a symlink to `target`, replacing only a stale symlink.
void MakeLink(const std::string& link, const std::string& target, const std::string& what) {
  struct stat st {};
  if (::lstat(link.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) {
      throw HilPortError(what + ": '" + link +
                         "' exists and is not a symlink; refusing to replace it (remove it, or "
                         "give another path)");
    }
    struct stat target_st {};
    if (::stat(link.c_str(), &target_st) == 0) {
      throw HilPortError(what + ": '" + link +
                         "' is a symlink to a device that exists (another simulator's?); "
                         "refusing to replace it");
    }
    if (::unlink(link.c_str()) != 0)
      throw HilPortError(what + ": cannot remove the stale symlink '" + link + "': " + Errno());
  } else if (errno != ENOENT) {
    throw HilPortError(what + ": cannot check '" + link + "': " + Errno());
  }
  if (::symlink(target.c_str(), link.c_str()) != 0)
    throw HilPortError(what + ": cannot create the symlink '" + link + "': " + Errno());
}

}  // namespace

HilPort::HilPort(const std::string& link_path, const std::string& what)
    : link_path_(link_path), what_(what), pty_(PseudoTerminal::Open()) {
  MakeLink(link_path_, pty_.slave_path(), what_);
}

HilPort::~HilPort() {
  char target[4096];
  const ssize_t n = ::readlink(link_path_.c_str(), target, sizeof target - 1);
  if (n > 0 && std::string(target, static_cast<size_t>(n)) == pty_.slave_path())
    ::unlink(link_path_.c_str());
}

size_t HilPort::ReadAvailable(uint8_t* data, size_t size) {
  const ssize_t n = ::read(pty_.master().fd(), data, size);
  if (n > 0) return static_cast<size_t>(n);
  // EAGAIN: nothing waiting. The slave is held open (PseudoTerminal), so the master
  // never sees a hang-up; any other error is the machine's, and fatal.
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != EIO)
    throw HilPortError(what_ + ": reading the pseudo-terminal failed: " + Errno());
  return 0;
}

void HilPort::WriteOrDrop(const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(pty_.master().fd(), bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)
      throw HilPortError(what_ + ": writing the pseudo-terminal failed: " + Errno());
    break;  // full: nobody reads
  }
  dropped_bytes_ += static_cast<int64_t>(bytes.size() - done);
}

}  // namespace vsgrasp::sim
