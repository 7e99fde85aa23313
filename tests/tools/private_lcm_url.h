#pragma once

// An LCM udpm URL on a port of the test's own, for tests that run a tool as a
// child process (memq:// is in-process only): the first port from `base` +
// pid % 1000 on that no socket on this machine is bound to (/proc/net/udp and
// udp6), so two test runs, or a running system, never share the bus.

#include <unistd.h>

#include <set>
#include <string>

#include "common/runtime/udp_ports.h"

namespace vsgrasp::test {

/// `options` is the URL's query: images need LCM's larger receive buffer
/// ("ttl=0&recv_buf_size=4194304", docs/platform.md).
inline std::string PrivateUdpmUrl(int base = 41000, const std::string& options = "ttl=0") {
  const std::set<int> bound = runtime::BoundUdpPorts();
  int port = base + static_cast<int>(getpid() % 1000);
  while (bound.count(port)) ++port;
  return "udpm://239.255.76.67:" + std::to_string(port) + "?" + options;
}

}  // namespace vsgrasp::test
