#include "controller/wall_clock_loop.h"

#include <poll.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "common/runtime/runtime.h"

namespace vsgrasp::controller_process {
namespace {

timespec FromUtime(std::int64_t utime) {
  timespec ts;
  ts.tv_sec = utime / 1000000;
  ts.tv_nsec = (utime % 1000000) * 1000;
  return ts;
}

class WallClockLoop {
 public:
  WallClockLoop(lcm::LCM* lcm, const Inputs& inputs, ProcessCycle* cycle, std::int64_t period_us,
                bool wake_on_detection, const std::atomic<bool>& stop)
      : lcm_(lcm), inputs_(inputs), cycle_(cycle), period_us_(period_us), stop_(stop) {
    wake_ = wake_on_detection && OpenWake();
    std::fprintf(stderr, "vsgrasp-controller: %s\n",
                 wake_ ? "a period's cycle runs on a fresh detection, else at its deadline"
                       : "every cycle at its deadline (--no-wake-on-detection)");
  }
  ~WallClockLoop() {
    if (timer_fd_ >= 0) close(timer_fd_);
  }
  WallClockLoop(const WallClockLoop&) = delete;
  WallClockLoop& operator=(const WallClockLoop&) = delete;

  LoopEnd Run();

 private:
  // Wake-up on detections: a timerfd armed at each deadline, polled beside
  // LCM's descriptor. False, with a warning, when either is missing.
  bool OpenWake();
  // clock_nanosleep to `utime`, ending early on a stop only.
  void SleepUntil(std::int64_t utime) const;
  // The waits for the deadline, without and with wake-up; they fill in the
  // cycle's trigger, start and lateness. False: LCM failed.
  void WaitForDeadline(CycleTiming* t) const;
  bool WaitWithWake(CycleTiming* t) const;
  // One poll() of LCM's descriptor and the timer. False: poll failed.
  bool Poll(bool* readable, bool* timer_fired) const;

  lcm::LCM* lcm_;
  const Inputs& inputs_;
  ProcessCycle* cycle_;
  const std::int64_t period_us_;
  const std::atomic<bool>& stop_;
  bool wake_ = false;
  int lcm_fd_ = -1, timer_fd_ = -1;
  std::int64_t deadline_ = -1, first_deadline_ = -1;  // D_n and D_0
};

bool WallClockLoop::OpenWake() {
  lcm_fd_ = lcm_->getFileno();
  timer_fd_ = timerfd_create(CLOCK_REALTIME, TFD_CLOEXEC | TFD_NONBLOCK);
  if (timer_fd_ >= 0 && lcm_fd_ >= 0) return true;
  std::fprintf(stderr, "vsgrasp-controller: warning: no %s (%s); every cycle at its deadline\n",
               timer_fd_ < 0 ? "timerfd" : "LCM file descriptor", std::strerror(errno));
  if (timer_fd_ >= 0) close(timer_fd_);
  timer_fd_ = -1;
  return false;
}

LoopEnd WallClockLoop::Run() {
  LoopEnd end;
  end.wake_on_detection = wake_;
  while (!StopRequested(stop_)) {
    if (deadline_ < 0) deadline_ = first_deadline_ = runtime::WallUtime() + period_us_;
    CycleTiming t;
    t.period = (deadline_ - first_deadline_) / period_us_;
    t.deadline = deadline_;
    if (!wake_) {
      WaitForDeadline(&t);
    } else if (!WaitWithWake(&t)) {
      std::fprintf(stderr, "vsgrasp-controller: LCM error\n");
      end.lcm_failed = true;
      break;
    }
    // A stop during the wait ends the loop without a cycle off the grid: the
    // final zero command follows at once.
    if (StopRequested(stop_)) break;
    if (!cycle_->Run(t, lcm_)) {
      std::fprintf(stderr, "vsgrasp-controller: LCM error\n");
      end.lcm_failed = true;
      break;
    }
    deadline_ = NextDeadline(deadline_, runtime::WallUtime(), period_us_);
  }
  return end;
}

void WallClockLoop::SleepUntil(std::int64_t utime) const {
  const timespec ts = FromUtime(utime);
  while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (StopRequested(stop_)) break;
  }
}

void WallClockLoop::WaitForDeadline(CycleTiming* t) const {
  SleepUntil(deadline_);
  t->started = runtime::WallUtime();
  t->scheduled = deadline_;
  t->lateness_ms = (t->started - deadline_) * 1e-3;
}

bool WallClockLoop::WaitWithWake(CycleTiming* t) const {
  // Period n is [D_n - T, D_n). After an early cycle the previous period
  // lasts until D_n - T: no cycle of this one before it.
  const std::int64_t period_start = deadline_ - period_us_;
  if (runtime::WallUtime() < period_start) SleepUntil(period_start);
  itimerspec due{};
  due.it_value = FromUtime(deadline_);
  timerfd_settime(timer_fd_, TFD_TIMER_ABSTIME, &due, nullptr);  // valid fd and time: cannot fail
  bool readable = true, timer_fired = false;
  for (;;) {
    if (readable) {
      const double a = MonoMs();
      if (runtime::DrainLcm(*lcm_) < 0) return false;
      t->between_ms += MonoMs() - a;
    }
    t->started = runtime::WallUtime();
    // Fresher than what the last cycle took in, and handled before the
    // deadline: this period's cycle runs for it, now.
    if (inputs_.in.detections.image_utime > cycle_->traced_image_utime() &&
        inputs_.detection_handled_utime < deadline_) {
      t->trigger = Trigger::kDetection;
      t->scheduled = std::max(inputs_.detection_recv_utime, period_start);
      break;
    }
    if (t->started >= deadline_ || timer_fired || StopRequested(stop_)) break;
    if (!Poll(&readable, &timer_fired)) return false;
  }
  if (t->trigger == Trigger::kTimer) t->scheduled = deadline_;
  t->lateness_ms = std::max<std::int64_t>(0, t->started - t->scheduled) * 1e-3;
  return true;
}

bool WallClockLoop::Poll(bool* readable, bool* timer_fired) const {
  pollfd fds[2] = {{lcm_fd_, POLLIN, 0}, {timer_fd_, POLLIN, 0}};
  const int r = poll(fds, 2, -1);  // the armed timer ends it by the deadline
  if (r < 0 && errno != EINTR) {
    std::fprintf(stderr, "vsgrasp-controller: poll: %s\n", std::strerror(errno));
    return false;
  }
  *readable = r > 0 && (fds[0].revents & POLLIN) != 0;
  if (r > 0 && (fds[1].revents & POLLIN) != 0) {
    std::uint64_t expirations = 0;
    // Expired: the deadline is here even should the clock have been set back since.
    *timer_fired = read(timer_fd_, &expirations, sizeof(expirations)) == sizeof(expirations) &&
                   expirations > 0;
  }
  return true;
}

}  // namespace

LoopEnd RunWallClockLoop(lcm::LCM* lcm, const Inputs& inputs, ProcessCycle* cycle,
                         std::int64_t period_us, bool wake_on_detection,
                         const std::atomic<bool>& stop) {
  WallClockLoop loop(lcm, inputs, cycle, period_us, wake_on_detection, stop);
  return loop.Run();
}

}  // namespace vsgrasp::controller_process
