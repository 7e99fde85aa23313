#pragma once

// The ARCOS connect sequence as a pure state machine, fed with the packets the
// robot sends and the time, returning the bytes to send:
//
//   send SYNC0, await its echo (data 00)
//   send SYNC1, await its echo (data 01)
//   send SYNC2, await its reply (02 name NUL type NUL subtype NUL; a bare 02 is
//               taken too, with an empty identity)
//   send OPEN,  await the first SIP: connected (the motors stay off until the
//               driver sends ENABLE 1, as ARCOS starts them)
//
// No reply within `retry_s`: the sequence starts again from SYNC0 (ARCOS
// expects the three in order), at most `max_attempts` times, then fails. A SIP
// while syncing means the robot's controller is still open from an earlier
// client: send CLOSE, and start over after `retry_s`. Echoes of a repeated
// SYNC are ignored.
//
// Owns its state; no I/O, no allocation after construction.

#include <cstdint>
#include <string>

#include "common/arcos/base_protocol.h"
#include "common/arcos/packet.h"
#include "common/arcos/sync2_reply.h"

namespace vsgrasp::arcos {

struct ArcosConnectSettings {
  double retry_s = 0.5;   // wait for a reply before starting over [assumed]
  int max_attempts = 10;  // starts of the sequence before giving up
};

class ArcosConnector {
 public:
  enum class Stage { kIdle, kSync0, kSync1, kSync2, kOpen, kConnected, kFailed };

  explicit ArcosConnector(ArcosConnectSettings settings = {});

  /// One step: `received` is a packet from the robot or nullptr (time only).
  ConnectStep Step(const Packet* received, std::int64_t now_us);

  /// Back to the beginning (the next Step sends SYNC0).
  void Reset();

  Stage stage() const { return stage_; }
  int attempts() const { return attempts_; }
  const RobotIdentity& identity() const { return identity_; }

 private:
  ConnectStep Send(Stage stage, std::int64_t now_us);
  ConnectStep Restart(std::int64_t now_us, const char* why);
  ConnectStep Waiting() const;

  ArcosConnectSettings settings_;
  Stage stage_ = Stage::kIdle;
  int attempts_ = 0;
  std::int64_t deadline_us_ = 0;
  bool restart_pending_ = false;  // CLOSE sent: SYNC0 goes out at deadline_us_
  RobotIdentity identity_;
  std::string failure_;
};

const char* ToString(ArcosConnector::Stage stage);

}  // namespace vsgrasp::arcos
