// vsgrasp-latency: the percentile and joining arithmetic, and one short run of
// the CLI checking its JSON's shape (the real pipeline, a few seconds).

#include <dirent.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/tools/run_command.h"
#include "tools/latency/latency_stats.h"

namespace vsgrasp::latency {
namespace {

TEST(Percentiles, NearestRankOnKnownSets) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(NearestRank(v, 0.5), 50);
  EXPECT_EQ(NearestRank(v, 0.9), 90);
  EXPECT_EQ(NearestRank(v, 0.99), 99);
  EXPECT_EQ(NearestRank(v, 1.0), 100);
  // 1000 samples: p99.9 is the second largest.
  std::vector<double> w(1000);
  for (int i = 0; i < 1000; ++i) w[i] = i;
  EXPECT_EQ(NearestRank(w, 0.999), 998);
  EXPECT_EQ(NearestRank({7.0}, 0.5), 7.0);
}

TEST(Percentiles, SummarizeUnsortedIgnoresNonFiniteAndReportsEmpty) {
  auto p = Summarize({5, 1, NAN, 3, INFINITY, 2, 4});
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->n, 5);
  EXPECT_EQ(p->p50_ms, 3);
  EXPECT_EQ(p->p90_ms, 5);
  EXPECT_EQ(p->max_ms, 5);
  EXPECT_FALSE(Summarize({}).has_value());
  EXPECT_FALSE(Summarize({NAN, NAN}).has_value());
}

// One image through every stage, events arriving out of order.
TEST(TraceJoiner, JoinsOneImageThroughEveryStage) {
  TraceJoiner j;
  const std::int64_t cap = 1'000'000'000;
  j.OnServoStatus(cap, cap + 21'000);  // consumed before the harness saw it
  j.OnDetections(cap, 7, cap + 16'000, cap + 20'000, cap + 20'100);
  j.OnImage(cap, 7, cap + 15'000);
  j.OnCommand(cap + 21'000, 100, cap, cap + 21'300);  // the first command from it
  j.OnCommand(cap + 31'000, 101, cap, cap + 31'200);  // a later one, same source
  j.OnBaseStatus(cap + 21'000, cap + 22'300, cap);    // the simulator applied the first
  j.OnServoStatus(cap, cap + 31'000);                 // repeats keep the first
  const auto s = j.StageSamples();
  auto one = [&](const char* name) -> double {
    auto it = s.find(name);
    EXPECT_NE(it, s.end()) << name;
    if (it == s.end() || it->second.empty()) return NAN;
    return it->second.front();
  };
  EXPECT_DOUBLE_EQ(one(kCaptureToPerceptionRx), 16.0);
  EXPECT_DOUBLE_EQ(one(kPerceptionDetect), 4.0);
  EXPECT_DOUBLE_EQ(one(kDetectionToController), 1.0);
  EXPECT_DOUBLE_EQ(one(kControllerToCommand), 0.3);
  EXPECT_DOUBLE_EQ(one(kCaptureToCommand), 21.3);
  EXPECT_DOUBLE_EQ(one(kCaptureToApplied), 22.3);
  EXPECT_DOUBLE_EQ(one(kCaptureToImageOnBus), 15.0);
  EXPECT_NEAR(one(kDetectionTransport), 0.1, 1e-9);
  EXPECT_EQ(s.at(kCommandTransport).size(), 2u);
  ASSERT_EQ(s.at(kCommandToApplied).size(), 1u);      // only the command the base reported
  EXPECT_DOUBLE_EQ(s.at(kCommandToApplied)[0], 1.3);  // from the command's own stamp
}

TEST(TraceJoiner, SimulatorFrameLogSplitsRenderSendAndTransport) {
  TraceJoiner j;
  const std::int64_t cap = 1'000'000'000;
  // Rendered 0.5-4.5 ms after the capture tick, sent from 5.0 to 5.4 ms; perception's
  // handler had it at 7.0 ms. The frame log may be read after everything else.
  j.OnDetections(cap, 3, cap + 7'000, cap + 9'000, cap + 9'100);
  j.OnImage(cap, 3, cap + 6'500);
  j.OnSimFrame(cap, 3, cap + 500, cap + 4'500, cap + 5'000, cap + 5'400);
  j.OnSimFrame(cap + 33'333, 4, cap + 33'900, cap + 38'000, cap + 38'100,
               cap + 38'300);  // never received
  const auto s = j.StageSamples();
  EXPECT_DOUBLE_EQ(s.at(kCaptureToRenderStart).front(), 0.5);
  EXPECT_DOUBLE_EQ(s.at(kRender).front(), 4.0);
  EXPECT_NEAR(s.at(kImagePublish).front(), 0.4, 1e-9);
  ASSERT_EQ(s.at(kImageTransport).size(), 1u);  // only the frame perception received
  EXPECT_DOUBLE_EQ(s.at(kImageTransport).front(), 2.0);
  EXPECT_EQ(s.at(kRender).size(), 2u);
}

TEST(TraceJoiner, AppliedCountsOnlyForTheImagesFirstCommand) {
  TraceJoiner j;
  const std::int64_t cap = 2'000'000'000;
  j.OnImage(cap, 1, cap + 10'000);
  j.OnCommand(cap + 20'000, 7, cap, cap + 20'100);
  j.OnCommand(cap + 30'000, 8, cap, cap + 30'100);
  j.OnBaseStatus(cap + 30'000, cap + 31'000, cap);  // the base reports the second
  const auto s = j.StageSamples();
  EXPECT_EQ(s.count(kCaptureToApplied), 0u);      // not the image's first command
  ASSERT_EQ(s.at(kCommandToApplied).size(), 1u);  // but a command sample all the same
  EXPECT_NEAR(s.at(kCommandToApplied)[0], 1.0, 1e-9);
}

// "Published" is the earliest upper bound known: the harness's receipt, LCM's
// receive stamp, the command's cycle end (utime + that cycle's compute bound).
TEST(TraceJoiner, PublishedIsTheEarliestUpperBound) {
  TraceJoiner j;
  const std::int64_t cap = 3'000'000'000;
  j.OnImage(cap, 1, cap + 12'000, cap + 11'900);
  j.OnCommand(cap + 20'000, 41, cap, cap + 21'000, cap + 20'200);  // woke 0.8 ms after the stamp
  j.OnBaseStatus(cap + 20'000, cap + 22'200, cap);
  auto s = j.StageSamples();
  EXPECT_NEAR(s.at(kCaptureToCommand).at(0), 20.2, 1e-9);
  EXPECT_NEAR(s.at(kCommandTransport).at(0), 1.0, 1e-9);  // user space to user space
  EXPECT_NEAR(s.at(kImageDeliveredToCommand).at(0), 8.3, 1e-9);
  EXPECT_NEAR(s.at(kCommandToApplied).at(0), 2.2, 1e-9);
  j.SetComputeBounds({{42, 0.15}});  // seq 41 is the controller's cycle 42
  s = j.StageSamples();
  EXPECT_NEAR(s.at(kCaptureToCommand).at(0), 20.15, 1e-9);
  EXPECT_NEAR(s.at(kImageDeliveredToCommand).at(0), 8.25, 1e-9);
  j.SetComputeBounds({{41, 0.01}});  // another cycle's bound does not apply
  s = j.StageSamples();
  EXPECT_NEAR(s.at(kCaptureToCommand).at(0), 20.2, 1e-9);
}

TEST(TraceJoiner, WindowAndMissingStagesGiveNoSamples) {
  TraceJoiner j;
  j.OnImage(1'000'000, 1, 1'010'000);
  j.OnImage(5'000'000, 2, 5'010'000);
  j.OnDetections(5'000'000, 2, 5'011'000, 5'015'000, 5'015'100);
  j.OnCommand(0, 0, 0, 123);  // no source image: no stage
  j.OnServoStatus(0, 0);
  j.SetWindow(2'000'000, 9'000'000);
  const auto s = j.StageSamples();
  EXPECT_EQ(s.at(kCaptureToImageOnBus).size(), 1u);  // the first image is outside
  EXPECT_EQ(s.count(kDetectionToController), 0u);    // never consumed: no sample, no NaN
  EXPECT_EQ(j.Images().size(), 1u);
  for (const auto& [name, v] : s) {
    for (double x : v) EXPECT_TRUE(std::isfinite(x)) << name;
  }
}

// The controller's sliding windows, as LoopStats publishes them: the largest
// and the nearest-rank p99 (element ceil(0.99 n) - 1) of the last w cycles.
struct Windows {
  std::vector<double> max, p99;
};
Windows SlidingWindows(const std::vector<double>& x, int w) {
  Windows out;
  for (size_t n = 0; n < x.size(); ++n) {
    const size_t from = n + 1 >= static_cast<size_t>(w) ? n + 1 - w : 0;
    std::vector<double> v(x.begin() + from, x.begin() + n + 1);
    std::sort(v.begin(), v.end());
    out.max.push_back(v.back());
    out.p99.push_back(v[static_cast<size_t>(std::ceil(0.99 * v.size())) - 1]);
  }
  return out;
}

struct Case {
  std::vector<double> x;
  std::vector<CycleBound> bounds;
  double At(std::int64_t cycle) const {
    for (const CycleBound& c : bounds)
      if (c.cycle == cycle) return c.bound_ms;
    return NAN;
  }
};

// Cycles numbered from 1 as the controller's counter; every `skip`-th message
// lost to the harness (0: none).
Case RunCase(std::vector<double> x, int skip, bool with_second) {
  const int w = 128;
  const Windows m = SlidingWindows(x, w);
  std::vector<std::int64_t> cycles;
  std::vector<double> maxima, second;
  for (size_t i = 0; i < x.size(); ++i) {
    if (skip > 0 && i % skip == 3) continue;
    cycles.push_back(static_cast<std::int64_t>(i) + 1);
    maxima.push_back(m.max[i]);
    second.push_back(m.p99[i]);
  }
  Case c{std::move(x), {}};
  c.bounds =
      CycleBoundsFromWindows(cycles, maxima, with_second ? second : std::vector<double>{}, w);
  return c;
}

std::vector<double> Baseline(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> base(0.05, 0.15);
  std::vector<double> x(n);
  for (double& v : x) v = base(rng);
  return x;
}

void ExpectBoundsHold(const Case& c) {
  ASSERT_GT(c.bounds.size(), c.x.size() * 9 / 10);
  for (const CycleBound& b : c.bounds)
    ASSERT_GE(b.bound_ms, c.x[static_cast<size_t>(b.cycle - 1)]) << "cycle " << b.cycle;
}

TEST(CycleBounds, MaximaAloneBoundEveryCycleAndRecoverIsolatedSpikes) {
  std::vector<double> x = Baseline(3000, 5);
  x[500] = 2.5;
  x[2000] = 0.9;
  const Case c = RunCase(x, 97, false);
  ExpectBoundsHold(c);
  EXPECT_DOUBLE_EQ(c.At(501), 2.5);
  EXPECT_DOUBLE_EQ(c.At(2001), 0.9);
  EXPECT_LT(c.At(502), 0.2);  // the spike does not leak into its neighbours
  EXPECT_LT(c.At(499), 0.2);
}

TEST(CycleBounds, SecondLargestKeepsTwoSpikesInOneWindowApart) {
  std::vector<double> x = Baseline(3000, 6);
  x[1700] = 0.9;
  x[1750] = 1.1;  // both in one 128-cycle window
  const Case maxima_only = RunCase(x, 0, false);
  const Case both = RunCase(x, 0, true);
  ExpectBoundsHold(maxima_only);
  ExpectBoundsHold(both);
  // With maxima alone the cycles between the spikes cannot be told from the
  // first spike; with the second largest they can.
  EXPECT_DOUBLE_EQ(maxima_only.At(1725), 0.9);
  EXPECT_LT(both.At(1725), 0.2);
  EXPECT_DOUBLE_EQ(both.At(1701), 0.9);
  EXPECT_DOUBLE_EQ(both.At(1751), 1.1);
  std::vector<double> bound_values, true_values;
  for (const CycleBound& b : both.bounds) {
    bound_values.push_back(b.bound_ms);
    true_values.push_back(x[static_cast<size_t>(b.cycle - 1)]);
  }
  const auto pb = Summarize(bound_values), pt = Summarize(true_values);
  ASSERT_TRUE(pb && pt);
  EXPECT_GE(pb->p999_ms, pt->p999_ms);
  EXPECT_EQ(pb->max_ms, pt->max_ms);
  EXPECT_LT(pb->p99_ms, 0.2);
  // Lost messages keep the spikes apart too, once their cycles are known.
  const Case lossy = RunCase(x, 13, true);
  ExpectBoundsHold(lossy);
  EXPECT_LT(lossy.At(1725), 0.2);
  EXPECT_LT(lossy.At(1800), 0.2);
}

// Heavy tails, ties and lost messages: the bound must hold on every cycle.
TEST(CycleBounds, BoundsHoldOnRandomHeavyTailsWithLosses) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(seed);
    std::exponential_distribution<double> tail(8.0);
    std::bernoulli_distribution spike(0.01), tie(0.02);
    std::vector<double> x(2500);
    for (double& v : x) {
      v = spike(rng) ? 1.0 + tail(rng) * 10 : tail(rng);
      if (tie(rng)) v = 0.25;  // repeated values
    }
    for (int skip : {0, 13, 200}) {
      for (bool second : {false, true}) ExpectBoundsHold(RunCase(x, skip, second));
    }
  }
}

TEST(CycleBounds, EmptyAndNonFiniteInput) {
  EXPECT_TRUE(CycleBoundsFromWindows({}, {}, {}, 128).empty());
  EXPECT_TRUE(CycleBoundsFromWindows({5}, {NAN}, {}, 128).empty());
}

TEST(LatencyCli, BadArgumentsExitTwo) {
  EXPECT_EQ(test::RunTool("vsgrasp-latency", "--seconds 0").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-latency", "--seconds nan").exit_code, 2);
  EXPECT_EQ(test::RunTool("vsgrasp-latency", "--bogus").exit_code, 2);
}

// Another vsgrasp process on the harness's bus: refused before anything starts,
// exit 1 with the reason, nothing on stdout.
TEST(LatencyCli, RefusesABusyBus) {
  const std::string url =
      "udpm://239.255.76.67:" + std::to_string(40000 + getpid() % 20000) + "?ttl=0";
  const std::string fake =
      std::string(VSGRASP_TEST_BIN_DIR) + "/fake_process --name SIM --exit-after 4";
  ASSERT_EQ(std::system(("LCM_DEFAULT_URL='" + url + "' " + fake + " >/dev/null 2>&1 &").c_str()),
            0);
  setenv("LCM_DEFAULT_URL", url.c_str(), 1);
  usleep(300000);
  const test::CommandResult r =
      test::RunTool("vsgrasp-latency", "--seconds 2 --json --out /tmp/vsgrasp_latency_busy");
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("another vsgrasp process is running"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("HEARTBEAT_SIM"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

// The parent pid of a process, from /proc; -1 if gone.
pid_t ParentOf(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  std::getline(f, stat);
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream rest(stat.substr(close + 2));
  char state;
  pid_t ppid = -1;
  rest >> state >> ppid;
  return ppid;
}

// The harness's child running `program`, or -1.
pid_t ChildRunning(pid_t parent, const std::string& program) {
  DIR* d = opendir("/proc");
  pid_t found = -1;
  while (dirent* e = d ? readdir(d) : nullptr) {
    const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
    if (pid <= 0 || ParentOf(pid) != parent) continue;
    std::ifstream cmd("/proc/" + std::to_string(pid) + "/cmdline");
    std::string argv0;
    std::getline(cmd, argv0, '\0');
    if (argv0.size() >= program.size() &&
        argv0.compare(argv0.size() - program.size(), program.size(), program) == 0)
      found = pid;
  }
  if (d) closedir(d);
  return found;
}

// Starts `vsgrasp-latency --seconds 30 --json --out dir` with its stdout and
// stderr in dir/stdout and dir/stderr; its pid (-1 if fork failed).
pid_t StartHarness(const char* dir) {
  const pid_t harness = fork();
  if (harness == 0) {
    freopen((std::string(dir) + "/stdout").c_str(), "w", stdout);
    freopen((std::string(dir) + "/stderr").c_str(), "w", stderr);
    const std::string bin = std::string(VSGRASP_BIN_DIR) + "/vsgrasp-latency";
    execl(bin.c_str(), bin.c_str(), "--seconds", "30", "--json", "--out", dir, nullptr);
    _exit(127);
  }
  return harness;
}

// The harness's perception child once it runs (up to 60 s for the simulator
// to start before it), else -1.
pid_t WaitForPerception(pid_t harness) {
  pid_t perception = -1;
  for (int i = 0; i < 1200 && perception < 0; ++i) {
    usleep(50000);
    perception = ChildRunning(harness, "/vsgrasp-perception");
  }
  return perception;
}

// A pipeline process that dies: the harness stops the rest and exits 1 naming
// it, with no JSON.
TEST(LatencyCli, LostProcessIsAnErrorNotACrash) {
  char dir[] = "/tmp/vsgrasp_latency_lost_XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string out = std::string(dir) + "/stdout", err = std::string(dir) + "/stderr";
  const pid_t harness = StartHarness(dir);
  ASSERT_GE(harness, 0);
  const pid_t perception = WaitForPerception(harness);
  int status = 0;
  if (perception < 0) {
    kill(harness, SIGTERM);
    waitpid(harness, &status, 0);
    FAIL() << "perception never started";
  }
  usleep(500000);
  const pid_t sim = ChildRunning(harness, "/vsgrasp-sim");
  ASSERT_GT(sim, 0);
  kill(perception, SIGKILL);
  ASSERT_EQ(waitpid(harness, &status, 0), harness);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream e(err), o(out);
  const std::string err_text((std::istreambuf_iterator<char>(e)), {});
  const std::string out_text((std::istreambuf_iterator<char>(o)), {});
  EXPECT_NE(err_text.find("lost process perception (killed by signal"), std::string::npos)
      << err_text;
  EXPECT_TRUE(out_text.empty()) << out_text;
  EXPECT_NE(kill(sim, 0), 0);  // nothing left behind: the simulator was stopped and reaped
}

// Scheduling class and real-time priority of every thread of `pid` (/proc/PID/task).
struct ThreadSched {
  int policy = -1, priority = 0;
};
std::vector<ThreadSched> ThreadPolicies(pid_t pid) {
  std::vector<ThreadSched> out;
  DIR* d = opendir(("/proc/" + std::to_string(pid) + "/task").c_str());
  while (dirent* e = d ? readdir(d) : nullptr) {
    const pid_t tid = static_cast<pid_t>(std::atoi(e->d_name));
    if (tid <= 0) continue;
    ThreadSched t;
    t.policy = sched_getscheduler(tid) & ~SCHED_RESET_ON_FORK;
    sched_param sp{};
    if (sched_getparam(tid, &sp) == 0) t.priority = sp.sched_priority;
    out.push_back(t);
  }
  if (d) closedir(d);
  return out;
}

// The image-sized floor's ports: the bus's + 1 and + 2, group and options kept.
TEST(FloorUrl, NextPortsOfTheBusWithItsOptions) {
  EXPECT_EQ(FloorUrl("udpm://239.255.76.67:20003?ttl=0&recv_buf_size=4194304", 1),
            "udpm://239.255.76.67:20004?ttl=0&recv_buf_size=4194304");
  EXPECT_EQ(FloorUrl("udpm://239.255.76.67:20003", 2), "udpm://239.255.76.67:20005");
  EXPECT_EQ(FloorUrl("udpm://239.255.76.68?ttl=1", 1), "udpm://239.255.76.68:7668?ttl=1");
  EXPECT_EQ(FloorUrl("memq://", 1), "memq://");
}

// The priority order of a run (tools/latency/README.md, "How the harness
// listens"): the harness and its echo at SCHED_FIFO 45 with every thread, LCM's
// receive threads included (they read and stamp each datagram; at normal
// priority a command's transport would include waiting for the CPU behind the
// renderer), above the simulator (40,
// every thread but Mesa's shader-cache queue, which lowers itself to
// SCHED_BATCH) and perception (30, every thread), below the controller (50): a
// listener below a pipeline process would count its wait for it as transport.
TEST(LatencyCli, ThreadsRunInTheDocumentedPriorityOrder) {
  char dir[] = "/tmp/vsgrasp_latency_prio_XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const pid_t harness = StartHarness(dir);
  ASSERT_GE(harness, 0);
  // The controller starts once perception reported RUNNING, long after it raised itself.
  pid_t controller = -1;
  for (int i = 0; i < 1800 && controller < 0; ++i) {
    usleep(50000);
    controller = ChildRunning(harness, "/vsgrasp-controller");
  }
  const pid_t perception = ChildRunning(harness, "/vsgrasp-perception");
  const pid_t echo = ChildRunning(harness, "/vsgrasp-latency");
  const pid_t sim = ChildRunning(harness, "/vsgrasp-sim");
  const std::vector<ThreadSched> harness_threads = ThreadPolicies(harness),
                                 echo_threads = ThreadPolicies(echo);
  const std::vector<ThreadSched> sim_threads = ThreadPolicies(sim),
                                 perception_threads = ThreadPolicies(perception);
  kill(harness, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(harness, &status, 0), harness);
  ASSERT_GT(controller, 0) << "the controller never started";
  ASSERT_GT(perception, 0);
  ASSERT_GT(echo, 0);
  ASSERT_GT(sim, 0);
  ASSERT_FALSE(harness_threads.empty());
  // Where SCHED_FIFO is not permitted every thread runs at normal priority.
  const bool realtime =
      std::count_if(harness_threads.begin(), harness_threads.end(),
                    [](const ThreadSched& t) { return t.policy == SCHED_FIFO; }) > 0;
  if (!realtime) GTEST_SKIP() << "SCHED_FIFO not permitted for this user";
  auto expect_all = [](const std::vector<ThreadSched>& threads, int priority, const char* who) {
    EXPECT_FALSE(threads.empty()) << who;
    int fifo = 0;
    for (const ThreadSched& t : threads) {
      if (t.policy == SCHED_BATCH || t.policy == SCHED_IDLE) continue;  // lowered itself
      EXPECT_EQ(t.policy, SCHED_FIFO) << "a " << who << " thread";
      EXPECT_EQ(t.priority, priority) << "a " << who << " thread";
      ++fifo;
    }
    EXPECT_GE(fifo, 2) << who << ": the main thread and LCM's receive thread at least";
  };
  EXPECT_GE(harness_threads.size(), 3u);  // main + two LCM receive threads
  for (const ThreadSched& t : harness_threads)
    EXPECT_EQ(t.policy, SCHED_FIFO) << "a harness thread";
  expect_all(harness_threads, 45, "harness");
  expect_all(echo_threads, 45, "echo");
  expect_all(perception_threads, 30, "perception");
  expect_all(sim_threads, 40, "simulator");
  EXPECT_GE(sim_threads.size(), 3u);  // the loop, LCM's receive thread, llvmpipe's rasterizers
}

// The real pipeline for a few seconds: the JSON has exactly the documented
// shape, with finite numbers. (The figures themselves are for the long run.)
TEST(LatencyCli, ShortRunPrintsTheJsonShape) {
  char dir[] = "/tmp/vsgrasp_latency_test_XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const test::CommandResult r =
      test::RunTool("vsgrasp-latency", std::string("--seconds 3 --warmup 1 --json --out ") + dir);
  if (r.exit_code == 1 && r.err.find("another vsgrasp process is running") != std::string::npos)
    GTEST_SKIP() << "another pipeline is on the bus: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_object());
  std::vector<std::string> top;
  for (const auto& [k, v] : j.items()) top.push_back(k);
  std::sort(top.begin(), top.end());
  EXPECT_EQ(top,
            (std::vector<std::string>{"end_to_end", "floor", "hil", "overrun_fraction", "stages"}));
  EXPECT_EQ(j["hil"], false);
  for (const char* s : {kCaptureToPerceptionRx, kPerceptionDetect, kDetectionToController,
                        kControllerToCommand, kCommandToApplied, kRender, kImageTransport}) {
    ASSERT_TRUE(j["stages"].contains(s)) << s;
    const auto& st = j["stages"][s];
    EXPECT_EQ(st.size(), 4u);
    for (const char* k : {"p50_ms", "p90_ms", "p99_ms", "max_ms"}) {
      ASSERT_TRUE(st.contains(k) && st[k].is_number()) << s << "." << k;
      EXPECT_TRUE(std::isfinite(st[k].get<double>()));
      EXPECT_GE(st[k].get<double>(), -1.0) << s << "." << k;  // clocks are one host's
    }
    EXPECT_LE(st["p50_ms"].get<double>(), st["max_ms"].get<double>());
  }
  EXPECT_EQ(j["end_to_end"].size(), 3u);
  for (const char* k : {"p50_ms", "p99_ms", "max_ms"}) {
    ASSERT_TRUE(j["end_to_end"][k].is_number()) << k;
    EXPECT_GT(j["end_to_end"][k].get<double>(), 0);
  }
  for (const char* f : {"image", "detections", "command"}) {
    ASSERT_TRUE(j["floor"].contains(f)) << f;
    EXPECT_EQ(j["floor"][f].size(), 2u);
    EXPECT_GT(j["floor"][f]["p50_ms"].get<double>(), 0);
  }
  ASSERT_TRUE(j["overrun_fraction"].is_number());
  const double of = j["overrun_fraction"].get<double>();
  EXPECT_TRUE(of >= 0 && of <= 1);
  // The per-sample files and the histogram were written.
  for (const char* f :
       {"images.csv", "commands.csv", "controller.csv", "floor.csv", "latency_hist.png"}) {
    EXPECT_EQ(access((std::string(dir) + "/" + f).c_str(), R_OK), 0) << f;
  }
}

// --hil: the same measurement with the arm and base drivers between the
// simulator's lines and the controller; the base's commands are then applied
// by vsgrasp-base-driver (its trace), and the drivers' logs are in the folder.
TEST(LatencyCli, HilRunMeasuresThroughTheDrivers) {
  char dir[] = "/tmp/vsgrasp_latency_hil_test_XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const test::CommandResult r = test::RunTool(
      "vsgrasp-latency", std::string("--hil --seconds 3 --warmup 1 --json --out ") + dir);
  if (r.exit_code == 1 && r.err.find("another vsgrasp process is running") != std::string::npos)
    GTEST_SKIP() << "another pipeline is on the bus: " << r.err;
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["hil"], true);
  ASSERT_TRUE(j["stages"].contains(kCommandToApplied)) << r.out;
  EXPECT_GT(j["stages"][kCommandToApplied]["p50_ms"].get<double>(), 0.0);
  for (const char* f : {"arm_driver.log", "base_driver.log"}) {
    EXPECT_EQ(access((std::string(dir) + "/" + f).c_str(), R_OK), 0) << f;
  }
}

}  // namespace
}  // namespace vsgrasp::latency
