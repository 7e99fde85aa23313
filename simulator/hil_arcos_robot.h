#pragma once

// The base's serial side in hardware-in-the-loop mode (simulator/README.md,
// "Hardware in the loop"): the simulated base as an ARCOS robot (docs/hardware.md
// §4; the project assumes ARCOS for the Grandar AS-RF), acting on the simulator's
// own base model (BaseDriver), so a real base driver (vsgrasp-base-driver --port
// PATH) talks to the simulated base as to the real one.
//
// Pure: bytes from the client and the time in, bytes to the client out; the
// caller owns the pseudo-terminal. Time is simulated seconds.
//
// The robot, as ARCOS does it (common/arcos/commands.h for the numbers):
//   handshake    SYNC0, SYNC1, SYNC2 in order, each echoed; SYNC2's reply carries
//                name, type and subtype (HilArcosOptions::identity). Until OPEN a
//                SYNC0 always starts the handshake again (a client whose SYNC2
//                reply was lost retries from SYNC0); another number out of order
//                is ignored (counted).
//   OPEN         starts the controller: a SIP every sip_period_s of simulated time
//                from then on, the motors off until ENABLE 1.
//   CLOSE        stops the base, motors off, no more SIPs; the next client starts
//                with SYNC0. (Once open, 0/1/2 are PULSE/OPEN/CLOSE.)
//   PULSE        nothing but the watchdog's refresh (any packet refreshes it).
//   ENABLE 1/0   motors on (also clears an E_STOP) / off.
//   VEL, RVEL    the forward (mm/s) / turn (deg/s) setpoint, the other kept;
//   ROTATE       as RVEL.
//   VEL2         both tracks (right, left) in units of the VEL2 divisor:
//                v = (r + l) / 2, w = (r - l) / track width.
//   STOP         setpoints to 0 (decelerate at the limits).
//   E_STOP       BaseDriver::EStop: stop, latched until ENABLE 1.
//   Motion and ENABLE before OPEN are ignored (counted).
// The setpoint holds until the next command, or until the robot's own watchdog:
// no packet at all for watchdog_s stops the base (motors stay on). ARCOS's
// default is 2 s (p2os and ARIA leave the robot's WatchdogTime at it); the
// project's 250 ms stop after the last velocity command is the base driver's job
// (lcmtypes/README.md), not the robot's, so the simulator's BaseDriver watchdog
// is kept fed while the robot holds a setpoint.
//
// SIPs (common/arcos/sip.h): x and y as wrapping 15-bit counts of the base
// model's odometry (BaseDriver: the tracks' encoders, which drift from the true
// pose by the slip), heading in angle units, each track's speed
// (v -+ w * track / 2) in velocity units, battery (battery_v; not modelled),
// motors-enabled flag, the bumpers (one bit each side), no stall (not modelled),
// no sonars; type 0x33 when the tracks move, else 0x32. The conversion factors
// are ArcosGeometry's, the same defaults the driver's ArcosProtocol uses, so the
// two agree unless a settings file changes one side.
//
// Input: PacketStreamParser (garbage skipped, bad checksums dropped, both
// counted in parser_errors()); packets DecodeCommand refuses are counted and
// ignored. Faults (hil_faults.h): robot packets with a broken checksum, garbage
// bursts between packets.
//
// Ownership: borrows the base model and the faults (both outlive it); owns the
// parser and the connection state. Allocates only the output string.

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/arcos/arcos_protocol.h"
#include "common/arcos/packet.h"
#include "common/arcos/sip.h"
#include "common/arcos/stream_parser.h"
#include "common/arcos/sync2_reply.h"
#include "simulator/base_driver.h"
#include "simulator/hil_faults.h"

namespace vsgrasp::sim {

struct HilArcosOptions {
  arcos::ArcosGeometry geometry = arcos::AsRfGeometry();  // the robot's factors, the driver's
  arcos::RobotIdentity identity{"vsgrasp-sim", "Grandar", "AS-RF"};
  double sip_period_s = 0.1;  // ARCOS's standard cycle
  double watchdog_s = 2.0;    // ARCOS's default WatchdogTime
  double battery_v = 25.2;    // [assumed] a full 24 V pack, as BASE_STATUS reports it
};

struct HilArcosStats {
  int64_t packets = 0;          // whole packets with a good checksum
  int64_t bad_commands = 0;     // packets DecodeCommand refused
  int64_t out_of_sequence = 0;  // handshake numbers out of order
  int64_t ignored_closed = 0;   // motion / ENABLE before OPEN
  int64_t sips = 0;
  int64_t corrupted_sent = 0;      // robot packets sent with a wrong checksum (faults)
  int64_t garbage_bytes_sent = 0;  // (faults)
  int64_t watchdog_stops = 0;
};

class HilArcosRobot {
 public:
  enum class Stage { kSync0, kSync1, kSync2, kSynced, kOpen };

  /// `faults` may be null. Validates the options (std::invalid_argument).
  HilArcosRobot(BaseDriver* base, const HilArcosOptions& options, HilWireFaults* faults);

  /// Takes the client's bytes received this tick at `now_s`; replies appended to *out.
  void Receive(const uint8_t* bytes, size_t n, double now_s, std::string* out);

  /// Once per tick, after Receive: the held setpoint, the watchdog, the SIP when
  /// due and the garbage faults, appended to *out.
  void Tick(double now_s, std::string* out);

  Stage stage() const { return stage_; }
  const HilArcosStats& stats() const { return stats_; }
  const arcos::StreamErrors& parser_errors() const { return parser_.errors(); }

  /// The SIP the robot would send now (for tests and Tick).
  arcos::Sip CurrentSip() const;

 private:
  void OnPacket(const arcos::Packet& packet, double now_s, std::string* out);
  void Send(const arcos::Packet& packet, std::string* out);
  void Hold(double v_m_s, double w_rad_s, double now_s);
  void StopHolding();

  BaseDriver* base_;
  HilArcosOptions options_;
  HilWireFaults* faults_;
  arcos::PacketStreamParser parser_;
  Stage stage_ = Stage::kSync0;
  bool holding_ = false;
  double held_v_m_s_ = 0, held_w_rad_s_ = 0;
  double last_packet_s_ = 0;
  double next_sip_s_ = 0;
  HilArcosStats stats_;
};

const char* ToString(HilArcosRobot::Stage stage);

}  // namespace vsgrasp::sim
