#pragma once

// Runs an in-process loop (ControllerProcess, PerceptionProcess: any class
// with Run() and a thread-safe Stop()) on the calling thread under a
// watchdog, so that a loop that stalls fails its test instead of hanging it.

#include <atomic>
#include <chrono>
#include <lcm/lcm-cpp.hpp>
#include <thread>

namespace vsgrasp::test {

template <typename Summary>
struct WatchedRun {
  Summary summary;         // what Run() returned
  bool timed_out = false;  // the watchdog had to Stop() it
};

/// process->Run() on this thread; a watchdog thread, checking every 50 ms,
/// calls process->Stop() once `timeout` has passed without Run returning.
/// Then handles every message still queued on `lcm` (what the process
/// published after its loop ended: the final zero command and heartbeat).
template <typename Process>
auto RunWithWatchdog(Process* process, lcm::LCM* lcm, std::chrono::milliseconds timeout)
    -> WatchedRun<decltype(process->Run())> {
  constexpr std::chrono::milliseconds kCheck(50);
  const long long checks = timeout / kCheck;
  std::atomic<bool> finished{false}, timed_out{false};
  std::thread watchdog([&] {
    for (long long i = 0; i < checks && !finished; ++i) std::this_thread::sleep_for(kCheck);
    if (!finished) {
      timed_out = true;
      process->Stop();
    }
  });
  WatchedRun<decltype(process->Run())> run;
  run.summary = process->Run();
  finished = true;
  watchdog.join();
  run.timed_out = timed_out;
  while (lcm->handleTimeout(0) > 0) {
  }
  return run;
}

}  // namespace vsgrasp::test
