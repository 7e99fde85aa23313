#include "common/runtime/realtime.h"

#include <dirent.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace vsgrasp::runtime {
namespace {

// Calls f(tid) for every thread of this process; false when the list cannot be read.
template <typename F>
bool ForEachThread(F f) {
  DIR* tasks = opendir("/proc/self/task");
  if (tasks == nullptr) return false;
  while (const dirent* e = readdir(tasks)) {
    const int tid = std::atoi(e->d_name);
    if (tid > 0) f(tid);
  }
  closedir(tasks);
  return true;
}

}  // namespace

int RaiseThreadsToFifo(int priority, int* failed_errno) {
  int raised = 0;
  *failed_errno = 0;
  const bool listed = ForEachThread([&](int tid) {
    if (sched_getscheduler(tid) != SCHED_OTHER) return;
    sched_param sp{};
    sp.sched_priority = priority;
    if (sched_setscheduler(tid, SCHED_FIFO, &sp) == 0) {
      ++raised;
    } else {
      *failed_errno = errno;
    }
  });
  if (!listed) *failed_errno = errno;
  return raised;
}

int LowerThreadsToNormal() {
  int lowered = 0;
  ForEachThread([&](int tid) {
    const int policy = sched_getscheduler(tid);
    if (policy != SCHED_FIFO && policy != SCHED_RR) return;
    sched_param sp{};
    if (sched_setscheduler(tid, SCHED_OTHER, &sp) == 0) ++lowered;
  });
  return lowered;
}

RealtimeStatus EnterRealtime(const RealtimeRequest& request) {
  RealtimeStatus s;
  s.priority = request.priority;
  if (request.priority <= 0) return s;

  if (request.memory != MemoryLock::kNone) {
    int flags = MCL_CURRENT | MCL_FUTURE;
    if (request.memory == MemoryLock::kOnFault) flags |= MCL_ONFAULT;
    if (mlockall(flags) == 0) {
      s.memory_locked = true;
    } else {
      s.memory_errno = errno;
      s.warnings.push_back(std::string("mlockall not allowed (") + std::strerror(s.memory_errno) +
                           "); memory may page");
    }
  }

  if (request.threads == ThreadScope::kCallingThread) {
    sched_param sp{};
    sp.sched_priority = request.priority;
    // pid 0: the calling thread (Linux schedules threads, not processes).
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
      s.threads_raised = 1;
    } else {
      s.sched_errno = errno;
    }
  } else {
    s.threads_raised = RaiseThreadsToFifo(request.priority, &s.sched_errno);
  }
  if (s.sched_errno != 0) {
    s.warnings.push_back(
        std::string("SCHED_FIFO not allowed (") + std::strerror(s.sched_errno) + "); " +
        (s.threads_raised > 0 ? "some threads at normal priority" : "running at normal priority"));
  }
  return s;
}

RealtimeStatus EnterRealtimeOrWarn(const RealtimeRequest& request, const char* process) {
  RealtimeStatus status = EnterRealtime(request);
  for (const std::string& w : status.warnings)
    std::fprintf(stderr, "%s: warning: %s\n", process, w.c_str());
  return status;
}

}  // namespace vsgrasp::runtime
