#include "common/serial/serial_port.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/serial/pseudo_terminal.h"

namespace vsgrasp {
namespace {

using std::chrono::milliseconds;

std::vector<uint8_t> Bytes(const std::string& s) {
  return std::vector<uint8_t>(s.begin(), s.end());
}

// Reads until `n` bytes arrived or 1 s passed.
std::string ReadN(SerialPort& port, size_t n) {
  std::string got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  uint8_t buf[256];
  while (got.size() < n && std::chrono::steady_clock::now() < deadline) {
    const size_t k = port.Read(buf, sizeof(buf), milliseconds(50));
    got.append(reinterpret_cast<const char*>(buf), k);
  }
  return got;
}

TEST(SerialPortTest, OpensThePseudoTerminalSlaveAndPassesBytesBothWaysUnchanged) {
  PseudoTerminal pty = PseudoTerminal::Open();
  SerialPort port = SerialPort::Open(pty.slave_path(), 115200);
  EXPECT_GE(port.fd(), 0);
  EXPECT_EQ(port.path(), pty.slave_path());
  // CR, LF, BEL, NUL and 0xFF pass as they are: raw mode, no translation, no echo.
  const std::vector<uint8_t> out = Bytes(std::string("t1230\r\n\x07\0\xff", 10));
  port.Write(out.data(), out.size());
  EXPECT_EQ(ReadN(pty.master(), out.size()), std::string(out.begin(), out.end()));
  const std::vector<uint8_t> back = Bytes("z\r\x07");
  pty.master().Write(back.data(), back.size());
  EXPECT_EQ(ReadN(port, back.size()), "z\r\x07");
  // Nothing was echoed back to the master.
  uint8_t buf[16];
  EXPECT_EQ(pty.master().Read(buf, sizeof(buf), milliseconds(20)), 0u);
}

TEST(SerialPortTest, ReadTimesOutWithZeroBytesAfterAboutTheTimeout) {
  PseudoTerminal pty = PseudoTerminal::Open();
  SerialPort port = SerialPort::Open(pty.slave_path(), 115200);
  uint8_t buf[16];
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(port.Read(buf, sizeof(buf), milliseconds(50)), 0u);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, milliseconds(45));
  EXPECT_LT(waited, milliseconds(1000));
  EXPECT_EQ(port.Read(buf, sizeof(buf), milliseconds(0)), 0u);
}

TEST(SerialPortTest, AnUnsupportedBaudRateIsAnInvalidArgumentNamingTheRate) {
  PseudoTerminal pty = PseudoTerminal::Open();
  try {
    SerialPort::Open(pty.slave_path(), 12345);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("12345"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("115200"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(SerialBaudSupported(115200));
  EXPECT_TRUE(SerialBaudSupported(1000000));
  EXPECT_FALSE(SerialBaudSupported(0));
  EXPECT_FALSE(SerialBaudSupported(-9600));
}

TEST(SerialPortTest, OpeningAMissingPathIsASerialErrorNamingThePathAndTheReason) {
  const std::string path = "/dev/vsgrasp-no-such-tty";
  try {
    SerialPort::Open(path, 115200);
    FAIL() << "expected SerialError";
  } catch (const SerialError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("No such file"), std::string::npos) << what;
    EXPECT_EQ(e.error_number(), ENOENT);
  }
}

TEST(SerialPortTest, OpeningAFileThatIsNoTerminalFails) {
  EXPECT_THROW(SerialPort::Open("/dev/null", 115200), SerialError);
}

TEST(SerialPortTest, IsMoveOnlyAndAMovedFromPortHoldsNothing) {
  static_assert(!std::is_copy_constructible_v<SerialPort>);
  static_assert(std::is_nothrow_move_constructible_v<SerialPort>);
  PseudoTerminal pty = PseudoTerminal::Open();
  SerialPort a = SerialPort::Open(pty.slave_path(), 9600);
  const int fd = a.fd();
  SerialPort b = std::move(a);
  EXPECT_EQ(b.fd(), fd);
  EXPECT_EQ(a.fd(), -1);  // NOLINT(bugprone-use-after-move): the contract under test
  uint8_t byte = 0;
  EXPECT_THROW(a.Read(&byte, 1, milliseconds(0)), SerialError);
  b.Close();
  EXPECT_EQ(b.fd(), -1);
  b.Close();  // idempotent
}

TEST(SerialPortTest, ReadingAfterTheOtherEndClosedReportsAHangUp) {
  PseudoTerminal pty = PseudoTerminal::Open();
  SerialPort master = std::move(pty.master());
  master.Close();
  uint8_t buf[4];
  EXPECT_THROW(pty.slave().Read(buf, sizeof(buf), milliseconds(100)), SerialError);
}

}  // namespace
}  // namespace vsgrasp
