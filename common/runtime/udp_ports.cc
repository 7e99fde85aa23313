#include "common/runtime/udp_ports.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vsgrasp::runtime {

std::set<int> PortsOfProcNetUdp(const std::string& table_text) {
  std::set<int> ports;
  std::istringstream in(table_text);
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string slot, local;
    if (!(fields >> slot >> local) || slot.empty() || slot.back() != ':') continue;
    const size_t colon = local.rfind(':');
    if (colon == std::string::npos || colon + 1 >= local.size()) continue;
    char* end = nullptr;
    const long port = std::strtol(local.c_str() + colon + 1, &end, 16);
    if (*end == '\0' && port > 0 && port <= 65535) ports.insert(static_cast<int>(port));
  }
  return ports;
}

std::set<int> BoundUdpPorts() {
  std::set<int> ports;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream in(table);
    std::stringstream text;
    text << in.rdbuf();
    const std::set<int> these = PortsOfProcNetUdp(text.str());
    ports.insert(these.begin(), these.end());
  }
  return ports;
}

}  // namespace vsgrasp::runtime
