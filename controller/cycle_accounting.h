#pragma once

// The controller process's record of its cycles, beside LoopStats' sliding
// window (lcm_convert.h) that SERVO_STATUS reports: CycleParts for the exit
// lines, CycleLog for --cycle-log. What the figures mean: controller_process.h,
// "Accounting". Internal to the process (controller_process.cc and the loops).

#include <cstdint>
#include <string>
#include <vector>

namespace vsgrasp::controller_process {

/// Why a wall-clock cycle ran when it did.
enum class Trigger : std::int8_t { kTimer = 0, kDetection = 1 };

/// Milliseconds on CLOCK_MONOTONIC: the cycle's parts are timed with it.
double MonoMs();

/// The cycle's compute time and its parts, kept for the exit line: preallocated,
/// the newest kCapacity cycles (exact, where SERVO_STATUS has windows' top 2).
/// With wake-up on detections also the handling of messages between cycles and
/// the wake-up lateness of each kind of cycle.
class CycleParts {
 public:
  static constexpr int kCapacity = 1 << 16;  // 11 minutes at 100 Hz
  enum Part { kTotal, kDrain, kStep, kSend, kBetween, kLateness, kParts };
  CycleParts();
  void Record(double total_ms, double drain_ms, double step_ms, double send_ms, double between_ms,
              double lateness_ms, Trigger trigger, bool ended_past_own_deadline);
  long long detection_cycles() const { return detection_cycles_; }
  /// The exit line (two with `wake`: the detection cycles' figures too).
  std::string Describe(bool wake) const;

 private:
  /// p50 / p99 / p99.9 / max of `all` over the cycles of `trigger` (any: -1).
  std::string Quantiles(const std::vector<float>& all, int trigger) const;

  std::vector<float> ms_[kParts];
  std::vector<Trigger> trigger_;
  long long n_ = 0, detection_cycles_ = 0, past_own_deadline_ = 0;
};

/// --cycle-log: what each wall-clock cycle was, for tests and diagnosis.
/// Preallocated (only when asked for), the newest kCapacity cycles, written at exit.
class CycleLog {
 public:
  struct Row {
    std::int64_t period;           // n: the deadline is D_0 + n T
    std::int64_t deadline_utime;   // D_n
    std::int64_t scheduled_utime;  // D_n (timer) or max(arrival, D_n - T) (detection)
    std::int64_t start_utime;      // when the wait ended and the cycle began
    std::int64_t end_utime;        // its last command enqueued
    std::int64_t image_utime;      // the detections it was given (0: none yet)
    std::int64_t detection_recv_utime, detection_handled_utime;  // of those detections
    Trigger trigger;
    bool overrun;
  };
  static constexpr int kCapacity = 1 << 16;
  /// "": no log (every call a no-op).
  explicit CycleLog(std::string path);
  bool enabled() const { return !path_.empty(); }
  void Record(const Row& r) {
    if (!enabled()) return;
    rows_[static_cast<size_t>(n_ % kCapacity)] = r;
    ++n_;
  }
  /// Writes the CSV; false (and a line on stderr) when the file cannot be written.
  bool Write(std::int64_t period_us) const;

 private:
  std::string path_;
  std::vector<Row> rows_;
  long long n_ = 0;
};

}  // namespace vsgrasp::controller_process
