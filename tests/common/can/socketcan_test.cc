#include <gtest/gtest.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "common/can/candump.h"
#include "common/can/socketcan_bus.h"
#include "common/can/socketcan_frame.h"

namespace vsgrasp {
namespace {

CanFrame Frame(const char* candump) { return ParseCandumpFrame(candump).frame; }

TEST(SocketCanFrameTest, ConvertsStandardExtendedAndRemoteFramesBothWays) {
  struct can_frame out = ToSocketCanFrame(Frame("0E3#0B040000803F"));
  EXPECT_EQ(out.can_id, 0x0E3u);
  EXPECT_EQ(out.len, 6);
  EXPECT_EQ(out.data[3], 0x00);
  EXPECT_EQ(out.data[5], 0x3F);
  EXPECT_EQ(out.data[6], 0x00);  // past dlc: zero

  out = ToSocketCanFrame(Frame("1ABCDEF0#FF"));
  EXPECT_EQ(out.can_id, 0x1ABCDEF0u | CAN_EFF_FLAG);
  out = ToSocketCanFrame(Frame("0C2#R2"));
  EXPECT_EQ(out.can_id, 0x0C2u | CAN_RTR_FLAG);
  EXPECT_EQ(out.len, 2);
  out = ToSocketCanFrame(Frame("00000123#R"));
  EXPECT_EQ(out.can_id, 0x123u | CAN_EFF_FLAG | CAN_RTR_FLAG);

  for (const char* text : {"0E3#0B040000803F", "100#", "7FF#0102030405060708", "1ABCDEF0#FF",
                           "0C2#R2", "00000123#R", "00000000#"}) {
    const CanFrame f = Frame(text);
    CanFrame back;
    ASSERT_EQ(FromSocketCanFrame(ToSocketCanFrame(f), &back), SocketCanFrameError::kNone);
    EXPECT_EQ(back, f) << text;
    EXPECT_EQ(FormatCandumpFrame(back), text);
  }
}

TEST(SocketCanFrameTest, RejectsErrorFramesAndOverlongLengths) {
  struct can_frame in;
  std::memset(&in, 0, sizeof(in));
  in.can_id = CAN_ERR_FLAG | 0x4;
  in.len = 8;
  CanFrame out = Frame("0A1#00");
  EXPECT_EQ(FromSocketCanFrame(in, &out), SocketCanFrameError::kErrorFrame);
  EXPECT_EQ(FormatCandumpFrame(out), "0A1#00");  // untouched
  in.can_id = 0x0A1;
  in.len = 9;
  EXPECT_EQ(FromSocketCanFrame(in, &out), SocketCanFrameError::kBadDlc);
  EXPECT_STRNE(SocketCanFrameErrorName(SocketCanFrameError::kBadDlc), "?");
  // Bits above the 11-bit id of a standard frame are masked off, not carried.
  in.can_id = 0x0A1 | 0x1000;
  in.len = 0;
  ASSERT_EQ(FromSocketCanFrame(in, &out), SocketCanFrameError::kNone);
  EXPECT_EQ(out.id, 0x0A1u);
}

TEST(SocketCanBusTest, RejectsABadInterfaceName) {
  EXPECT_THROW(SocketCanBus::Open(""), std::invalid_argument);
  EXPECT_THROW(SocketCanBus::Open(std::string(IFNAMSIZ, 'x')), std::invalid_argument);
}

// Needs a kernel with CAN support; the project's development and CI machines have
// none (docs/hardware.md §2), so there this only checks the error is clear.
TEST(SocketCanBusTest, OpensARawSocketOrSaysWhyNot) {
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe < 0) {
    const int e = errno;
    try {
      SocketCanBus::Open("can0");
      ADD_FAILURE() << "expected CanBusError";
    } catch (const CanBusError& error) {
      EXPECT_NE(std::string(error.what()).find("can0"), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find(std::strerror(e)), std::string::npos)
          << error.what();
    }
    GTEST_SKIP() << "socket(PF_CAN, SOCK_RAW, CAN_RAW) fails here (" << std::strerror(e)
                 << "): this kernel has no CAN support, so SocketCanBus cannot be run";
  }
  ::close(probe);
  // With CAN support: a missing interface is a clear error; vcan0, when an
  // administrator made one, carries a frame to a second socket.
  EXPECT_THROW(SocketCanBus::Open("vsgrasp-none"), CanBusError);
  std::unique_ptr<SocketCanBus> a, b;
  try {
    a = SocketCanBus::Open("vcan0");
    b = SocketCanBus::Open("vcan0");
  } catch (const CanBusError& e) {
    GTEST_SKIP() << "no vcan0 interface (" << e.what() << ")";
  }
  ASSERT_TRUE(a->Send(Frame("0E3#0B040000803F")).ok());
  CanFrame got;
  const CanResult r = b->Receive(&got, std::chrono::milliseconds(1000));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(FormatCandumpFrame(got), "0E3#0B040000803F");
}

}  // namespace
}  // namespace vsgrasp
