#include "common/runtime/udp_ports.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <set>
#include <string>

namespace vsgrasp::runtime {
namespace {

TEST(UdpPortsTest, ReadsTheBoundPortsOfProcNetUdp) {
  const std::string text =
      "   sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout "
      "inode ref pointer "
      "drops\n"
      "  120: 00000000:1E14 00000000:0000 07 00000000:00000000 00:00000000 00000000     0        0 "
      "4221 2 "
      "0000000000000000 0\n"
      "  931: 3500007F:0035 00000000:0000 07 00000000:00000000 00:00000000 00000000   102        0 "
      "1712 2 "
      "0000000000000000 0\n"
      "  57: 00000000000000000000000000000000:22C4 00000000000000000000000000000000:0000 07 "
      "00000000:00000000 "
      "00:00000000 00000000 0 0 99 2 0000000000000000 0\n"
      "garbage line\n";
  EXPECT_EQ(PortsOfProcNetUdp(text), (std::set<int>{0x1E14, 53, 0x22C4}));
  EXPECT_TRUE(PortsOfProcNetUdp("").empty());
}

TEST(UdpPortsTest, ASocketThisTestBindsIsAmongTheBoundPortsUntilClosed) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;  // the kernel picks a free one
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  socklen_t length = sizeof address;
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const int port = ntohs(address.sin_port);
  EXPECT_TRUE(BoundUdpPorts().count(port)) << port;
  close(fd);
  EXPECT_FALSE(BoundUdpPorts().count(port)) << port;
}

}  // namespace
}  // namespace vsgrasp::runtime
