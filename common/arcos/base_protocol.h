#pragma once

// What a base driver needs from its base's serial protocol, as an interface, so
// that a new base is one file: a class that implements BaseProtocol. The
// driver (drivers/, to come) owns the port, the clock and LCM; the protocol is
// a pure codec and state machine: bytes and time in, bytes to send and the
// base's state out. The simulator's hardware-in-the-loop mode and the tests
// drive it the same way.
//
// The driver's loop, in outline:
//
//   n = read(port, buf);  while (n > 0) { k = p.Write(buf, n); ...; while (p.NextPacket(&pkt))
//     if (!connected) send(p.Connect(&pkt, now).send); else p.OnPacket(pkt, now, &state); }
//   if (!connected) send(p.Connect(nullptr, now).send);   // the connect timers
//   else send(p.EncodeVelocity(v, w).bytes) ...;          // or keep-alive when idle
//
// Units: SI (m, rad, s, V); v forward, w counter-clockwise seen from above.
// Ownership: a protocol object owns its state; PacketView borrows the
// protocol's buffer until the next NextPacket() call.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "common/arcos/packet.h"

namespace vsgrasp::arcos {

/// Bytes to write to the port; owns them (at most kMaxWireBytes), empty for none.
inline constexpr std::size_t kMaxWireBytes = 256;
struct WireBytes {
  std::array<std::uint8_t, kMaxWireBytes> bytes{};
  std::size_t size = 0;

  bool empty() const { return size == 0; }
  const std::uint8_t* data() const { return bytes.data(); }
  /// Appends; false (and nothing appended) when it does not fit.
  bool Append(const std::uint8_t* data, std::size_t n) {
    if (n > bytes.size() - size) return false;
    std::memcpy(bytes.data() + size, data, n);
    size += n;
    return true;
  }
};

/// A framed packet as bytes to write.
inline WireBytes ToWire(const Frame& frame) {
  WireBytes w;
  w.Append(frame.data(), frame.size);
  return w;
}

/// One whole packet as the protocol's framing found it (its payload; for ARCOS
/// the data bytes). Borrowed: valid until the protocol's next NextPacket().
struct PacketView {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

/// What framing threw away, by kind (a protocol without a kind reports 0).
struct FramingErrors {
  std::uint64_t skipped_bytes = 0;
  std::uint64_t bad_checksum = 0;
  std::uint64_t bad_length = 0;
};

/// The base as its status packets report it, in SI. The pose is odometry in
/// the frame fixed at the first status packet (lcmtypes base_status_t).
struct BaseState {
  double x_m = 0, y_m = 0, yaw_rad = 0;  // yaw wrapped to (-pi, pi]
  double v_m_s = 0;                      // measured forward speed
  double w_rad_s = 0;                    // measured yaw rate
  bool motors_enabled = false;
  bool left_stalled = false, right_stalled = false;
  bool bumper_front = false, bumper_rear = false;    // any bumper of that side
  std::uint8_t front_bumpers = 0, rear_bumpers = 0;  // one bit per bumper
  double battery_v = 0;
  std::int64_t status_count = 0;  // status packets taken in
};

enum class ConnectState { kConnecting, kConnected, kFailed };

/// One step of the connect sequence: what to send now (maybe nothing) and
/// where the sequence stands; `detail` says what it waits for or why it failed.
struct ConnectStep {
  ConnectState state = ConnectState::kConnecting;
  WireBytes send;
  std::string detail;
};

/// EncodeVelocity's result: the bytes, and whether (and how) the request was
/// changed to fit the base. The sent speeds are what the base will be told,
/// after limits and the wire's resolution.
struct VelocityBytes {
  WireBytes bytes;
  bool limited = false;        // any of the below
  bool not_finite = false;     // v or w was NaN or infinite: zero was sent
  bool speed_limited = false;  // |v| above the base's maximum
  bool turn_limited = false;   // |w| above the base's maximum
  bool wheel_limited = false;  // a wheel above what the wire carries: both scaled down
  double v_sent_m_s = 0, w_sent_rad_s = 0;
};

/// OnPacket's verdict on one packet.
enum class PacketKind {
  kStatus,     // a status packet: the state was updated
  kOther,      // a well-formed packet that is not status (ignored)
  kMalformed,  // a packet the protocol cannot read (counted by the driver)
};
struct PacketResult {
  PacketKind kind = PacketKind::kOther;
  const char* error = "";  // kMalformed: why
};

class BaseProtocol {
 public:
  virtual ~BaseProtocol() = default;

  /// A short name for logs and heartbeats ("ARCOS").
  virtual const char* name() const = 0;

  // ---- Framing: bytes from the port in, whole packets out, bounded memory.
  /// Takes up to n bytes; returns how many (at least one after NextPacket()
  /// returned false).
  virtual std::size_t Write(const std::uint8_t* bytes, std::size_t n) = 0;
  virtual bool NextPacket(PacketView* packet) = 0;
  virtual FramingErrors framing_errors() const = 0;

  // ---- Connection: a state machine fed with packets and time.
  /// Call with each packet received while not connected, and with nullptr
  /// every few tens of ms (its timers: retries, the give-up). Send what it
  /// returns. Once kConnected or kFailed it stays so until Disconnect().
  virtual ConnectStep Connect(const PacketView* received, std::int64_t now_us) = 0;
  /// Starts over (after the port was reopened): the next Connect() begins
  /// the sequence again and the odometry origin is taken afresh.
  virtual void Disconnect() = 0;
  /// What the base said it is during the handshake ("" if it said nothing).
  virtual std::string identity() const = 0;

  // ---- Commands (connected).
  virtual VelocityBytes EncodeVelocity(double v_m_s, double w_rad_s) const = 0;
  /// Decelerate to rest.
  virtual WireBytes EncodeStop() const = 0;
  /// Stop now, overriding the deceleration.
  virtual WireBytes EncodeEStop() const = 0;
  /// What keeps the base's own watchdog quiet while nothing else is sent.
  virtual WireBytes EncodeKeepAlive() const = 0;
  virtual WireBytes EncodeEnableMotors(bool on) const = 0;

  // ---- Status.
  /// Reads one packet received after connecting; a status packet updates
  /// `*state`.
  virtual PacketResult OnPacket(const PacketView& packet, std::int64_t now_us,
                                BaseState* state) = 0;
};

}  // namespace vsgrasp::arcos
