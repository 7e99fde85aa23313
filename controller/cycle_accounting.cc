#include "controller/cycle_accounting.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <utility>

namespace vsgrasp::controller_process {

double MonoMs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

CycleParts::CycleParts() {
  for (std::vector<float>& v : ms_) v.resize(kCapacity);
  trigger_.resize(kCapacity);
}

void CycleParts::Record(double total_ms, double drain_ms, double step_ms, double send_ms,
                        double between_ms, double lateness_ms, Trigger trigger,
                        bool ended_past_own_deadline) {
  const size_t i = static_cast<size_t>(n_ % kCapacity);
  ms_[kTotal][i] = static_cast<float>(total_ms);
  ms_[kDrain][i] = static_cast<float>(drain_ms);
  ms_[kStep][i] = static_cast<float>(step_ms);
  ms_[kSend][i] = static_cast<float>(send_ms);
  ms_[kBetween][i] = static_cast<float>(between_ms);
  ms_[kLateness][i] = static_cast<float>(lateness_ms);
  trigger_[i] = trigger;
  if (trigger == Trigger::kDetection) ++detection_cycles_;
  if (ended_past_own_deadline) ++past_own_deadline_;
  ++n_;
}

std::string CycleParts::Quantiles(const std::vector<float>& all, int trigger) const {
  const size_t n = static_cast<size_t>(std::min<long long>(n_, kCapacity));
  // Nearest rank, as LoopStats.
  std::vector<float> v;
  v.reserve(n);
  for (size_t i = 0; i < n; ++i)
    if (trigger < 0 || static_cast<int>(trigger_[i]) == trigger) v.push_back(all[i]);
  if (v.empty()) return std::string("none");
  std::sort(v.begin(), v.end());
  const size_t m = v.size();
  auto at = [&v, m](double p) {
    const size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(m)));
    return v[std::min(m - 1, k == 0 ? 0 : k - 1)];
  };
  char s[96];
  std::snprintf(s, sizeof(s), "%.3f / %.3f / %.3f / %.3f", at(0.5), at(0.99), at(0.999), v[m - 1]);
  return std::string(s);
}

std::string CycleParts::Describe(bool wake) const {
  const size_t n = static_cast<size_t>(std::min<long long>(n_, kCapacity));
  if (n == 0) return "no cycle";
  std::string line = "compute ms p50 / p99 / p99.9 / max over the last " + std::to_string(n) +
                     " cycles: " + Quantiles(ms_[kTotal], -1) + "; drain " +
                     Quantiles(ms_[kDrain], -1) + ", step " + Quantiles(ms_[kStep], -1) +
                     ", encode+send " + Quantiles(ms_[kSend], -1);
  if (!wake) return line;
  const int kT = static_cast<int>(Trigger::kTimer), kD = static_cast<int>(Trigger::kDetection);
  return line + "\nvsgrasp-controller: wake on detection: " + std::to_string(detection_cycles_) +
         " of " + std::to_string(n_) + " cycles ran on a detection, " +
         std::to_string(past_own_deadline_) +
         " of them ended after their own deadline; lateness ms (p50 / p99 / p99.9 / max) on a "
         "detection (from its arrival) " +
         Quantiles(ms_[kLateness], kD) + ", on the timer " + Quantiles(ms_[kLateness], kT) +
         "; messages handled between cycles, ms per cycle " + Quantiles(ms_[kBetween], -1);
}

CycleLog::CycleLog(std::string path) : path_(std::move(path)) {
  if (!path_.empty()) rows_.resize(kCapacity);
}

bool CycleLog::Write(std::int64_t period_us) const {
  if (!enabled()) return true;
  std::ofstream f(path_);
  f << "# period_us " << period_us << "\n";
  f << "period,trigger,deadline_utime,scheduled_utime,start_utime,end_utime,overrun,image_utime,"
       "detection_recv_utime,detection_handled_utime\n";
  const long long first = std::max(0LL, n_ - kCapacity);
  for (long long k = first; k < n_; ++k) {
    const Row& r = rows_[static_cast<size_t>(k % kCapacity)];
    f << r.period << ',' << (r.trigger == Trigger::kDetection ? "detection" : "timer") << ','
      << r.deadline_utime << ',' << r.scheduled_utime << ',' << r.start_utime << ',' << r.end_utime
      << ',' << (r.overrun ? 1 : 0) << ',' << r.image_utime << ',' << r.detection_recv_utime << ','
      << r.detection_handled_utime << '\n';
  }
  f.close();
  if (!f) std::fprintf(stderr, "vsgrasp-controller: cannot write --cycle-log %s\n", path_.c_str());
  return static_cast<bool>(f);
}

}  // namespace vsgrasp::controller_process
