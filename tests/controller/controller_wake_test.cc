// vsgrasp-controller on the wall clock, its loop's accounting (controller_process.h,
// "The two clocks"): the process runs alone on a private LCM bus, this
// test publishes MARK_DETECTIONS at irregular moments (as perception does at
// 30 Hz, with jitter), and reads back the --cycle-log the process wrote: which
// period each cycle belonged to, what triggered it, when it was scheduled and
// which detections it took in. Nothing here asserts a wall-clock duration; the
// checks are on the grid and period bookkeeping, which the loop must keep
// whatever the machine's load.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "tests/controller/cycle_log_reader.h"
#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"

namespace vsgrasp {
namespace {

using Log = test::CycleLogFile;
using Row = test::CycleLogRow;

struct HeartbeatWatch {
  int8_t state = -1;
  void On(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::heartbeat_t* m) {
    state = m->state;
  }
};

// Runs the controller with `flags` on a bus of its own, publishes detections
// 15-45 ms apart for about 1.5 s, stops it, and returns its cycle log and the
// image_utimes it was sent.
Log RunController(const std::string& flags, std::vector<std::int64_t>* sent, unsigned seed) {
  const std::string url =
      "udpm://239.255.76.67:" + std::to_string(41000 + (getpid() * 7 + seed) % 19000) + "?ttl=0";
  const std::string log_path =
      "/tmp/vsgrasp_wake_test_" + std::to_string(getpid()) + "_" + std::to_string(seed) + ".csv";
  std::remove(log_path.c_str());
  setenv("LCM_DEFAULT_URL", url.c_str(), 1);
  lcm::LCM lcm(url);
  EXPECT_TRUE(lcm.good());
  HeartbeatWatch hb;
  lcm.subscribe(std::string(channels::kHeartbeatPrefix) + "CONTROLLER", &HeartbeatWatch::On, &hb);

  const pid_t pid = fork();
  if (pid == 0) {
    const std::string bin = std::string(VSGRASP_BIN_DIR) + "/vsgrasp-controller";
    std::vector<std::string> args = {bin, "--cycle-log", log_path};
    std::stringstream fs(flags);
    for (std::string a; fs >> a;) args.push_back(a);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    freopen("/dev/null", "w", stdout);
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  unsetenv("LCM_DEFAULT_URL");
  for (int i = 0; i < 200 && hb.state != vsgrasp_lcm::heartbeat_t::STATE_RUNNING; ++i)
    lcm.handleTimeout(50);
  EXPECT_EQ(hb.state, vsgrasp_lcm::heartbeat_t::STATE_RUNNING)
      << "the controller never reported RUNNING";

  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> gap_us(15000, 45000);
  vsgrasp_lcm::mark_detections_t d{};
  d.width = 640;
  d.height = 480;
  d.num_marks = 0;  // "nothing seen": a valid detections message
  for (int k = 0; k < 40; ++k) {
    std::this_thread::sleep_for(std::chrono::microseconds(gap_us(rng)));
    d.image_utime = runtime::WallUtime() - 8000;  // as if captured 8 ms before
    d.image_seq = k;
    d.receive_utime = d.image_utime + 2000;
    d.utime = runtime::WallUtime();
    lcm.publish(channels::kMarkDetections, &d);
    sent->push_back(d.image_utime);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(pid, SIGTERM);
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
  Log log = test::ReadCycleLog(log_path);
  std::remove(log_path.c_str());
  return log;
}

// The grid's invariants, either mode: at most one cycle per period (strictly
// increasing period numbers), deadlines on the grid, a timer cycle never
// before its deadline, a detection cycle inside its period [D - T, D).
void ExpectGrid(const Log& log) {
  ASSERT_GT(log.period_us, 0);
  ASSERT_GE(log.rows.size(), 100u);
  const std::int64_t T = log.period_us;
  const std::int64_t d0 = log.rows.front().deadline - log.rows.front().period * T;
  for (size_t i = 0; i < log.rows.size(); ++i) {
    const Row& r = log.rows[i];
    EXPECT_EQ(r.deadline, d0 + r.period * T) << "cycle " << i << " off the grid";
    if (i > 0) {
      EXPECT_GT(r.period, log.rows[i - 1].period) << "two cycles in period " << r.period;
    }
    if (r.detection) {
      EXPECT_GE(r.scheduled, r.deadline - T) << "cycle " << i;
      EXPECT_LT(r.scheduled, r.deadline) << "cycle " << i;
      EXPECT_GE(r.start, r.scheduled) << "cycle " << i;
      EXPECT_GE(r.start, r.deadline - T) << "cycle " << i << " ran before its period began";
    } else {
      EXPECT_EQ(r.scheduled, r.deadline) << "cycle " << i;
      EXPECT_GE(r.start, r.deadline) << "cycle " << i << " ran before its deadline";
    }
    EXPECT_GE(r.end, r.start);
  }
  // One cycle per period but for periods a stall skipped: the rate is the grid's.
  const std::int64_t span = log.rows.back().period - log.rows.front().period + 1;
  EXPECT_GE(static_cast<double>(log.rows.size()), 0.8 * static_cast<double>(span));
}

// The cycle that first took in each detection sent, by index into rows (-1: none).
std::map<std::int64_t, int> Consumers(const Log& log) {
  std::map<std::int64_t, int> first;
  for (size_t i = 0; i < log.rows.size(); ++i)
    if (log.rows[i].image > 0 && (i == 0 || log.rows[i].image != log.rows[i - 1].image))
      first.emplace(log.rows[i].image, static_cast<int>(i));
  return first;
}

TEST(ControllerWake, OneCyclePerPeriodAndADetectionRunsItsPeriodsCycle) {
  std::vector<std::int64_t> sent;
  const Log log = RunController("", &sent, 1);
  ExpectGrid(log);
  const std::int64_t T = log.period_us;
  const std::map<std::int64_t, int> consumers = Consumers(log);
  int consumed = 0, handled_before_deadline = 0;
  for (std::int64_t image : sent) {
    const auto it = consumers.find(image);
    if (it == consumers.end()) continue;  // superseded by a newer one before any cycle (a stall)
    ++consumed;
    const Row& c = log.rows[static_cast<size_t>(it->second)];
    ASSERT_GT(it->second, 0);
    const Row& p = log.rows[static_cast<size_t>(it->second) - 1];
    // No cycle that started after the detection was decoded ran without it.
    EXPECT_LT(p.start, c.handled) << "image " << image;
    if (c.handled < c.deadline) {
      ++handled_before_deadline;
      // Handled before its period's deadline: that period's cycle ran for it,
      // scheduled at its arrival or, when the period had not begun (the cycle
      // before ran early), at the period's start.
      EXPECT_TRUE(c.detection) << "image " << image << " waited for the timer";
      EXPECT_EQ(c.scheduled, std::max(c.recv, c.deadline - T));
      // The bound: scheduled within one period of its decoding; at once when
      // the cycle before was a timer one.
      if (c.period == p.period + 1) {
        EXPECT_LE(c.scheduled, c.handled + T) << "image " << image;
        if (!p.detection) {
          EXPECT_LE(c.scheduled, c.handled) << "image " << image;
        }
      }
    }
  }
  EXPECT_GE(consumed, 36) << "of 40 sent, 15 ms or more apart";
  // Most detections arrive while their period's cycle is still to come.
  EXPECT_GE(handled_before_deadline, consumed / 2);
  const long detection_cycles =
      std::count_if(log.rows.begin(), log.rows.end(), [](const Row& r) { return r.detection; });
  EXPECT_GE(detection_cycles, handled_before_deadline);
  EXPECT_LE(detection_cycles, static_cast<long>(sent.size()));  // only fresh detections wake it
}

TEST(ControllerWake, NoWakeOnDetectionRunsEveryCycleAtItsDeadline) {
  std::vector<std::int64_t> sent;
  const Log log = RunController("--no-wake-on-detection", &sent, 2);
  ExpectGrid(log);
  for (const Row& r : log.rows) EXPECT_FALSE(r.detection);
  EXPECT_GE(Consumers(log).size(), 36u);
}

TEST(ControllerWake, CycleLogIsForTheWallClock) {
  const std::string bin = std::string(VSGRASP_BIN_DIR) + "/vsgrasp-controller";
  const int rc = std::system((bin + " --sim-clock --cycle-log /tmp/x.csv >/dev/null 2>&1").c_str());
  EXPECT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
}

// --rt-priority: a whole number in [0, 99] (0: normal scheduling).
TEST(ControllerWake, RealTimePriorityArgumentsAreChecked) {
  const std::string bin = std::string(VSGRASP_BIN_DIR) + "/vsgrasp-controller";
  for (const char* bad : {"100", "2.5", "-1", "high"}) {
    const int rc = std::system((bin + " --rt-priority " + bad + " >/dev/null 2>&1").c_str());
    EXPECT_TRUE(WIFEXITED(rc)) << bad;
    EXPECT_EQ(WEXITSTATUS(rc), 2) << bad;
  }
}

}  // namespace
}  // namespace vsgrasp
