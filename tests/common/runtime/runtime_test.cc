// The process runtime on an in-process LCM (memq://): heartbeats, the sim clock
// and its acknowledgement, the stop flag; and on udpm (a port of the test's own)
// the kernel-side receive filter.

#include "common/runtime/runtime.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <thread>
#include <vector>

#include "lcmtypes/channels.h"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"

namespace vsgrasp::runtime {
namespace {

class RuntimeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("LCM_DEFAULT_URL", "memq://", 1);
    lcm_ = OpenLcm();
  }
  std::unique_ptr<lcm::LCM> lcm_;
};

struct Collector {
  template <typename Msg>
  void Handle(const lcm::ReceiveBuffer*, const std::string&, const Msg* msg) {
    if constexpr (std::is_same_v<Msg, vsgrasp_lcm::heartbeat_t>) heartbeats.push_back(*msg);
    if constexpr (std::is_same_v<Msg, vsgrasp_lcm::sim_clock_ack_t>) acks.push_back(*msg);
  }
  std::vector<vsgrasp_lcm::heartbeat_t> heartbeats;
  std::vector<vsgrasp_lcm::sim_clock_ack_t> acks;
};

TEST_F(RuntimeTest, UrlComesFromTheEnvironmentElseTheDefault) {
  EXPECT_EQ(LcmUrl(), "memq://");
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(LcmUrl(), channels::kDefaultLcmUrl);
}

TEST_F(RuntimeTest, HeartbeatsArePacedAndCarryState) {
  Collector c;
  lcm_->subscribe("HEARTBEAT_TEST", &Collector::Handle<vsgrasp_lcm::heartbeat_t>, &c);
  HeartbeatPublisher hb(lcm_.get(), "TEST", 5.0);
  EXPECT_EQ(hb.channel(), "HEARTBEAT_TEST");
  hb.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
  hb.SetLoopStats(99.5, 3);
  hb.CountError();
  // 1 s of 1 kHz ticks at 5 Hz: 5 heartbeats, not 1000.
  for (int64_t t = 1000000; t < 2000000; t += 1000) hb.Tick(t);
  DrainLcm(*lcm_);
  ASSERT_EQ(c.heartbeats.size(), 5u);
  EXPECT_EQ(c.heartbeats[0].process, "TEST");
  EXPECT_EQ(c.heartbeats[0].state, vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
  EXPECT_EQ(c.heartbeats[4].seq, 4);
  EXPECT_EQ(c.heartbeats[4].overruns, 3);
  EXPECT_EQ(c.heartbeats[4].errors, 1);
  EXPECT_DOUBLE_EQ(c.heartbeats[4].loop_rate_hz, 99.5);
}

TEST_F(RuntimeTest, SimClockFollowsTicksAndAcknowledgesEachOnce) {
  Collector c;
  lcm_->subscribe(channels::kSimClockAck, &Collector::Handle<vsgrasp_lcm::sim_clock_ack_t>, &c);
  Clock clock(lcm_.get(), /*use_sim_clock=*/true, "CONTROLLER");
  EXPECT_EQ(clock.NowUtime(), -1);
  clock.Acknowledge();  // nothing to acknowledge yet
  vsgrasp_lcm::sim_clock_t tick{};
  tick.tick = 7;
  tick.utime = 7000;
  lcm_->publish(channels::kSimClock, &tick);
  DrainLcm(*lcm_);
  EXPECT_EQ(clock.NowUtime(), 7000);
  clock.Acknowledge();
  clock.Acknowledge();  // the same tick twice: one ack
  // A stale tick does not move time back.
  tick.tick = 6;
  tick.utime = 6000;
  lcm_->publish(channels::kSimClock, &tick);
  DrainLcm(*lcm_);
  EXPECT_EQ(clock.NowUtime(), 7000);
  ASSERT_EQ(c.acks.size(), 1u);
  EXPECT_EQ(c.acks[0].tick, 7);
  EXPECT_EQ(c.acks[0].process, "CONTROLLER");
}

TEST_F(RuntimeTest, WallClockIsTheSystemClock) {
  Clock clock(lcm_.get(), /*use_sim_clock=*/false, "X");
  const int64_t before = WallUtime();
  const int64_t now = clock.NowUtime();
  EXPECT_GE(now, before);
  EXPECT_LT(now - before, 1000000);
}

// Counts raw messages by channel.
struct ChannelCounter {
  void Handle(const lcm::ReceiveBuffer*, const std::string& channel) { ++count[channel]; }
  std::map<std::string, int> count;
};

class UdpmFilterTest : public ::testing::Test {
 protected:
  // A port of this test's own, so no other process's traffic is counted.
  std::string url_ = "udpm://239.255.76.67:" + std::to_string(7600 + getpid() % 60) +
                     "?ttl=0&recv_buf_size=4194304";

  // Publishes the test traffic from `tx`, then an end marker on SIM_CLOCK_ACK, and
  // handles `rx` until the marker arrives (or 3 s).
  static std::map<std::string, int> Exchange(lcm::LCM& tx, lcm::LCM& rx) {
    ChannelCounter counter;
    lcm::Subscription* sub = rx.subscribe(".*", &ChannelCounter::Handle, &counter);
    auto send = [&tx](const std::string& channel, size_t bytes) {
      const std::vector<uint8_t> data(bytes, 0x5a);
      tx.publish(channel, data.data(), static_cast<unsigned int>(data.size()));
    };
    send("ESTOP", 10);   // subscribed, one datagram
    send("ESTOPX", 10);  // a longer name with it as prefix
    send("ESTO", 10);    // a prefix of it
    send("BASE_COMMAND", 100);
    send("CAMERA_IMAGE", 100);     // not in the filter's list
    send("ESTOP", 150000);         // 3 datagrams: under the limit
    send("ESTOP", 400000);         // 7 datagrams: over it
    send("CAMERA_IMAGE", 921659);  // an image's size
    send("OTHER_BIG", 100000);     // 2 datagrams: passes the kernel, whatever the channel
    send("SIM_CLOCK_ACK", 20);
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (counter.count["SIM_CLOCK_ACK"] == 0 && std::chrono::steady_clock::now() < end)
      HandleOne(rx, 50);
    DrainLcm(rx);
    rx.unsubscribe(sub);
    counter.count.erase("LCM_SELF_TEST");
    return counter.count;
  }
};

TEST_F(UdpmFilterTest, KernelDropsWhatTheSubscriptionsWouldDiscard) {
  lcm::LCM tx(url_);
  lcm::LCM rx(url_);
  ASSERT_TRUE(tx.good() && rx.good());
  const std::vector<std::string> channels = {"ESTOP", "BASE_COMMAND", "SIM_CLOCK_ACK"};
  // Nothing subscribed yet: LCM has not created the receive socket.
  EXPECT_NE(FilterUdpmReceive(url_, channels, 4).find("no LCM receive socket"), std::string::npos);

  // Without the filter every message arrives (a control for the counts below).
  std::map<std::string, int> all = Exchange(tx, rx);
  EXPECT_EQ(all["ESTOP"], 3);
  EXPECT_EQ(all["ESTOPX"], 1);
  EXPECT_EQ(all["CAMERA_IMAGE"], 2);

  ASSERT_EQ(FilterUdpmReceive(url_, channels, 4), "");
  std::map<std::string, int> kept = Exchange(tx, rx);
  EXPECT_EQ(kept["ESTOP"], 2);  // the short one and the 3-datagram one
  EXPECT_EQ(kept["BASE_COMMAND"], 1);
  EXPECT_EQ(kept["SIM_CLOCK_ACK"], 1);
  EXPECT_EQ(kept["OTHER_BIG"], 1);
  EXPECT_EQ(kept.count("ESTOPX") + kept.count("ESTO") + kept.count("CAMERA_IMAGE"), 0u)
      << "channels off the list reached the process";
}

TEST_F(UdpmFilterTest, RefusesWhatItCannotFilterExactly) {
  EXPECT_NE(FilterUdpmReceive("memq://", {"A"}, 4), "");
  ChannelCounter counter;
  lcm::LCM a(url_);
  a.subscribe("A", &ChannelCounter::Handle, &counter);
  // As a process started by an LCM process holds its parent's socket.
  const std::vector<int> before = UdpmReceiveSockets(url_);
  EXPECT_EQ(before.size(), 1u);
  lcm::LCM b(url_);
  b.subscribe("A", &ChannelCounter::Handle, &counter);
  // Two receive sockets on the URL in one process: which one is whose is unknown...
  EXPECT_NE(FilterUdpmReceive(url_, {"A"}, 4).find("more than one"), std::string::npos);
  EXPECT_NE(FilterUdpmReceive(url_, {"A"}, 0), "");
  // ... unless the ones that were there before are named.
  EXPECT_EQ(FilterUdpmReceive(url_, {"A"}, 4, before), "");
}

TEST(StopFlagTest, SigtermSetsTheFlag) {
  InstallStopHandlers();
  EXPECT_FALSE(StopRequested());
  raise(SIGTERM);
  EXPECT_TRUE(StopRequested());
}

}  // namespace
}  // namespace vsgrasp::runtime
