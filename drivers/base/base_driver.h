#pragma once

// BaseSerialDriver: the real tracked base behind the LCM protocol
// (lcmtypes/base_command_t.lcm, base_status_t.lcm), over a byte stream to the
// base and a BaseProtocol that speaks its language (ARCOS by default,
// common/arcos/arcos_protocol.h; docs/hardware.md §4). Time is passed in, so
// the tests run it on simulated time against a scripted robot, and the
// process (base_driver_process.h) on the wall clock against a serial port.
//
// It behaves as the simulator's base (simulator/base_driver.h and how
// simulator/sim_process.cc maps LCM onto it), so swapping one for the other
// changes nothing for the controller:
//  - Commands are validated whole first: a non-finite v or w, an unknown mode,
//    or (VELOCITY) |v| > max_v_m_s or |w| > max_w_rad_s is refused, counted in
//    rejected_commands() and ignored: the base keeps its last safe state. (The
//    simulator clamps an over-limit speed instead; refusing is what
//    lcmtypes/README.md's "Bad input" asks of a driver, and the controller's own
//    limits, controller/safety.h, are well inside these.)
//  - Motors off at start-up until MODE_ENABLE, which sends ENABLE 1 (again on a
//    later MODE_ENABLE while the base reports them off, so a lost packet is
//    repaired by the controller's repeated ENABLE), clears a latched e-stop and
//    stops. VELOCITY while the motors are off, e-stopped or without contact to
//    the base is not obeyed and not counted (the driver's state, not bad input),
//    as in the simulator.
//  - VELOCITY is sent every cycle as the protocol's velocity packet (VEL2), so
//    the base's own watchdog never fires while the driver is alive.
//  - STOP, and 250 ms without BASE_COMMAND (FLAG_WATCHDOG_STOPPED): the
//    protocol's STOP every cycle until a status packet shows the base at rest,
//    then the keep-alive (PULSE) while idle. Motors off: the keep-alive (and
//    ENABLE 0 while the base reports its motors on, e.g. left on by an earlier
//    client).
//  - ESTOP engaged: E_STOP at once, then every cycle while latched; motion is
//    refused until MODE_ENABLE (FLAG_ESTOPPED), as base_status_t documents and
//    the simulator does. ESTOP released alone changes nothing.
//  - No status packet for status_timeout_s (or not connected): FLAG_COMM_FAULT,
//    STOP every cycle, motion refused until status packets return; after
//    reconnect_after_s the connect sequence runs again (motors then off until
//    MODE_ENABLE; odometry continues from its last pose). Garbage, bad
//    checksums, bad counts and undecodable status packets on the line are
//    counted (protocol_errors()) and skipped; each sets FLAG_COMM_FAULT for
//    status_timeout_s but does not stop the base by itself (the packets around
//    it still arrive; a line bad enough to lose two SIPs in a row is a lost
//    link, above).
//
// Status (FillStatus, published at 50 Hz by the process) as the simulator's:
// seq +1 per message, odometry in the frame of the first status packet,
// measured v and w from the wheel speeds, flags, battery, and the tracing
// fields. One difference, deliberate (docs/hardware.md §4, "Mind the rates"):
// `utime` is when the status packet the numbers come from arrived, not the
// publishing time, because the base reports only every ~100 ms; new stamps on
// old data would hide its age from the controller's staleness check.
// `last_command_applied_utime` is when the bytes carrying the command were
// written to the line.
//
// Ownership: borrows the transport and the protocol (both outlive it); owns
// its state. Cycle() and the handlers never allocate after the first cycle
// and never throw, except what the transport throws (a lost line).

#include <cstdint>
#include <string>

#include "common/arcos/base_protocol.h"
#include "drivers/base/base_driver_settings.h"
#include "drivers/base/byte_transport.h"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/base_status_t.hpp"

namespace vsgrasp::drivers {

enum class CommandVerdict {
  kAccepted,
  kRejectedNonFinite,
  kRejectedBeyondLimits,
  kRejectedUnknownMode,
  kIgnoredInState,  // well-formed, but the motors are off, e-stopped or no contact
};
const char* ToString(CommandVerdict verdict);

class BaseSerialDriver {
 public:
  /// Throws std::invalid_argument / settings::SettingsError for bad settings.
  BaseSerialDriver(const BaseDriverSettings& settings, ByteTransport* transport,
                   arcos::BaseProtocol* protocol);

  /// One BASE_COMMAND taken in at `now_us`.
  CommandVerdict OnCommand(const vsgrasp_lcm::base_command_t& command, std::int64_t now_us);
  /// One ESTOP message: engaged latches the stop and sends E_STOP now.
  void OnEstop(bool engaged, std::int64_t now_us);
  /// One control cycle: reads what the base sent (without waiting), runs the
  /// connect sequence or the watchdogs, and writes this cycle's packets.
  void Cycle(std::int64_t now_us);

  /// True once a status packet has arrived (from then on there is a status).
  bool has_status() const { return sip_count_ > 0; }
  /// The status as of now; seq is +1 per call.
  void FillStatus(vsgrasp_lcm::base_status_t* status);

  bool connected() const { return connected_; }
  /// No contact, status overdue, or a line error within status_timeout_s
  /// (FLAG_COMM_FAULT).
  bool comm_fault() const { return comm_fault_; }
  /// No contact or status overdue: the base is stopped, motion refused.
  bool link_lost() const { return link_lost_; }
  bool motors_enabled_commanded() const { return enabled_; }
  bool estopped() const { return estopped_; }
  bool watchdog_stopped() const { return watchdog_stopped_; }
  std::int64_t rejected_commands() const { return rejected_commands_; }
  /// Framing errors (garbage bytes are counted once per run of them: a bad
  /// checksum, a bad count, a stretch of skipped bytes) plus status packets
  /// that did not decode.
  std::int64_t protocol_errors() const;
  std::int64_t connect_failures() const { return connect_failures_; }
  std::int64_t reconnects() const { return reconnects_; }
  /// What the connect sequence waits for or why it failed; "" once connected.
  const std::string& connect_detail() const { return connect_detail_; }
  const arcos::BaseState& base_state() const { return state_; }

 private:
  enum class Mode { kStop, kVelocity };
  struct Trace {
    std::int64_t command_utime = -1, applied_utime = -1, source_image_utime = -1;
  };

  void Send(const arcos::WireBytes& bytes);
  void ReadLine(std::int64_t now_us);
  void OnPacket(const arcos::PacketView& packet, std::int64_t now_us);
  void OnConnected(std::int64_t now_us);
  void LoseConnection();
  void Accept(const vsgrasp_lcm::base_command_t& command);
  void WriteOutputs(std::int64_t now_us);

  BaseDriverSettings settings_;
  ByteTransport* transport_;
  arcos::BaseProtocol* protocol_;

  bool connected_ = false;
  std::string connect_detail_ = "not started";
  std::int64_t connect_failures_ = 0, reconnects_ = 0;

  // The command side, as the simulator's BaseDriver.
  bool enabled_ = false;
  bool estopped_ = false;
  bool watchdog_stopped_ = true;
  bool enable_pending_ = false;  // ENABLE 1 goes out this cycle
  bool stop_confirmed_ = false;  // a status packet showed rest after the stop began
  std::int64_t stop_started_us_ = -1;
  Mode mode_ = Mode::kStop;
  double v_m_s_ = 0, w_rad_s_ = 0;
  // What the last velocity packet could not carry (Cycle, error diffusion).
  double residual_v_m_s_ = 0, residual_w_rad_s_ = 0;
  std::int64_t last_command_us_ = -1;
  bool trace_pending_ = false;
  Trace pending_, trace_;
  std::int64_t rejected_commands_ = 0;

  // The status side.
  arcos::BaseState state_;
  std::int64_t sip_count_ = 0;
  std::int64_t last_sip_us_ = -1;     // the link's last sign of life (a SIP, or connecting)
  std::int64_t status_utime_ = -1;    // when the status packet the state is from arrived
  std::int64_t error_until_us_ = -1;  // a line error shows as a fault until then
  bool link_lost_ = true;             // no contact or status overdue: motion stopped
  bool comm_fault_ = true;            // link_lost_ or a recent line error: FLAG_COMM_FAULT
  std::int64_t malformed_status_ = 0;
  std::int64_t garbage_reads_ = 0;  // reads with skipped bytes and no other framing error
  double x0_m_ = 0, y0_m_ = 0, yaw0_rad_ = 0;  // odometry before the last reconnect
  std::int64_t seq_ = 0;
};

}  // namespace vsgrasp::drivers
