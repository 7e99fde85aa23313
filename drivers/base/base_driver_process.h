#pragma once

// The vsgrasp-base-driver process loop: BaseSerialDriver (base_driver.h) on
// LCM, as a class so tests run it in process on memq:// against a scripted
// robot; base_driver_main.cc only parses flags and opens the serial port.
//
//  - BASE_COMMAND and ESTOP in, taken as they arrive (the wall clock is the
//    protocol's time: a real base has no simulated clock).
//  - Every cycle (--rate, 50 Hz): the driver's cycle (read the line, connect,
//    watchdogs, write), then BASE_STATUS once the base has sent a status
//    packet (the odometry frame is fixed at the first one; before it there is
//    nothing to report).
//  - HEARTBEAT_BASE_DRIVER at 5 Hz: STARTING until the first status packet,
//    RUNNING while the link is up, DEGRADED with the reason while it is not;
//    errors = rejected commands + protocol errors. A lost line (the device
//    unplugged: the transport throws) ends Run with exit code 1 and an ERROR
//    heartbeat naming it; the base's own watchdog then stops it.
//  - At the end (Stop(), SIGINT, SIGTERM): STOP to the base, a STOPPING
//    heartbeat.
//
// ProbeBase runs the connect sequence alone (vsgrasp-base-driver --probe).
//
// Ownership: borrows lcm, the transport and the protocol (all outlive it).

#include <atomic>
#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "common/arcos/base_protocol.h"
#include "drivers/base/base_driver_settings.h"
#include "drivers/base/byte_transport.h"

namespace vsgrasp::drivers {

struct BaseDriverProcessOptions {
  BaseDriverSettings settings;
  double rate_hz = 50.0;  // the cycle: commands to the base and BASE_STATUS
  std::string port_name;  // for messages ("/dev/ttyUSB0")
};

struct BaseDriverRunSummary {
  int exit_code = 0;  // 0; 1 when the line or LCM failed
  std::string error;  // why, when exit_code is 1
  std::int64_t cycles = 0;
  std::int64_t status_published = 0;
  std::int64_t rejected_commands = 0;
  std::int64_t protocol_errors = 0;
};

class BaseDriverProcess {
 public:
  /// Subscribes on `lcm` to BASE_COMMAND and ESTOP. Throws for bad settings.
  BaseDriverProcess(const BaseDriverProcessOptions& options, lcm::LCM* lcm,
                    ByteTransport* transport, arcos::BaseProtocol* protocol);
  ~BaseDriverProcess();
  BaseDriverProcess(const BaseDriverProcess&) = delete;
  BaseDriverProcess& operator=(const BaseDriverProcess&) = delete;

  /// Runs until Stop(), runtime::StopRequested() or a failure.
  BaseDriverRunSummary Run();
  /// Ends Run from any thread within one cycle.
  void Stop();

  static std::vector<std::string> SubscribedChannels();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What --probe found.
struct ProbeResult {
  bool connected = false;
  std::string detail;               // why not, when not connected
  std::string protocol;             // "ARCOS"
  std::string name, type, subtype;  // the robot's identity (ARCOS: SYNC2's reply)
  double seconds = 0;               // to connect or give up
};

/// Runs the connect sequence until it connects or gives up (ARCOS: 10 tries of
/// 0.5 s by default), reading with 10 ms timeouts; `now_us` is the clock. On
/// success the base's controller is closed again (ARCOS CLOSE), motors off.
ProbeResult ProbeBase(ByteTransport* transport, arcos::BaseProtocol* protocol,
                      const std::function<std::int64_t()>& now_us);

/// The probe's JSON line: {"connected", "protocol", "name", "type", "subtype",
/// "seconds"} or {"connected": false, "error"}.
std::string ProbeJson(const ProbeResult& result, const std::string& port);

}  // namespace vsgrasp::drivers
