#include "common/runtime/runtime.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <linux/filter.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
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

namespace {

// LCM 1.3's udpm wire format (lcm_udpm.c): a datagram starts with a 4-byte magic;
// the short format ("LC02") follows it with a sequence number and the channel name,
// NUL-terminated; the fragment format ("LC03") with sequence number, message size,
// fragment offset, fragment number and the number of fragments (uint16 at byte 18).
// A UDP socket filter sees the datagram from its UDP header (8 bytes) on.
constexpr uint32_t kLcmMagicShort = 0x4c433032;
constexpr uint32_t kLcmMagicLong = 0x4c433033;
constexpr uint32_t kUdpHeader = 8;
constexpr uint32_t kShortChannelAt = kUdpHeader + 8;
constexpr uint32_t kFragmentCountAt = kUdpHeader + 18;

// Parses "udpm://A.B.C.D:PORT?..." (LCM's defaults for what is missing).
bool ParseUdpmUrl(const std::string& url, in_addr* group, uint16_t* port_host) {
  const std::string scheme = "udpm://";
  if (url.compare(0, scheme.size(), scheme) != 0) return false;
  std::string network = url.substr(scheme.size());
  network = network.substr(0, network.find('?'));
  std::string address = network.substr(0, network.find(':'));
  if (address.empty()) address = "239.255.76.67";
  if (inet_aton(address.c_str(), group) == 0) return false;
  *port_host = 7667;
  const size_t colon = network.find(':');
  if (colon != std::string::npos) {
    char* end = nullptr;
    const long port = std::strtol(network.c_str() + colon + 1, &end, 10);
    if (end == network.c_str() + colon + 1 || port <= 0 || port > 65535) return false;
    *port_host = static_cast<uint16_t>(port);
  }
  return true;
}

// The program: accept = keep the whole datagram, 0 = drop.
std::vector<sock_filter> UdpmFilterProgram(const std::vector<std::string>& channels,
                                           int max_fragments) {
  constexpr uint32_t kAccept = 0xffffffffu;
  // Each channel: its name and the terminating NUL compared in 4-, 2- and 1-byte
  // loads (BPF loads are big-endian, the order the bytes have in the datagram).
  struct Load {
    uint16_t size_code;
    uint32_t offset, value;
  };
  std::vector<std::vector<Load>> names;
  for (const std::string& c : channels) {
    const std::string bytes = c + '\0';
    std::vector<Load> loads;
    size_t i = 0;
    while (i < bytes.size()) {
      const size_t n = bytes.size() - i >= 4 ? 4 : (bytes.size() - i >= 2 ? 2 : 1);
      uint32_t v = 0;
      for (size_t k = 0; k < n; ++k) v = (v << 8) | static_cast<uint8_t>(bytes[i + k]);
      loads.push_back({static_cast<uint16_t>(n == 4 ? BPF_W : (n == 2 ? BPF_H : BPF_B)),
                       static_cast<uint32_t>(kShortChannelAt + i), v});
      i += n;
    }
    names.push_back(loads);
  }
  std::vector<sock_filter> p;
  // 0: magic; 1: short -> the channel tests (at 5); 2: fragment -> 3, else drop.
  p.push_back(BPF_STMT(BPF_LD | BPF_W | BPF_ABS, kUdpHeader));
  p.push_back(BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, kLcmMagicShort, 3, 0));
  p.push_back(BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, kLcmMagicLong, 0, 1));
  p.push_back(BPF_STMT(BPF_LD | BPF_H | BPF_ABS, kFragmentCountAt));
  // 4: more fragments than allowed -> drop (the last instruction), else accept.
  const size_t fragments_test = p.size();
  p.push_back(BPF_JUMP(BPF_JMP | BPF_JGT | BPF_K, static_cast<uint32_t>(max_fragments), 0, 0));
  // 5 on: per channel, (load, compare) pairs; a mismatch jumps to the next
  // channel's first load (the last channel's to drop), a full match to accept.
  std::vector<size_t> to_accept;   // each channel's last compare
  std::vector<size_t> mismatches;  // the current channel's compares
  for (const std::vector<Load>& loads : names) {
    const size_t first = p.size();
    for (size_t& m : mismatches) p[m].jf = static_cast<uint8_t>(first - m - 1);
    mismatches.clear();
    for (size_t k = 0; k < loads.size(); ++k) {
      p.push_back(BPF_STMT(BPF_LD | loads[k].size_code | BPF_ABS, loads[k].offset));
      const size_t test = p.size();
      p.push_back(BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, loads[k].value, 0, 0));
      mismatches.push_back(test);
      if (k + 1 == loads.size()) to_accept.push_back(test);
    }
  }
  const size_t accept = p.size();
  p.push_back(BPF_STMT(BPF_RET | BPF_K, kAccept));
  const size_t drop = p.size();
  p.push_back(BPF_STMT(BPF_RET | BPF_K, 0));
  // Short messages on no channel: the "short" jump lands on the first channel test,
  // or on drop when there is none.
  if (names.empty()) p[1].jt = static_cast<uint8_t>(drop - 2);
  p[2].jf = static_cast<uint8_t>(drop - 3);
  p[fragments_test].jt = static_cast<uint8_t>(drop - fragments_test - 1);
  p[fragments_test].jf = static_cast<uint8_t>(accept - fragments_test - 1);
  for (size_t m : mismatches) p[m].jf = static_cast<uint8_t>(drop - m - 1);
  for (size_t t : to_accept) p[t].jt = static_cast<uint8_t>(accept - t - 1);
  return p;
}

}  // namespace

std::vector<int> UdpmReceiveSockets(const std::string& url) {
  std::vector<int> found;
  in_addr group{};
  uint16_t port = 0;
  if (!ParseUdpmUrl(url, &group, &port)) return found;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return found;
  while (const dirent* entry = readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0' || fd == dirfd(dir)) continue;
    int type = 0;
    socklen_t type_len = sizeof(type);
    if (getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_TYPE, &type, &type_len) != 0 ||
        type != SOCK_DGRAM) {
      continue;
    }
    sockaddr_in addr{};
    socklen_t addr_len = sizeof(addr);
    if (getsockname(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&addr), &addr_len) != 0 ||
        addr.sin_family != AF_INET) {
      continue;
    }
    // LCM binds it to the URL's port, on the group's address or (Debian's 1.3.4)
    // any address; its send socket has an ephemeral port.
    const bool on_group =
        addr.sin_addr.s_addr == group.s_addr || addr.sin_addr.s_addr == htonl(INADDR_ANY);
    if (on_group && ntohs(addr.sin_port) == port) found.push_back(static_cast<int>(fd));
  }
  closedir(dir);
  return found;
}

std::string FilterUdpmReceive(const std::string& url, const std::vector<std::string>& channels,
                              int max_fragments, const std::vector<int>& not_these) {
  in_addr group{};
  uint16_t port = 0;
  if (!ParseUdpmUrl(url, &group, &port)) return "not a udpm:// URL: " + url;
  if (max_fragments < 1 || max_fragments > 65535) return "max_fragments out of range";
  const std::vector<sock_filter> program = UdpmFilterProgram(channels, max_fragments);
  // Classic BPF jumps are 8-bit: the channel list must keep every target in reach.
  if (program.size() > 250) return "too many channels for one filter";

  std::vector<int> found;
  for (int fd : UdpmReceiveSockets(url)) {
    if (std::find(not_these.begin(), not_these.end(), fd) == not_these.end()) found.push_back(fd);
  }
  if (found.empty())
    return "no LCM receive socket on " + url + " in this process (nothing subscribed yet?)";
  if (found.size() > 1) return "more than one LCM receive socket on " + url + " in this process";

  sock_fprog prog{};
  prog.len = static_cast<unsigned short>(program.size());
  prog.filter = const_cast<sock_filter*>(program.data());
  if (setsockopt(found[0], SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof(prog)) != 0) {
    return std::string("the kernel refused the socket filter: ") + std::strerror(errno);
  }
  return "";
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
  if (const vsgrasp_lcm::heartbeat_t* msg = Due(now_utime, force)) lcm_->publish(channel_, msg);
}

const vsgrasp_lcm::heartbeat_t* HeartbeatPublisher::Due(int64_t now_utime, bool force) {
  if (!force && now_utime < next_utime_) return nullptr;
  // Stay on the period grid, but never try to catch up a backlog.
  next_utime_ =
      (now_utime - next_utime_ > period_us_) ? now_utime + period_us_ : next_utime_ + period_us_;
  msg_.utime = now_utime;
  msg_.errors = errors_;
  msg_.seq = sent_++;
  return &msg_;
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
