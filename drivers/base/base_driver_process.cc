#include "drivers/base/base_driver_process.h"

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/arcos/arcos_protocol.h"
#include "common/arcos/commands.h"
#include "common/runtime/runtime.h"
#include "drivers/base/base_driver.h"
#include "lcmtypes/channels.h"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"
#include "vsgrasp_lcm/estop_t.hpp"
#include "vsgrasp_lcm/heartbeat_t.hpp"

namespace vsgrasp::drivers {

using vsgrasp_lcm::heartbeat_t;

struct BaseDriverProcess::Impl {
  Impl(const BaseDriverProcessOptions& o, lcm::LCM* l, ByteTransport* t, arcos::BaseProtocol* p)
      : options(o), lcm(l), driver(o.settings, t, p), heartbeat(l, "BASE_DRIVER") {
    if (!(o.rate_hz >= 1 && o.rate_hz <= 1000)) {
      throw std::invalid_argument("rate must be in [1, 1000] Hz");
    }
    subscriptions.push_back(lcm->subscribe(channels::kBaseCommand, &Impl::OnCommand, this));
    subscriptions.push_back(lcm->subscribe(channels::kEstop, &Impl::OnEstop, this));
  }
  ~Impl() {
    for (lcm::Subscription* s : subscriptions) lcm->unsubscribe(s);
  }

  void OnCommand(const lcm::ReceiveBuffer*, const std::string&,
                 const vsgrasp_lcm::base_command_t* msg) {
    const CommandVerdict v = driver.OnCommand(*msg, runtime::WallUtime());
    if (v != CommandVerdict::kAccepted && v != CommandVerdict::kIgnoredInState) {
      // Rate-limited: a controller gone wrong sends 100 a second.
      if (driver.rejected_commands() <= 10 || driver.rejected_commands() % 100 == 0) {
        std::fprintf(stderr, "vsgrasp-base-driver: ignored %s (v %g m/s, w %g rad/s, mode %d)\n",
                     ToString(v), msg->v_m_s, msg->w_rad_s, msg->mode);
      }
    }
  }
  void OnEstop(const lcm::ReceiveBuffer*, const std::string&, const vsgrasp_lcm::estop_t* msg) {
    driver.OnEstop(msg->engaged, runtime::WallUtime());
  }

  void Heartbeat(std::int64_t now) {
    const std::int64_t errors = driver.rejected_commands() + driver.protocol_errors();
    while (heartbeat.errors() < errors) heartbeat.CountError();
    if (!driver.has_status()) {
      heartbeat.SetState(
          heartbeat_t::STATE_STARTING,
          "connecting to the base on " + options.port_name + ": " + driver.connect_detail());
    } else if (driver.link_lost()) {
      heartbeat.SetState(heartbeat_t::STATE_DEGRADED,
                         driver.connected() ? "no status packet from the base: stopped"
                                            : "reconnecting: " + driver.connect_detail());
    } else {
      heartbeat.SetState(heartbeat_t::STATE_RUNNING);
    }
    heartbeat.Tick(now);
  }

  BaseDriverProcessOptions options;
  lcm::LCM* lcm;
  BaseSerialDriver driver;
  runtime::HeartbeatPublisher heartbeat;
  std::vector<lcm::Subscription*> subscriptions;
  std::atomic<bool> stop{false};
};

BaseDriverProcess::BaseDriverProcess(const BaseDriverProcessOptions& options, lcm::LCM* lcm,
                                     ByteTransport* transport, arcos::BaseProtocol* protocol)
    : impl_(std::make_unique<Impl>(options, lcm, transport, protocol)) {}

BaseDriverProcess::~BaseDriverProcess() = default;

void BaseDriverProcess::Stop() { impl_->stop = true; }

std::vector<std::string> BaseDriverProcess::SubscribedChannels() {
  return {channels::kBaseCommand, channels::kEstop};
}

BaseDriverRunSummary BaseDriverProcess::Run() {
  Impl& m = *impl_;
  BaseDriverRunSummary summary;
  const std::int64_t period_us = static_cast<std::int64_t>(1e6 / m.options.rate_hz);
  std::int64_t next = runtime::WallUtime();
  std::int64_t overruns = 0, stats_start = next, stats_cycles = 0;
  try {
    while (!m.stop && !runtime::StopRequested()) {
      const std::int64_t wait_us = next - runtime::WallUtime();
      if (wait_us > 0) {
        if (runtime::HandleFor(*m.lcm, static_cast<int>((wait_us + 999) / 1000)) < 0) {
          throw std::runtime_error("LCM failed");
        }
        if (runtime::WallUtime() < next) continue;
      } else if (runtime::DrainLcm(*m.lcm) < 0) {
        throw std::runtime_error("LCM failed");
      }
      const std::int64_t now = runtime::WallUtime();
      m.driver.Cycle(now);
      ++summary.cycles;
      ++stats_cycles;
      if (m.driver.has_status()) {
        vsgrasp_lcm::base_status_t status{};
        m.driver.FillStatus(&status);
        m.lcm->publish(channels::kBaseStatus, &status);
        ++summary.status_published;
      }
      next += period_us;
      if (now > next) {  // a missed deadline: start the schedule afresh
        ++overruns;
        next = now + period_us;
      }
      if (now - stats_start >= 1000000) {
        m.heartbeat.SetLoopStats(stats_cycles * 1e6 / static_cast<double>(now - stats_start),
                                 overruns);
        stats_start = now;
        stats_cycles = 0;
      }
      m.Heartbeat(now);
    }
  } catch (const std::exception& e) {
    summary.exit_code = 1;
    summary.error = e.what();
    std::fprintf(stderr, "vsgrasp-base-driver: error: %s\n", e.what());
  }
  // Leave the base stopped (a lost line cannot be told; its own watchdog acts).
  if (summary.exit_code == 0) {
    try {
      m.driver.OnEstop(false, runtime::WallUtime());
      vsgrasp_lcm::base_command_t stop{};
      stop.mode = vsgrasp_lcm::base_command_t::MODE_STOP;
      m.driver.OnCommand(stop, runtime::WallUtime());
      m.driver.Cycle(runtime::WallUtime());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vsgrasp-base-driver: final stop failed: %s\n", e.what());
    }
  }
  summary.rejected_commands = m.driver.rejected_commands();
  summary.protocol_errors = m.driver.protocol_errors();
  m.Heartbeat(runtime::WallUtime());
  m.heartbeat.SetState(
      summary.exit_code == 0 ? heartbeat_t::STATE_STOPPING : heartbeat_t::STATE_ERROR,
      summary.error);
  m.heartbeat.Tick(runtime::WallUtime(), true);
  return summary;
}

ProbeResult ProbeBase(ByteTransport* transport, arcos::BaseProtocol* protocol,
                      const std::function<std::int64_t()>& now_us) {
  ProbeResult result;
  result.protocol = protocol->name();
  protocol->Disconnect();
  const std::int64_t start = now_us();
  std::uint8_t buffer[256];
  arcos::ConnectStep step = protocol->Connect(nullptr, start);
  while (true) {
    if (!step.send.empty()) transport->Write(step.send.data(), step.send.size);
    if (step.state != arcos::ConnectState::kConnecting) break;
    const std::size_t n = transport->Read(buffer, sizeof buffer, std::chrono::milliseconds(10));
    std::size_t at = 0;
    arcos::PacketView packet;
    bool done = false;
    while (!done) {
      while (!done && protocol->NextPacket(&packet)) {
        step = protocol->Connect(&packet, now_us());
        if (!step.send.empty()) transport->Write(step.send.data(), step.send.size);
        done = step.state != arcos::ConnectState::kConnecting;
      }
      if (done || at == n) break;
      at += protocol->Write(buffer + at, n - at);
    }
    if (done) break;
    step = protocol->Connect(nullptr, now_us());  // the timers
  }
  result.seconds = (now_us() - start) * 1e-6;
  result.connected = step.state == arcos::ConnectState::kConnected;
  result.detail = step.detail;
  if (const auto* arcos_protocol = dynamic_cast<const arcos::ArcosProtocol*>(protocol)) {
    const arcos::RobotIdentity& id = arcos_protocol->connector().identity();
    result.name = id.name;
    result.type = id.type;
    result.subtype = id.subtype;
    if (result.connected) {  // leave the controller closed, as before the probe
      const arcos::Frame close = arcos::EncodeClose();
      transport->Write(close.data(), close.size);
    }
  } else {
    result.name = protocol->identity();
  }
  return result;
}

std::string ProbeJson(const ProbeResult& r, const std::string& port) {
  nlohmann::ordered_json j;
  j["connected"] = r.connected;
  j["port"] = port;
  j["protocol"] = r.protocol;
  if (r.connected) {
    j["name"] = r.name;
    j["type"] = r.type;
    j["subtype"] = r.subtype;
  } else {
    j["error"] = "no answer from a base: " + r.detail;
  }
  j["seconds"] = r.seconds;
  return j.dump();
}

}  // namespace vsgrasp::drivers
