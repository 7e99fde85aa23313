// The process runtime on an in-process LCM (memq://): heartbeats, the sim clock
// and its acknowledgement, the stop flag.

#include "lcmtypes/runtime/runtime.h"

#include <signal.h>

#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>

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

TEST(StopFlagTest, SigtermSetsTheFlag) {
  InstallStopHandlers();
  EXPECT_FALSE(StopRequested());
  raise(SIGTERM);
  EXPECT_TRUE(StopRequested());
}

}  // namespace
}  // namespace vsgrasp::runtime
