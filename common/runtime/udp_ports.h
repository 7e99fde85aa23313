#pragma once

// Which UDP ports are taken on this machine, so that a program (an episode, a
// campaign's job, a test) can put its LCM udpm bus on a port of its own: on
// Linux a udpm socket hears every group on its port, so the port, not the
// group address, is what keeps two buses apart.

#include <set>
#include <string>

namespace vsgrasp::runtime {

/// The local ports of the sockets listed in the text of a /proc/net/udp (or
/// udp6) table: "sl local_address:port ..." in hex, after a header line.
/// Malformed lines are skipped.
std::set<int> PortsOfProcNetUdp(const std::string& table_text);

/// The UDP ports some socket on this machine is bound to (/proc/net/udp and
/// /proc/net/udp6; empty when neither is readable). Every member of an LCM
/// udpm bus binds the bus's port, so a port in this set is somebody's bus.
std::set<int> BoundUdpPorts();

}  // namespace vsgrasp::runtime
