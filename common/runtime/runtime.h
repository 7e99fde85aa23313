#pragma once

// What every vsgrasp process needs to live on the LCM protocol: opening LCM on
// the project's URL, draining it without blocking, a SIGINT/SIGTERM stop flag,
// heartbeats, and a clock that is the wall clock or, when the simulator runs
// --fast, the simulated time published on SIM_CLOCK.
//
// Ownership: every object here borrows the lcm::LCM it is given; the caller
// keeps it alive longer than the object.

#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "vsgrasp_lcm/heartbeat_t.hpp"
#include "vsgrasp_lcm/sim_clock_t.hpp"

namespace vsgrasp::runtime {

/// The URL processes use: $LCM_DEFAULT_URL when set, else channels::kDefaultLcmUrl.
std::string LcmUrl();

/// Opens LCM on LcmUrl(). Throws std::runtime_error with the URL when LCM cannot
/// start (for example no multicast route: see PLATFORM.md).
std::unique_ptr<lcm::LCM> OpenLcm();

/// Waits up to `timeout_ms` for one message and handles it. Returns 1 when one
/// was handled, 0 on timeout or when a signal (a stop request) interrupted the
/// wait, -1 on an LCM error. Use it where messages must be taken one at a time,
/// e.g. to stop exactly at a SIM_CLOCK tick.
int HandleOne(lcm::LCM& lcm, int timeout_ms);

/// Handles every message already queued, without blocking. Returns how many were
/// handled, or -1 on an LCM error.
int DrainLcm(lcm::LCM& lcm);

/// Waits up to `timeout_ms` for messages, then drains the rest. Returns the
/// number handled, or -1 on an LCM error.
int HandleFor(lcm::LCM& lcm, int timeout_ms);

/// Asks the kernel to drop, before they are copied into this process, the udpm
/// datagrams its subscriptions would discard. Every member of the multicast group
/// receives every message on it, its own included: the simulator's receive socket
/// was woken for each of its own SIM_CLOCK ticks (1000 per simulated second) and
/// copied each of its own 921,600-byte images twice (the kernel's copy, then LCM's
/// reassembly), only for LCM to drop them for want of a subscriber.
///
/// Attaches a classic BPF socket filter to the receive socket of the one lcm::LCM
/// of this process that subscribes on `url` (LCM creates that socket, bound to the
/// URL's port, at the first subscription: lcm_udpm.c allocates its receive side
/// only on subscribe, handle or getFileno, so a publish-only lcm::LCM has none).
/// It passes
///  - a message in one datagram (LCM's short format) whose channel is exactly one
///    of `channels`;
///  - every datagram of a fragmented message of at most `max_fragments` datagrams
///    (about 64 KB each), whatever its channel (only the first one names it; LCM
///    discards the unsubscribed ones after reassembly, as without the filter);
/// and drops the rest: other channels' short messages and any message of more
/// than `max_fragments` datagrams, which a subscriber to `channels` therefore never
/// receives. Call it after subscribing (LCM's start-up self-test message must get
/// through), with every channel subscribed to. LCM's sockets are not close-on-exec,
/// so a process started by another LCM process (the launcher, a test) holds its
/// parent's receive socket too, shared with the parent: list those in `not_these`
/// (UdpmReceiveSockets before opening LCM), so the filter never lands on them.
/// Returns "" when the filter is attached, else why not (not udpm, no receive
/// socket, more than one, or the kernel refused); the process then receives as
/// before, so the filter only ever saves work.
std::string FilterUdpmReceive(const std::string& url, const std::vector<std::string>& channels,
                              int max_fragments, const std::vector<int>& not_these = {});

/// The datagram sockets this process holds that are bound to the port of the
/// udpm `url` (LCM receive sockets, its own or inherited); empty for other URLs.
std::vector<int> UdpmReceiveSockets(const std::string& url);

/// Installs SIGINT and SIGTERM handlers that set a flag (and nothing else, so
/// they are async-signal-safe). Call once at start-up.
void InstallStopHandlers();
/// True once SIGINT or SIGTERM arrived.
bool StopRequested();
/// Sets the flag by hand (tests, or a process ending itself).
void RequestStop();

/// Microseconds on CLOCK_REALTIME, the protocol's time base.
int64_t WallUtime();

/// Publishes heartbeat_t on HEARTBEAT_<process> at `rate_hz` (5 Hz by default).
class HeartbeatPublisher {
 public:
  HeartbeatPublisher(lcm::LCM* lcm, std::string process, double rate_hz = 5.0);

  /// State and figures reported from the next heartbeat on.
  void SetState(int8_t state, std::string message = "");
  void SetLoopStats(double loop_rate_hz, int64_t overruns);
  void CountError() { ++errors_; }
  int64_t errors() const { return errors_; }

  /// Publishes when one is due at `now_utime` (or always when `force`).
  void Tick(int64_t now_utime, bool force = false);
  /// Tick's bookkeeping without the publishing: the heartbeat due at
  /// `now_utime` (or now when `force`), for the caller to publish on
  /// channel() its own way (a PublishQueue), or nullptr when none is due.
  const vsgrasp_lcm::heartbeat_t* Due(int64_t now_utime, bool force = false);

  const std::string& channel() const { return channel_; }

 private:
  lcm::LCM* lcm_;
  std::string channel_;
  int64_t period_us_;
  int64_t next_utime_ = 0;
  vsgrasp_lcm::heartbeat_t msg_{};
  int64_t errors_ = 0;
  int64_t sent_ = 0;
};

/// The protocol's time: the wall clock, or SIM_CLOCK when `use_sim_clock`. In
/// sim mode, NowUtime() is the newest tick's time (-1 before the first), and
/// Acknowledge() answers that tick on SIM_CLOCK_ACK, which the simulator waits
/// for when it was started with --sync <process>.
class Clock {
 public:
  Clock(lcm::LCM* lcm, bool use_sim_clock, std::string process);
  ~Clock();
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;

  bool is_sim() const { return sim_; }
  int64_t NowUtime() const;
  int64_t tick() const { return tick_; }
  /// Acknowledges the newest tick (sim mode only; a no-op on the wall clock).
  void Acknowledge();

 private:
  void OnTick(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::sim_clock_t* msg);

  lcm::LCM* lcm_;
  bool sim_;
  std::string process_;
  lcm::Subscription* subscription_ = nullptr;
  int64_t sim_utime_ = -1;
  int64_t tick_ = -1;
  int64_t acked_tick_ = -1;
};

}  // namespace vsgrasp::runtime
