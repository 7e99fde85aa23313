#include "common/can/open_can_bus.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "common/serial/serial_port.h"

namespace vsgrasp {
namespace {

TEST(OpenCanBusTest, ParsesSocketCanAndSlcanSpecs) {
  CanBusSpec s = ParseCanBusSpec("socketcan:can0");
  EXPECT_EQ(s.kind, CanBusSpec::Kind::kSocketCan);
  EXPECT_EQ(s.device, "can0");
  s = ParseCanBusSpec("slcan:/dev/ttyACM0");
  EXPECT_EQ(s.kind, CanBusSpec::Kind::kSlcan);
  EXPECT_EQ(s.device, "/dev/ttyACM0");
  EXPECT_EQ(s.bitrate_bps, 1000000);
  s = ParseCanBusSpec("slcan:/dev/ttyACM0@500000");
  EXPECT_EQ(s.device, "/dev/ttyACM0");
  EXPECT_EQ(s.bitrate_bps, 500000);
  s = ParseCanBusSpec("slcan:/dev/serial/by-id/usb-CANable@x-if00@125000");
  EXPECT_EQ(s.device, "/dev/serial/by-id/usb-CANable@x-if00");
  EXPECT_EQ(s.bitrate_bps, 125000);
}

TEST(OpenCanBusTest, ABadSpecIsAnInvalidArgumentQuotingItAndSayingWhy) {
  struct Case {
    const char* spec;
    const char* says;
  };
  const Case cases[] = {
      {"", "no transport"},
      {"can0", "no transport"},
      {"usb:can0", "unknown transport \"usb\""},
      {"socketcan:", "no interface name"},
      {"socketcan:/dev/can0", "not an interface name"},
      {"slcan:", "no serial device path"},
      {"slcan:@500000", "no serial device path"},
      {"slcan:/dev/ttyACM0@", "not a whole number"},
      {"slcan:/dev/ttyACM0@fast", "not a whole number"},
      {"slcan:/dev/ttyACM0@-1", "not a whole number"},
      {"slcan:/dev/ttyACM0@999999999999", "not a whole number"},
      {"slcan:/dev/ttyACM0@400000", "no code for the bit rate 400000"},
  };
  for (const Case& c : cases) {
    try {
      ParseCanBusSpec(c.spec);
      ADD_FAILURE() << c.spec << ": expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(std::string("\"") + c.spec + "\""), std::string::npos) << what;
      EXPECT_NE(what.find(c.says), std::string::npos) << what;
    }
  }
  EXPECT_THROW(OpenCanBus("bogus"), std::invalid_argument);
}

TEST(OpenCanBusTest, AMissingSerialDeviceNamesItsPath) {
  try {
    OpenCanBus("slcan:/dev/vsgrasp-no-such-adapter");
    FAIL() << "expected SerialError";
  } catch (const SerialError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/vsgrasp-no-such-adapter"), std::string::npos);
  }
}

}  // namespace
}  // namespace vsgrasp
