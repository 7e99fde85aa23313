// runtime::EnterRealtime (realtime.h): priority 0 changes nothing; the calling
// thread's scope raises that thread only (and what it creates afterwards); the
// process scope raises every thread at SCHED_OTHER and leaves the ones that
// lowered themselves; refusals come back as one-line warnings. Where SCHED_FIFO
// is not permitted the refusal is what is checked. Each case runs in threads
// of its own and returns them to normal priority, so the test's main thread
// keeps its policy.

#include "common/runtime/realtime.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <string>
#include <thread>

namespace vsgrasp::runtime {
namespace {

int Tid() { return static_cast<int>(syscall(SYS_gettid)); }

int PolicyOf(int tid) { return sched_getscheduler(tid); }

int PriorityOf(int tid) {
  sched_param sp{};
  sched_getparam(tid, &sp);
  return sp.sched_priority;
}

// A thread that waits until released, its tid known.
class Sleeper {
 public:
  explicit Sleeper(int policy = SCHED_OTHER) {
    thread_ = std::thread([this, policy] {
      if (policy != SCHED_OTHER) {
        sched_param sp{};
        sched_setscheduler(0, policy, &sp);
      }
      tid_ = Tid();
      while (!release_) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    while (tid_ == 0) std::this_thread::yield();
  }
  ~Sleeper() {
    release_ = true;
    thread_.join();
  }
  int tid() const { return tid_; }

 private:
  std::atomic<int> tid_{0};
  std::atomic<bool> release_{false};
  std::thread thread_;
};

TEST(RealtimeTest, PriorityZeroChangesNothing) {
  RealtimeRequest r;
  r.priority = 0;
  r.threads = ThreadScope::kProcess;
  r.memory = MemoryLock::kAll;
  const RealtimeStatus s = EnterRealtime(r);
  EXPECT_EQ(s.priority, 0);
  EXPECT_FALSE(s.memory_locked);
  EXPECT_EQ(s.memory_errno, 0);
  EXPECT_EQ(s.threads_raised, 0);
  EXPECT_EQ(s.sched_errno, 0);
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_EQ(PolicyOf(0), SCHED_OTHER);
}

TEST(RealtimeTest, TheCallingThreadScopeRaisesThatThreadAndWhatItStartsAfterwards) {
  Sleeper sibling;
  RealtimeStatus s;
  int self_policy = -1, self_priority = -1, child_policy = -1, child_priority = -1;
  std::thread t([&] {
    RealtimeRequest r;
    r.priority = 2;
    r.threads = ThreadScope::kCallingThread;
    r.memory = MemoryLock::kNone;
    s = EnterRealtime(r);
    self_policy = PolicyOf(0);
    self_priority = PriorityOf(0);
    std::thread child([&] {
      child_policy = PolicyOf(0);
      child_priority = PriorityOf(0);
    });
    child.join();
  });
  t.join();
  EXPECT_FALSE(s.memory_locked);  // MemoryLock::kNone
  EXPECT_EQ(PolicyOf(sibling.tid()), SCHED_OTHER);
  EXPECT_EQ(PolicyOf(0), SCHED_OTHER);
  if (s.sched_errno != 0) {
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_EQ(s.warnings[0].rfind("SCHED_FIFO not allowed (", 0), 0u) << s.warnings[0];
    EXPECT_NE(s.warnings[0].find("running at normal priority"), std::string::npos);
    EXPECT_EQ(self_policy, SCHED_OTHER);
    GTEST_SKIP() << "SCHED_FIFO not permitted: checked the refusal only";
  }
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_EQ(s.threads_raised, 1);
  EXPECT_EQ(self_policy, SCHED_FIFO);
  EXPECT_EQ(self_priority, 2);
  EXPECT_EQ(child_policy, SCHED_FIFO);
  EXPECT_EQ(child_priority, 2);
}

TEST(RealtimeTest, TheProcessScopeRaisesEveryNormalThreadAndLowersThemBack) {
  Sleeper normal;
  Sleeper batch(SCHED_BATCH);
  ASSERT_EQ(PolicyOf(batch.tid()), SCHED_BATCH);
  RealtimeRequest r;
  r.priority = 3;
  r.threads = ThreadScope::kProcess;
  r.memory = MemoryLock::kNone;
  const RealtimeStatus s = EnterRealtime(r);
  const int normal_policy = PolicyOf(normal.tid()), normal_priority = PriorityOf(normal.tid());
  const int main_policy = PolicyOf(0), batch_policy = PolicyOf(batch.tid());
  const int lowered = LowerThreadsToNormal();
  EXPECT_EQ(PolicyOf(0), SCHED_OTHER);
  EXPECT_EQ(PolicyOf(normal.tid()), SCHED_OTHER);
  if (s.sched_errno != 0) {
    ASSERT_FALSE(s.warnings.empty());
    EXPECT_NE(s.warnings.back().find("SCHED_FIFO not allowed"), std::string::npos)
        << s.warnings.back();
    GTEST_SKIP() << "SCHED_FIFO not permitted: checked the refusal only";
  }
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_GE(s.threads_raised, 2);  // this thread and the sleeper, at least
  EXPECT_EQ(main_policy, SCHED_FIFO);
  EXPECT_EQ(normal_policy, SCHED_FIFO);
  EXPECT_EQ(normal_priority, 3);
  EXPECT_EQ(batch_policy, SCHED_BATCH) << "a thread that lowered itself is left as it is";
  EXPECT_EQ(lowered, s.threads_raised);
}

TEST(RealtimeTest, AnImpossiblePriorityIsAWarningNotAnError) {
  RealtimeStatus s;
  std::thread t([&] {
    RealtimeRequest r;
    r.priority = 100;
    r.memory = MemoryLock::kNone;
    s = EnterRealtime(r);
  });
  t.join();
  EXPECT_EQ(s.sched_errno, EINVAL);
  EXPECT_EQ(s.threads_raised, 0);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_EQ(s.warnings[0], "SCHED_FIFO not allowed (Invalid argument); running at normal priority");
}

TEST(RealtimeTest, OrWarnPrintsEachRefusalAsTheProcessesLine) {
  RealtimeStatus s;
  std::string printed;
  std::thread t([&] {
    RealtimeRequest r;
    r.priority = 100;
    r.memory = MemoryLock::kNone;
    ::testing::internal::CaptureStderr();
    s = EnterRealtimeOrWarn(r, "vsgrasp-test");
    printed = ::testing::internal::GetCapturedStderr();
  });
  t.join();
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_EQ(printed, "vsgrasp-test: warning: " + s.warnings[0] + "\n");
  ::testing::internal::CaptureStderr();
  EnterRealtimeOrWarn(RealtimeRequest{}, "vsgrasp-test");  // priority 0: nothing to refuse
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(RealtimeTest, MemoryIsLockedOrTheRefusalSaysWhy) {
  RealtimeStatus s;
  std::thread t([&] {
    RealtimeRequest r;
    r.priority = 1;
    r.memory = MemoryLock::kOnFault;
    s = EnterRealtime(r);
  });
  t.join();
  munlockall();
  if (s.memory_locked) {
    EXPECT_EQ(s.memory_errno, 0);
    for (const std::string& w : s.warnings) EXPECT_EQ(w.find("mlockall"), std::string::npos) << w;
  } else {
    EXPECT_NE(s.memory_errno, 0);
    ASSERT_FALSE(s.warnings.empty());
    EXPECT_EQ(s.warnings[0].rfind("mlockall not allowed (", 0), 0u) << s.warnings[0];
    EXPECT_NE(s.warnings[0].find("memory may page"), std::string::npos);
  }
}

}  // namespace
}  // namespace vsgrasp::runtime
