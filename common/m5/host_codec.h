#pragma once

// The host's side of the M5 protocol (a driver): encode what it sends to modules,
// parse what modules answer. Pure: no I/O, no heap, no exceptions; every function
// is safe to call in a 100 Hz loop. The module's side is module_codec.h.
//
// Ownership: none; frames are values, passed in and returned.
//
// Encoders. Contract (VSGRASP_DEMAND, a developer's promise): module_id is valid
// (IsValidModuleId; a driver checks its configured ids once, at start-up) and float
// values are finite (a driver rejects a non-finite command message before it gets
// here, docs/hardware.md §6). A parameter write must use the parameter's own type
// (LookUpParameter). Frames are exactly as long as their content (protocol.h, k*Dlc).
//
// Parser. ParseReply decodes any frame a module sends on 0x0A0 + id and says in its
// DecodeError why anything else is not a reply. It does not know which request is
// outstanding; IsReplyTo checks a parsed reply against the request sent.
//
// Replies, as docs/hardware.md §1 gives them:
//   RESET / HOME / HALT      byte 0 echoed                    (kCommandAck)
//   SET_EXTENDED             bytes 0-1 echoed, 0x64 in byte 2  (kSetExtendedAck)
//   GET_EXTENDED             bytes 0-1 echoed, the value       (kGetExtended)
//   SET_MOTION, plain mode   bytes 0-1 echoed                  (kMotionEcho)
//   SET_MOTION, *_ACK mode   bytes 0-1, position, short state, digital I/O (kMotionState)
// That a plain command's acknowledgement is its byte 0 alone is [assumed]; longer
// replies are accepted, and the parser reads only what it needs.

#include <cstdint>

#include "common/can/can_frame.h"
#include "common/m5/decode_error.h"
#include "common/m5/protocol.h"

namespace vsgrasp {
namespace m5 {

// ---- Requests (host -> module) ----

CanFrame EncodeReset(int module_id);  // 0E0+id  00
CanFrame EncodeHome(int module_id);   // 0E0+id  01
CanFrame EncodeHalt(int module_id);   // 0E0+id  02
CanFrame EncodeBroadcastReset();      // 100  00
CanFrame EncodeBroadcastHome();       // 100  01
CanFrame EncodeBroadcastHalt();       // 100  02
CanFrame EncodeWatchdogRefresh();     // 100  07
CanFrame EncodeSavePos();             // 100  0E
CanFrame EncodeStartMove();           // 100  0F

// 0E0+id  08 PP VV VV VV VV
CanFrame EncodeSetExtendedFloat(int module_id, Parameter parameter, float value);
CanFrame EncodeSetExtendedInt32(int module_id, Parameter parameter, int32_t value);
CanFrame EncodeSetExtendedUint32(int module_id, Parameter parameter, uint32_t value);
// 0C0+id  0A PP
CanFrame EncodeGetExtended(int module_id, Parameter parameter);

/// Which motion mode to send: the plain one (the module echoes bytes 0-1) or its
/// acknowledged form (FRAMP_ACK, ...: the reply carries position, state and I/O).
enum class MotionReply { kEcho, kWithState };

// 0E0+id  0B MM VV VV VV VV           (MM = 04/06/07/08, or 0E/10/11/12 kWithState)
CanFrame EncodeFramp(int module_id, float target_rad, MotionReply reply = MotionReply::kEcho);
// 0E0+id  0B MM VV VV VV VV TT TT     (TT: the time to reach the target, ms)
CanFrame EncodeFstep(int module_id, float target_rad, uint16_t time_ms,
                     MotionReply reply = MotionReply::kEcho);
CanFrame EncodeFvel(int module_id, float velocity_rad_s, MotionReply reply = MotionReply::kEcho);
CanFrame EncodeFcur(int module_id, float current_a, MotionReply reply = MotionReply::kEcho);

// ---- Replies (module -> host) ----

enum class ReplyKind : uint8_t {
  kCommandAck,      // RESET, HOME, HALT
  kSetExtendedAck,  // parameter written
  kGetExtended,     // parameter value
  kMotionEcho,      // motion started (plain mode)
  kMotionState,     // motion started (acknowledged mode): position, short state, I/O
};

struct Reply {
  ReplyKind kind = ReplyKind::kCommandAck;
  int module_id = 0;  // 1..31
  Command command = Command::kReset;
  // kSetExtendedAck, kGetExtended:
  Parameter parameter = Parameter::kActState;
  // kGetExtended: which of the value fields below holds the value.
  ValueType value_type = ValueType::kFloat;
  float value_float = 0;      // kFloat
  int32_t value_int32 = 0;    // kInt32
  uint32_t value_uint32 = 0;  // kUint32 and kUint16
  // kMotionEcho, kMotionState:
  MotionMode mode = MotionMode::kFramp;
  // kMotionState, and kGetExtended of ACT_FPOSSTATEDIO (value_type kPosStateDio):
  float position_rad = 0;
  uint8_t short_state = 0;  // state_word.h short_state::*
  uint8_t dio = 0;          // digital inputs and outputs
};

struct ReplyResult {
  DecodeError error = DecodeError::kNone;
  uint8_t dlc_needed = 0;  // kWrongDlc: the length the reply needs
  Reply reply;             // valid when ok()
  bool ok() const { return error == DecodeError::kNone; }
};

/// Decodes a frame a module sent. Never throws, never reads past frame.dlc.
ReplyResult ParseReply(const CanFrame& frame);

/// Whether `reply` answers `request` (a frame from the encoders above): same
/// module, same command and the same parameter or motion mode.
bool IsReplyTo(const Reply& reply, const CanFrame& request);

}  // namespace m5
}  // namespace vsgrasp
