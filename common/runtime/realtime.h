#pragma once

// Real-time scheduling for the processes: memory locked and SCHED_FIFO, either
// for the calling thread or for every thread of the process.
//
// The pipeline's priorities (tools/latency/README.md, "Real-time scheduling"):
// controller 50 (its sender thread 49), the arm and base drivers 48, latency
// harness 45, simulator 40 (it stands for the robot's hardware and camera),
// perception 30. Each process
// takes --rt-priority P, 0 for normal scheduling.
//
// Nothing here prints: EnterRealtime says what it did and gives, for each thing
// the system refused, one line for the process to print after its name (the
// run goes on at normal priority; a refusal is a warning, never an error).

#include <cstdint>
#include <string>
#include <vector>

namespace vsgrasp::runtime {

enum class MemoryLock : std::int8_t {
  kNone,  ///< memory as it is
  kAll,   ///< mlockall(MCL_CURRENT | MCL_FUTURE): every page mapped now or later, loaded at once
  /// ... | MCL_ONFAULT: each page locked when first touched, so the pages of the
  /// libraries a process maps but never reads (100 MB of libLLVM and Mesa in
  /// the simulator) stay unloaded.
  kOnFault,
};

enum class ThreadScope : std::int8_t {
  /// The calling thread only; the threads it creates afterwards inherit its
  /// policy (LCM's receive thread at the first subscription, a PublishQueue's
  /// sender, which takes one priority less).
  kCallingThread,
  /// Every thread of the process that runs at SCHED_OTHER now (the threads
  /// libraries started before main, llvmpipe's rasterizers, LCM's receive
  /// thread); threads that lowered themselves (SCHED_BATCH, SCHED_IDLE) are
  /// left as they are. Threads created later inherit from their creator.
  kProcess,
};

struct RealtimeRequest {
  /// SCHED_FIFO priority, 1 to 99. 0: normal scheduling; nothing is changed
  /// (memory included).
  int priority = 0;
  ThreadScope threads = ThreadScope::kCallingThread;
  MemoryLock memory = MemoryLock::kOnFault;
};

struct RealtimeStatus {
  int priority = 0;            ///< as requested
  bool memory_locked = false;  ///< mlockall succeeded (false with MemoryLock::kNone)
  int memory_errno = 0;        ///< mlockall's errno when refused
  int threads_raised = 0;      ///< threads now at SCHED_FIFO `priority`
  int sched_errno = 0;         ///< the errno of the last refusal, 0 when none
  /// One line per refusal, e.g. "SCHED_FIFO not allowed (Operation not
  /// permitted); running at normal priority"; empty when all was granted.
  std::vector<std::string> warnings;
};

/// Locks memory and sets SCHED_FIFO as `request` asks (nothing at priority 0).
RealtimeStatus EnterRealtime(const RealtimeRequest& request);

/// EnterRealtime, then each warning on stderr as "<process>: warning: <warning>",
/// the one line a process prints for each refusal (the run goes on at normal
/// priority).
RealtimeStatus EnterRealtimeOrWarn(const RealtimeRequest& request, const char* process);

/// Raises every thread of this process that runs at SCHED_OTHER to SCHED_FIFO
/// `priority` (ThreadScope::kProcess). Returns how many were raised;
/// `*failed_errno` is the errno of the last refusal (or of reading the thread
/// list), else 0.
int RaiseThreadsToFifo(int priority, int* failed_errno);

/// Every SCHED_FIFO or SCHED_RR thread of this process back to SCHED_OTHER.
/// Returns how many.
int LowerThreadsToNormal();

}  // namespace vsgrasp::runtime
