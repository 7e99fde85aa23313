// The vsgrasp-sim loop run in process on LCM memq:// (simulator/sim_process.h): the
// --sync handshake (start-up repetition of tick 0, the start-up and per-tick
// timeouts, commands received before an acknowledgement applied at that tick),
// base_status_t's tracing fields, and the scenario faults at their times: module
// error, added latency, dropped frames, track slip. The test plays the synced
// process: its SIM_CLOCK handler publishes commands, then acknowledges.

#include "simulator/sim_process.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "common/runtime/realtime.h"
#include "lcmtypes/channels.h"
#include "simulator/camera_faults.h"
#include "vsgrasp_lcm/arm_status_t.hpp"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/ground_truth_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/image_t.hpp"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"
#include "vsgrasp_lcm/sim_clock_t.hpp"

namespace vsgrasp::sim {
namespace {

using nlohmann::json;
namespace ch = channels;

struct ImageSeen {
  int64_t utime, seq;
  int64_t clock_utime_at_receipt;  // the newest SIM_CLOCK seen before it
};

// Records what the simulator publishes; plays a synced process named "TEST".
class Harness {
 public:
  Harness() : lcm_(std::make_unique<lcm::LCM>("memq://")) {
    lcm_->subscribe(ch::kSimClock, &Harness::OnClock, this);
    lcm_->subscribe(ch::kBaseStatus, &Harness::OnBase, this);
    lcm_->subscribe(ch::kArmStatus, &Harness::OnArm, this);
    lcm_->subscribe(ch::kSimGroundTruth, &Harness::OnTruth, this);
    lcm_->subscribe(ch::kCameraImage, &Harness::OnImage, this);
    lcm_->subscribe("HEARTBEAT_SIM", &Harness::OnHeartbeat, this);
    for (const char* c : {ch::kBaseStatus, ch::kArmStatus, ch::kGripperStatus, ch::kSimGroundTruth,
                          ch::kCameraInfo, ch::kCameraImage}) {
      lcm_->subscribe(c, &Harness::OnRaw, this);
    }
  }
  lcm::LCM* lcm() { return lcm_.get(); }

  void Ack(int64_t tick) {
    vsgrasp_lcm::sim_clock_ack_t ack{};
    ack.utime = tick * 1000;
    ack.tick = tick;
    ack.process = "TEST";
    lcm_->publish(ch::kSimClockAck, &ack);
    acks_sent.push_back(tick);
  }
  void Base(int8_t mode, double v, int64_t utime, int64_t source_image_utime) {
    vsgrasp_lcm::base_command_t cmd{};
    cmd.utime = utime;
    cmd.seq = static_cast<int64_t>(commands_sent++);
    cmd.mode = mode;
    cmd.v_m_s = v;
    cmd.source_image_utime = source_image_utime;
    lcm_->publish(ch::kBaseCommand, &cmd);
  }

  std::function<void(const vsgrasp_lcm::sim_clock_t&)> on_clock;
  std::vector<vsgrasp_lcm::sim_clock_t> clocks;
  std::vector<vsgrasp_lcm::base_status_t> base;
  std::vector<vsgrasp_lcm::arm_status_t> arm;
  std::vector<vsgrasp_lcm::ground_truth_t> truth;
  std::vector<ImageSeen> images;
  std::vector<vsgrasp_lcm::heartbeat_t> heartbeats;
  std::vector<int64_t> acks_sent;
  // Messages (not heartbeats or clocks, which carry wall figures) in order, encoded.
  std::vector<std::pair<std::string, std::vector<uint8_t>>> raw;
  size_t state_messages_before_first_ack = 0;
  size_t commands_sent = 0;

 private:
  void OnClock(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::sim_clock_t* m) {
    clocks.push_back(*m);
    if (on_clock) on_clock(*m);
  }
  void OnBase(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::base_status_t* m) {
    base.push_back(*m);
  }
  void OnArm(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::arm_status_t* m) {
    arm.push_back(*m);
  }
  void OnTruth(const lcm::ReceiveBuffer*, const std::string&,
               const vsgrasp_lcm::ground_truth_t* m) {
    truth.push_back(*m);
  }
  void OnImage(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::image_t* m) {
    images.push_back({m->utime, m->seq, clocks.empty() ? -1 : clocks.back().utime});
  }
  void OnHeartbeat(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::heartbeat_t* m) {
    heartbeats.push_back(*m);
  }
  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const auto* p = static_cast<const uint8_t*>(rbuf->data);
    raw.emplace_back(channel, std::vector<uint8_t>(p, p + rbuf->data_size));
    if (acks_sent.empty()) ++state_messages_before_first_ack;
  }
  std::unique_ptr<lcm::LCM> lcm_;
};

SimOptions Fast(double duration_s, std::vector<std::string> sync = {}) {
  SimOptions o;
  o.fast = true;
  o.duration_s = duration_s;
  o.sync = std::move(sync);
  o.seed = 1;
  return o;
}

// The handshake: a command published before the acknowledgement of tick N is applied
// at t_N, and BASE_STATUS reports it: last_command_utime (the command's stamp),
// last_command_applied_utime (t_N) and last_command_source_image_utime.
TEST(SimProcessTest, CommandsBeforeTheAckAreAppliedAtThatTickAndTraced) {
  Harness h;
  h.on_clock = [&h](const vsgrasp_lcm::sim_clock_t& c) {
    if (c.tick > 0 && c.tick % 10 == 0) {
      using M = vsgrasp_lcm::base_command_t;
      h.Base(c.tick == 10 ? M::MODE_ENABLE : M::MODE_VELOCITY, 0.2, c.utime + 123, c.utime - 7000);
    }
    h.Ack(c.tick);
  };
  SimProcess sim(Fast(0.5, {"TEST"}), json(), h.lcm());
  const SimSummary s = sim.Run();
  ASSERT_EQ(s.exit_code, 0);
  ASSERT_GE(h.base.size(), 20u);
  for (const auto& b : h.base) {
    const int64_t tick = b.utime / 1000;
    SCOPED_TRACE("BASE_STATUS at tick " + std::to_string(tick));
    if (tick < 20) {
      // Tick 0's state goes out after its acknowledgement, before any command.
      EXPECT_EQ(b.last_command_utime, -1);
      EXPECT_EQ(b.last_command_applied_utime, -1);
      EXPECT_EQ(b.last_command_source_image_utime, -1);
      continue;
    }
    // The state of tick M is published before SIM_CLOCK M, so the newest command
    // it reflects is the one sent at tick M - 10.
    const int64_t command_tick = tick - 10;
    EXPECT_EQ(b.last_command_applied_utime, command_tick * 1000);
    EXPECT_EQ(b.last_command_utime, command_tick * 1000 + 123);
    EXPECT_EQ(b.last_command_source_image_utime, command_tick * 1000 - 7000);
    EXPECT_TRUE(b.flags & vsgrasp_lcm::base_status_t::FLAG_MOTORS_ENABLED);
  }
  EXPECT_GT(h.base.back().v_m_s, 0.1);  // the velocity commands were obeyed
  // Every tick was acknowledged once and the clock never skipped one.
  for (size_t i = 1; i < h.clocks.size(); ++i) {
    if (h.clocks[i].tick == h.clocks[i - 1].tick) continue;  // start-up repetition of tick 0
    EXPECT_EQ(h.clocks[i].tick, h.clocks[i - 1].tick + 1);
    EXPECT_EQ(h.clocks[i].utime, h.clocks[i].tick * 1000);
  }
  EXPECT_EQ(s.ticks, 500);
}

// Reproducible whatever the timing: a synced process in another thread, on real UDP
// multicast, that answers after varying wall delays (a loaded machine) drives the
// same trajectory, bit for bit. Skipped when multicast does not loop back here.
TEST(SimProcessTest, SyncedRunOverUdpIsBitForBitWhateverTheProcessTiming) {
  const std::string url = "udpm://239.255.76.67:" + std::to_string(7900 + getpid() % 90) +
                          "?ttl=0&recv_buf_size=4194304";
  {
    lcm::LCM a(url), b(url);
    if (!a.good() || !b.good()) GTEST_SKIP() << "LCM cannot open " << url;
    bool seen = false;
    struct Probe {
      bool* seen;
      void On(const lcm::ReceiveBuffer*, const std::string&) { *seen = true; }
    } probe{&seen};
    b.subscribe("SIM_TEST_PROBE", &Probe::On, &probe);
    const uint8_t byte = 1;
    a.publish("SIM_TEST_PROBE", &byte, 1);
    for (int i = 0; i < 20 && !seen; ++i) b.handleTimeout(50);
    if (!seen) GTEST_SKIP() << "multicast does not loop back on " << url;
  }
  auto run = [&url](unsigned jitter_seed) -> uint64_t {
    lcm::LCM sim_lcm(url), ctl_lcm(url);
    std::atomic<bool> done{false};
    struct Controller {
      lcm::LCM* lcm;
      unsigned jitter_seed;
      std::mt19937 jitter;
      int64_t last_tick = -1;
      int64_t seq = 0;
      void OnClock(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::sim_clock_t* c) {
        if (c->tick <= last_tick) return;  // tick 0 repeated at start-up
        last_tick = c->tick;
        using M = vsgrasp_lcm::base_command_t;
        if (c->tick % 10 == 0) {
          if (jitter_seed != 0)
            std::this_thread::sleep_for(std::chrono::microseconds(jitter() % 3000));
          vsgrasp_lcm::base_command_t cmd{};
          cmd.utime = c->utime;
          cmd.seq = seq++;
          cmd.mode = c->tick == 0 ? M::MODE_ENABLE : M::MODE_VELOCITY;
          cmd.v_m_s = 0.1 + 0.05 * static_cast<double>((c->tick / 10) % 4);
          cmd.w_rad_s = 0.2;
          lcm->publish(ch::kBaseCommand, &cmd);
        } else if (jitter_seed != 0 && jitter() % 7 == 0) {
          std::this_thread::sleep_for(std::chrono::microseconds(jitter() % 500));
        }
        vsgrasp_lcm::sim_clock_ack_t ack{};
        ack.utime = c->utime;
        ack.tick = c->tick;
        ack.process = "CTL";
        lcm->publish(ch::kSimClockAck, &ack);
      }
    } controller{&ctl_lcm, jitter_seed, std::mt19937(jitter_seed)};
    ctl_lcm.subscribe(ch::kSimClock, &Controller::OnClock, &controller);
    std::thread thread([&] {
      while (!done) ctl_lcm.handleTimeout(10);
    });
    SimProcess sim(Fast(0.3, {"CTL"}), json::parse(R"({"faults": {"image_noise_std": 2}})"),
                   &sim_lcm);
    const SimSummary s = sim.Run();
    done = true;
    thread.join();
    EXPECT_EQ(s.exit_code, 0);
    return s.digest;
  };
  const uint64_t steady = run(0);
  EXPECT_EQ(run(1), steady);
  EXPECT_EQ(run(2), steady);
}

// Start-up: SIM_CLOCK 0 and RUNNING heartbeats are repeated (every 100 ms of wall
// time) until every --sync process acknowledged; nothing else is published and time
// does not advance before that.
TEST(SimProcessTest, StartUpRepeatsTickZeroUntilTheFirstAck) {
  Harness h;
  int zeros = 0;
  h.on_clock = [&](const vsgrasp_lcm::sim_clock_t& c) {
    if (c.tick == 0 && ++zeros < 3) return;  // a process that starts late
    h.Ack(c.tick);
  };
  SimOptions o = Fast(0.05, {"TEST"});
  o.sync_timeout_s = 0.05;  // per tick; the start-up wait (~200 ms) is under its own timeout
  SimProcess sim(o, json(), h.lcm());
  const SimSummary s = sim.Run();
  EXPECT_EQ(s.exit_code, 0);
  EXPECT_GE(zeros, 3);
  EXPECT_EQ(h.state_messages_before_first_ack, 0u);
  ASSERT_FALSE(h.heartbeats.empty());
  EXPECT_EQ(h.heartbeats.front().state, vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
  EXPECT_EQ(h.heartbeats.front().utime, 0);
  EXPECT_EQ(s.ticks, 50);
}

TEST(SimProcessTest, StartUpTimeoutIsItsOwn) {
  Harness h;  // never acknowledges
  SimOptions o = Fast(1.0, {"TEST"});
  o.sync_startup_timeout_s = 0.3;
  o.sync_timeout_s = 100;
  SimProcess sim(o, json(), h.lcm());
  const SimSummary s = sim.Run();
  EXPECT_EQ(s.exit_code, 4);
  EXPECT_EQ(s.ticks, 0);
  EXPECT_GE(h.clocks.size(), 2u);  // tick 0, repeated
  while (h.lcm()->handleTimeout(0) > 0) {
  }  // the final heartbeat, published after the loop
  ASSERT_FALSE(h.heartbeats.empty());
  EXPECT_EQ(h.heartbeats.back().state, vsgrasp_lcm::heartbeat_t::STATE_ERROR);
}

TEST(SimProcessTest, PerTickTimeoutAppliesOnceStarted) {
  Harness h;
  h.on_clock = [&h](const vsgrasp_lcm::sim_clock_t& c) {
    if (c.tick < 30) h.Ack(c.tick);  // then falls silent
  };
  SimOptions o = Fast(1.0, {"TEST"});
  o.sync_timeout_s = 0.2;
  SimProcess sim(o, json(), h.lcm());
  const SimSummary s = sim.Run();
  EXPECT_EQ(s.exit_code, 4);
  EXPECT_EQ(s.ticks, 30);  // stopped waiting on tick 30
  EXPECT_EQ(h.clocks.back().tick, 30);
}

TEST(SimProcessTest, ModuleErrorStartsAtItsTimeAndStays) {
  Harness h;
  SimProcess sim(Fast(0.4),
                 json::parse(R"({"faults": {"module_error": {"module_id": 2, "time_s": 0.25}}})"),
                 h.lcm());
  ASSERT_EQ(sim.Run().exit_code, 0);
  ASSERT_GE(h.arm.size(), 35u);
  for (const auto& a : h.arm) {
    ASSERT_EQ(a.modules.size(), 4u);
    const bool error = a.modules[1].state & vsgrasp_lcm::arm_module_status_t::STATE_ERROR;
    EXPECT_EQ(error, a.utime >= 250000) << "at " << a.utime;
    for (int i : {0, 2, 3})
      EXPECT_FALSE(a.modules[i].state & vsgrasp_lcm::arm_module_status_t::STATE_ERROR);
  }
}

// Images are dropped exactly as CameraFaults draws them for the seed, and each is
// published added_latency_s after its capture tick.
TEST(SimProcessTest, DroppedFramesAndAddedLatencyAsScheduled) {
  Harness h;
  const json scenario = json::parse(
      R"({"faults": {"added_latency_s": 0.05, "drop_frame_fraction": 0.3, "drop_every_nth_frame": 4}})");
  SimOptions o = Fast(2.0);
  o.seed = 21;
  SimProcess sim(o, scenario, h.lcm());
  const SimSummary s = sim.Run();
  ASSERT_EQ(s.exit_code, 0);
  FaultConfig config;
  config.added_latency_s = 0.05;
  config.drop_frame_fraction = 0.3;
  config.drop_every_nth_frame = 4;
  CameraFaults expected(config, 21);
  std::vector<int64_t> expected_seq;
  for (int64_t n = 0; n < 60; ++n) {
    const int64_t capture_us =
        ((n * 1000000 + 29) / 30 + 999) / 1000 * 1000;  // the tick it falls in
    if (!expected.NextFrameDropped(n) && capture_us + 50000 < 2000000) expected_seq.push_back(n);
  }
  std::vector<int64_t> seq;
  for (const ImageSeen& im : h.images) {
    seq.push_back(im.seq);
    const int64_t capture_us = ((im.seq * 1000000 + 29) / 30 + 999) / 1000 * 1000;
    EXPECT_EQ(im.utime, capture_us) << "frame " << im.seq;
    // Published in the state of tick capture + 50 ms, before that tick's SIM_CLOCK.
    EXPECT_EQ(im.clock_utime_at_receipt + 1000, im.utime + 50000) << "frame " << im.seq;
  }
  EXPECT_EQ(seq, expected_seq);
  EXPECT_EQ(s.frames, 60);
  EXPECT_EQ(s.frames_dropped, expected.dropped());
  EXPECT_EQ(s.frames_published, static_cast<int64_t>(expected_seq.size()));
}

// Odometry integrates the track speeds; the body moves (1 - slip) as far.
double TruthOverOdometry(const char* scenario) {
  Harness h;
  h.on_clock = [&h](const vsgrasp_lcm::sim_clock_t& c) {
    using M = vsgrasp_lcm::base_command_t;
    if (c.tick % 10 == 0) h.Base(c.tick == 0 ? M::MODE_ENABLE : M::MODE_VELOCITY, 0.3, c.utime, 0);
  };
  SimProcess sim(Fast(1.5), json::parse(scenario), h.lcm());
  EXPECT_EQ(sim.Run().exit_code, 0);
  EXPECT_FALSE(h.base.empty());
  EXPECT_FALSE(h.truth.empty());
  if (h.base.empty() || h.truth.empty()) return 0;
  const double odom = h.base.back().x_m;
  const double truth =
      h.truth.back().world_T_base.position_m[0] - h.truth.front().world_T_base.position_m[0];
  EXPECT_GT(odom, 0.3);
  return truth / odom;
}

TEST(SimProcessTest, TrackSlipMakesOdometryOverestimate) {
  const double slipping = TruthOverOdometry(R"({"track_slip": {"longitudinal": 0.2, "yaw": 0.0}})");
  const double gripping = TruthOverOdometry(R"({"track_slip": {"longitudinal": 0.0, "yaw": 0.0}})");
  EXPECT_GT(gripping, 0.93);
  EXPECT_LT(gripping, 1.001);
  // (1 - 0.2), a little less while the body lags the tracks at the start.
  EXPECT_GT(slipping, 0.70);
  EXPECT_LT(slipping, 0.81);
}

// Every message is value-initialized and stamped on simulated time: two runs of
// the same seed publish byte-identical state and images (garbage in a field left
// unset would differ between runs).
TEST(SimProcessTest, PublishedMessagesAreByteIdenticalAcrossRuns) {
  auto record = [] {
    Harness h;
    SimProcess sim(Fast(0.12), json::parse(R"({"faults": {"image_noise_std": 3}})"), h.lcm());
    EXPECT_EQ(sim.Run().exit_code, 0);
    return h.raw;
  };
  const auto a = record(), b = record();
  ASSERT_EQ(a.size(), b.size());
  std::map<std::string, int> per_channel;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_TRUE(a[i].second == b[i].second) << "message " << i << " on " << a[i].first;
    ++per_channel[a[i].first];
  }
  EXPECT_EQ(per_channel[ch::kCameraInfo], 1);
  // The intrinsics come before the first image.
  for (const auto& [channel, bytes] : a) {
    if (channel == ch::kCameraImage) FAIL() << "CAMERA_IMAGE before CAMERA_INFO";
    if (channel == ch::kCameraInfo) break;
  }
  EXPECT_EQ(per_channel[ch::kCameraImage], 4);
  EXPECT_EQ(per_channel[ch::kArmStatus], 12);
  EXPECT_EQ(per_channel[ch::kBaseStatus], 6);
}

// --realtime renders a due frame first in its tick, before the state messages
// (sim_process.cc, Run): the faults still apply frame by frame in order, each
// frame is published once, stamped with its capture tick, and the frame log's
// times are in order (capture, render start, render end, publish).
TEST(SimProcessTest, RealTimeFramesKeepTheirFaultsStampsAndOrder) {
  Harness h;
  const json scenario =
      json::parse(R"({"faults": {"drop_every_nth_frame": 3, "image_noise_std": 2}})");
  SimOptions o;
  o.fast = false;
  o.duration_s = 1.0;
  o.seed = 5;
  char log_path[] = "/tmp/vsgrasp_sim_frames_XXXXXX";
  const int fd = mkstemp(log_path);
  ASSERT_GE(fd, 0);
  close(fd);
  o.frame_log = log_path;
  SimSummary s;
  {
    SimProcess sim(o, scenario, h.lcm());
    s = sim.Run();
  }
  ASSERT_EQ(s.exit_code, 0);
  // Everything published was handled by the loop's last drain but the frames
  // of its last tick: take them in.
  while (h.lcm()->handleTimeout(0) > 0) {
  }
  EXPECT_GE(s.frames, 29);
  std::set<int64_t> seen;
  int64_t last = -1;
  for (const ImageSeen& im : h.images) {
    EXPECT_NE((im.seq + 1) % 3, 0) << "frame " << im.seq << " should have been dropped";
    EXPECT_GT(im.seq, last);
    last = im.seq;
    seen.insert(im.seq);
  }
  EXPECT_EQ(static_cast<int64_t>(h.images.size()), s.frames_published);
  if (s.frames_skipped == 0) {
    for (int64_t n = 0; n < s.frames; ++n)
      EXPECT_EQ(seen.count(n), (n + 1) % 3 != 0 ? 1u : 0u) << "frame " << n;
  }
  // Consecutive captures one frame period of ticks apart, on the wall clock.
  for (size_t i = 1; i < h.images.size(); ++i) {
    const int64_t a = h.images[i - 1].seq, b = h.images[i].seq;
    const int64_t expected_us = ((b * 1000000 + 29) / 30 + 999) / 1000 * 1000 -
                                ((a * 1000000 + 29) / 30 + 999) / 1000 * 1000;
    EXPECT_EQ(h.images[i].utime - h.images[i - 1].utime, expected_us);
  }
  std::ifstream log(log_path);
  std::string line;
  std::getline(log, line);
  int lines = 0;
  while (std::getline(log, line)) {
    long long v[6];
    ASSERT_EQ(std::sscanf(line.c_str(), "%lld,%lld,%lld,%lld,%lld,%lld", &v[0], &v[1], &v[2], &v[3],
                          &v[4], &v[5]),
              6);
    EXPECT_LE(v[1], v[2] + 1000)
        << line;  // the render starts at the capture tick (its loop's wake-up aside)
    EXPECT_LE(v[2], v[3]) << line;
    EXPECT_LE(v[3], v[4]) << line;
    EXPECT_LE(v[4], v[5]) << line;
    ++lines;
  }
  EXPECT_EQ(lines, s.frames_published);
  std::remove(log_path);
}

}  // namespace
// --realtime at SCHED_FIFO: a loop busier than rt_overload_busy_fraction in 3
// consecutive seconds returns every real-time thread of the process to normal
// priority (so a machine too slow for real time keeps its cores); a loop under
// it keeps its priority. (The loop renders a frame every 33 ms: busy well over
// 1 % and well under 95 % of the time.)
TEST(SimProcessTest, OverloadedRealTimeLoopReturnsToNormalPriority) {
  int failed_errno = 0;
  runtime::RaiseThreadsToFifo(1, &failed_errno);
  if (failed_errno != 0 || sched_getscheduler(0) != SCHED_FIFO) {
    runtime::LowerThreadsToNormal();
    GTEST_SKIP() << "SCHED_FIFO not permitted";
  }
  auto lcm = std::make_unique<lcm::LCM>("memq://");
  SimOptions o;
  o.fast = false;
  o.duration_s = 3.6;
  o.rt_overload_busy_fraction = 0.95;
  {
    SimProcess sim(o, json(), lcm.get());
    EXPECT_FALSE(sim.Run().rt_overload_fallback);
  }
  EXPECT_EQ(sched_getscheduler(0), SCHED_FIFO);
  o.rt_overload_busy_fraction = 0.01;
  {
    SimProcess sim(o, json(), lcm.get());
    EXPECT_TRUE(sim.Run().rt_overload_fallback);
  }
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
  runtime::LowerThreadsToNormal();
}

}  // namespace vsgrasp::sim
