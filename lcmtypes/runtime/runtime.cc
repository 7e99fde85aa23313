#include "lcmtypes/runtime/runtime.h"

#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <stdexcept>

#include "lcmtypes/channels.h"
#include "vsgrasp_lcm/sim_clock_ack_t.hpp"

namespace vsgrasp::runtime {

namespace {
// lock-free so the signal handler may touch it.
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void OnStopSignal(int) { g_stop.store(true); }
}  // namespace

std::string LcmUrl() {
  const char* env = std::getenv("LCM_DEFAULT_URL");
  return (env != nullptr && env[0] != '\0') ? std::string(env)
                                            : std::string(channels::kDefaultLcmUrl);
}

std::unique_ptr<lcm::LCM> OpenLcm() {
  const std::string url = LcmUrl();
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) {
    throw std::runtime_error(
        "cannot open LCM on '" + url +
        "' (is there a multicast route? try: ip route add 224.0.0.0/4 dev lo)");
  }
  return lcm;
}

int HandleOne(lcm::LCM& lcm, int timeout_ms) {
  errno = 0;
  const int r = lcm.handleTimeout(timeout_ms);
  // handleTimeout passes select()'s -1 through when a signal interrupts the
  // wait; that is SIGTERM arriving, not a broken LCM, and the caller's loop
  // sees StopRequested() next.
  if (r < 0 && errno == EINTR) return 0;
  return r < 0 ? -1 : (r > 0 ? 1 : 0);
}

int DrainLcm(lcm::LCM& lcm) {
  int handled = 0;
  for (;;) {
    const int r = HandleOne(lcm, 0);
    if (r < 0) return -1;
    if (r == 0) return handled;
    ++handled;
  }
}

int HandleFor(lcm::LCM& lcm, int timeout_ms) {
  const int r = HandleOne(lcm, timeout_ms);
  if (r < 0) return -1;
  if (r == 0) return 0;
  const int rest = DrainLcm(lcm);
  return rest < 0 ? -1 : 1 + rest;
}

void InstallStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() { return g_stop.load(); }
void RequestStop() { g_stop.store(true); }

int64_t WallUtime() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

HeartbeatPublisher::HeartbeatPublisher(lcm::LCM* lcm, std::string process, double rate_hz)
    : lcm_(lcm),
      channel_(std::string(channels::kHeartbeatPrefix) + process),
      period_us_(static_cast<int64_t>(1e6 / rate_hz)) {
  msg_.process = std::move(process);
  msg_.pid = static_cast<int32_t>(getpid());
  msg_.state = vsgrasp_lcm::heartbeat_t::STATE_STARTING;
}

void HeartbeatPublisher::SetState(int8_t state, std::string message) {
  msg_.state = state;
  msg_.message = std::move(message);
}

void HeartbeatPublisher::SetLoopStats(double loop_rate_hz, int64_t overruns) {
  msg_.loop_rate_hz = loop_rate_hz;
  msg_.overruns = overruns;
}

void HeartbeatPublisher::Tick(int64_t now_utime, bool force) {
  if (!force && now_utime < next_utime_) return;
  // Stay on the period grid, but never try to catch up a backlog.
  next_utime_ = (now_utime - next_utime_ > period_us_) ? now_utime + period_us_
                                                       : next_utime_ + period_us_;
  msg_.utime = now_utime;
  msg_.errors = errors_;
  lcm_->publish(channel_, &msg_);
  ++msg_.seq;
}

Clock::Clock(lcm::LCM* lcm, bool use_sim_clock, std::string process)
    : lcm_(lcm), sim_(use_sim_clock), process_(std::move(process)) {
  if (sim_) subscription_ = lcm_->subscribe(channels::kSimClock, &Clock::OnTick, this);
}

Clock::~Clock() {
  if (subscription_ != nullptr) lcm_->unsubscribe(subscription_);
}

int64_t Clock::NowUtime() const { return sim_ ? sim_utime_ : WallUtime(); }

void Clock::OnTick(const lcm::ReceiveBuffer*, const std::string&,
                   const vsgrasp_lcm::sim_clock_t* msg) {
  // Ticks only move forward; a replayed or stale tick is ignored.
  if (msg->tick <= tick_) return;
  tick_ = msg->tick;
  sim_utime_ = msg->utime;
}

void Clock::Acknowledge() {
  if (!sim_ || tick_ < 0 || tick_ == acked_tick_) return;
  vsgrasp_lcm::sim_clock_ack_t ack{};
  ack.utime = sim_utime_;
  ack.tick = tick_;
  ack.process = process_;
  lcm_->publish(channels::kSimClockAck, &ack);
  acked_tick_ = tick_;
}

}  // namespace vsgrasp::runtime
