// The hardware-in-the-loop mode's plumbing in process (simulator/sim_process.h,
// hil_port.h): SimProcess with --hil-arm / --hil-base on temporary paths, in real
// time on LCM memq://; a SlcanBus (common/can, what vsgrasp-arm-driver uses) on
// the arm's symlink resets a module and reads its version and position, a
// SerialPort with the driver's ArcosProtocol on the base's symlink connects and
// reads SIPs. The simulator publishes no ARM_/GRIPPER_/BASE_STATUS then, the
// symlinks go when it ends, and paths that are not stale symlinks are refused.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "common/arcos/arcos_protocol.h"
#include "common/can/slcan_bus.h"
#include "common/io/cli.h"
#include "common/m5/host_codec.h"
#include "common/serial/serial_port.h"
#include "lcmtypes/channels.h"
#include "simulator/sim_process.h"

namespace vsgrasp::sim {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
namespace ch = channels;

struct Counter {
  std::atomic<int> n{0};
  void On(const lcm::ReceiveBuffer*, const std::string&) { ++n; }
};

std::string TempDir() {
  char pattern[] = "/tmp/vsgrasp_hil_XXXXXX";
  const char* dir = ::mkdtemp(pattern);
  EXPECT_NE(dir, nullptr);
  return dir;
}

bool Exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

SimOptions Hil(const std::string& arm, const std::string& base, double duration_s) {
  SimOptions o;
  o.fast = false;
  o.duration_s = duration_s;
  o.hil_arm = arm;
  o.hil_base = base;
  return o;
}

// Waits for the reply of `module_id` to a request (other frames are skipped).
bool ReplyOf(SlcanBus* bus, const CanFrame& request, m5::Reply* reply) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  EXPECT_TRUE(bus->Send(request).ok());
  while (std::chrono::steady_clock::now() < end) {
    CanFrame f;
    if (bus->Receive(&f, milliseconds(50)).status != CanStatus::kOk) continue;
    const m5::ReplyResult r = m5::ParseReply(f);
    if (r.ok() && m5::IsReplyTo(r.reply, request)) {
      *reply = r.reply;
      return true;
    }
  }
  return false;
}

TEST(HilProcessTest, DriversTalkToTheSimulatorThroughItsPseudoTerminals) {
  const std::string dir = TempDir();
  const std::string arm = dir + "/arm.pty", base = dir + "/base.pty";
  // A stale symlink (a killed simulator's) is replaced.
  ASSERT_EQ(::symlink((dir + "/gone").c_str(), arm.c_str()), 0);
  lcm::LCM lcm("memq://");
  Counter arm_status, base_status, gripper_status, truth;
  lcm.subscribe(ch::kArmStatus, &Counter::On, &arm_status);
  lcm.subscribe(ch::kBaseStatus, &Counter::On, &base_status);
  lcm.subscribe(ch::kGripperStatus, &Counter::On, &gripper_status);
  lcm.subscribe(ch::kSimGroundTruth, &Counter::On, &truth);
  SimSummary summary;
  {
    auto sim = std::make_unique<SimProcess>(Hil(arm, base, 4.0), json(), &lcm);
    for (const std::string& c : {ch::kArmCommand, ch::kGripperCommand, ch::kBaseCommand}) {
      EXPECT_EQ(std::count(sim->subscribed_channels().begin(), sim->subscribed_channels().end(), c),
                0)
          << c;
    }
    ASSERT_TRUE(Exists(arm));
    ASSERT_TRUE(Exists(base));
    std::thread loop([&] { summary = sim->Run(); });

    // The arm: the driver's transport on the symlink, the adapter's start sequence.
    std::unique_ptr<SlcanBus> bus = SlcanBus::Open(arm, SlcanOptions{});
    m5::Reply reply;
    ASSERT_TRUE(ReplyOf(bus.get(), m5::EncodeReset(2), &reply));
    EXPECT_EQ(reply.kind, m5::ReplyKind::kCommandAck);
    ASSERT_TRUE(ReplyOf(bus.get(), m5::EncodeGetExtended(2, m5::Parameter::kDefVersion), &reply));
    EXPECT_EQ(reply.value_uint32, 0x0100u);
    ASSERT_TRUE(ReplyOf(bus.get(), m5::EncodeGetExtended(5, m5::Parameter::kActFpos), &reply));
    EXPECT_GT(reply.value_float, 0.0f);  // the gripper's opening, m
    EXPECT_LT(reply.value_float, 0.069f);

    // The base: the driver's codec on a SerialPort on the other symlink.
    SerialPort port = SerialPort::Open(base, 115200);
    arcos::ArcosProtocol client;
    arcos::BaseState state;
    bool connected = false;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(2500);
    auto now_us = [] {
      return std::chrono::duration_cast<std::chrono::microseconds>(
                 std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
    auto send = [&](const arcos::WireBytes& b) {
      if (!b.empty()) port.Write(b.data(), b.size);
    };
    send(client.Connect(nullptr, now_us()).send);
    while (state.status_count < 3 && std::chrono::steady_clock::now() < end) {
      uint8_t buffer[256];
      size_t n = port.Read(buffer, sizeof buffer, milliseconds(20));
      const uint8_t* p = buffer;
      arcos::PacketView view;
      while (true) {
        while (client.NextPacket(&view)) {
          if (!connected) {
            const arcos::ConnectStep step = client.Connect(&view, now_us());
            send(step.send);
            connected = step.state == arcos::ConnectState::kConnected;
          }
          if (connected) client.OnPacket(view, now_us(), &state);
        }
        if (n == 0) break;
        const size_t k = client.Write(p, n);
        p += k;
        n -= k;
      }
      if (!connected) send(client.Connect(nullptr, now_us()).send);
    }
    EXPECT_TRUE(connected);
    EXPECT_EQ(client.identity(), "vsgrasp-sim Grandar AS-RF");
    EXPECT_GE(state.status_count, 3);
    EXPECT_FALSE(state.motors_enabled);
    EXPECT_NEAR(state.battery_v, 25.2, 1e-9);
    bus.reset();
    port.Close();
    loop.join();
  }
  // Gone with the simulator.
  EXPECT_FALSE(Exists(arm));
  EXPECT_FALSE(Exists(base));
  EXPECT_EQ(summary.exit_code, 0);
  EXPECT_EQ(arm_status.n, 0);
  EXPECT_EQ(base_status.n, 0);
  EXPECT_EQ(gripper_status.n, 0);
  EXPECT_GT(truth.n, 50);  // 50 Hz for 4 s, less what a loaded machine skips: unchanged
  ASSERT_TRUE(summary.hil.is_object());
  EXPECT_GE(summary.hil["arm"]["replies"].get<int>(), 3);
  EXPECT_GE(summary.hil["base"]["sips"].get<int>(), 3);
  EXPECT_EQ(summary.hil["base"]["stage"], "open");
  EXPECT_TRUE(summary.ToJson().contains("hil"));
  std::filesystem::remove_all(dir);
}

TEST(HilProcessTest, PathsThatAreNotStaleSymlinksAndFastModeAreRefused) {
  const std::string dir = TempDir();
  lcm::LCM lcm("memq://");
  const std::string file = dir + "/mine.txt";
  std::FILE* f = std::fopen(file.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
  try {
    SimProcess sim(Hil(file, "", 1.0), json(), &lcm);
    ADD_FAILURE() << "a regular file was accepted";
  } catch (const cli::CliError& e) {
    EXPECT_NE(std::string(e.what()).find("not a symlink"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(Exists(file));  // untouched
  // A live symlink (maybe another simulator's) is not replaced either.
  const std::string live = dir + "/live.pty";
  ASSERT_EQ(::symlink(file.c_str(), live.c_str()), 0);
  EXPECT_THROW(SimProcess(Hil("", live, 1.0), json(), &lcm), cli::CliError);
  SimOptions fast = Hil(dir + "/arm.pty", "", 1.0);
  fast.fast = true;
  EXPECT_THROW(SimProcess(fast, json(), &lcm), cli::CliError);
  EXPECT_FALSE(Exists(dir + "/arm.pty"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vsgrasp::sim
