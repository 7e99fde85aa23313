#pragma once

// The module's side of the M5 protocol, for the simulator when it plays the arm's
// modules behind a CAN adapter (hardware in the loop) and for tests: decode what a
// host sends, encode what a module answers. Pure: no I/O, no heap, no exceptions.
// The host's side is host_codec.h; the two are each other's inverse, and the tests
// check it.
//
// DecodeRequest accepts exactly what a host may send (protocol.h): commands and
// writes on 0x0E0 + id, reads on 0x0C0 + id, RESET / HOME / HALT / WATCHDOG /
// SAVE_POS / START_MOVE on the broadcast id 0x100; anything else is a DecodeError,
// never undefined behaviour. It does not decide what the module does with a valid
// request (a module in error refusing motion is the module model's business).
//
// Ownership: none; frames are values, passed in and returned.
//
// Encoders: same contract as host_codec.h's (valid module id, finite floats,
// the parameter's own type), else VSGRASP_DEMAND fails.

#include <cstdint>

#include "common/can/can_frame.h"
#include "common/m5/decode_error.h"
#include "common/m5/protocol.h"

namespace vsgrasp {
namespace m5 {

struct Request {
  Command command = Command::kReset;
  bool broadcast = false;  // sent to 0x100: every module acts, none answers
  int module_id = 0;       // 1..31; 0 when broadcast
  // SET_EXTENDED, GET_EXTENDED:
  Parameter parameter = Parameter::kActState;
  // SET_EXTENDED: the value, in the field its parameter's type names.
  ValueType value_type = ValueType::kFloat;
  float value_float = 0;
  int32_t value_int32 = 0;
  uint32_t value_uint32 = 0;
  // SET_MOTION:
  MotionMode mode = MotionMode::kFramp;
  float motion_value = 0;  // rad (FRAMP, FSTEP), rad/s (FVEL), A (FCUR)
  uint16_t time_ms = 0;    // FSTEP only
};

struct RequestResult {
  DecodeError error = DecodeError::kNone;
  uint8_t dlc_needed = 0;  // kWrongDlc: the length the request needs
  Request request;         // valid when ok()
  bool ok() const { return error == DecodeError::kNone; }
};

/// Decodes a frame a host sent. Never throws, never reads past frame.dlc.
RequestResult DecodeRequest(const CanFrame& frame);

// ---- Replies (module -> host, on 0x0A0 + id) ----

/// RESET, HOME or HALT acknowledged: byte 0 echoed (dlc 1, [assumed]).
CanFrame EncodeCommandAck(int module_id, Command command);
/// A parameter written: 08 PP 64.
CanFrame EncodeSetExtendedAck(int module_id, Parameter parameter);
/// A parameter read: 0A PP and the value as the parameter's type says.
CanFrame EncodeGetReplyFloat(int module_id, Parameter parameter, float value);
CanFrame EncodeGetReplyInt32(int module_id, Parameter parameter, int32_t value);
CanFrame EncodeGetReplyUint32(int module_id, Parameter parameter, uint32_t value);
CanFrame EncodeGetReplyUint16(int module_id, Parameter parameter, uint16_t value);
/// ACT_FPOSSTATEDIO read: 0A 62, position, short state, digital I/O.
CanFrame EncodeGetReplyPosStateDio(int module_id, float position_rad, uint8_t short_state,
                                   uint8_t dio);
/// A plain-mode motion started: 0B MM.
CanFrame EncodeMotionEcho(int module_id, MotionMode mode);
/// An acknowledged-mode motion started: 0B MM, position, short state, digital I/O.
CanFrame EncodeMotionStateReply(int module_id, MotionMode mode, float position_rad,
                                uint8_t short_state, uint8_t dio);

}  // namespace m5
}  // namespace vsgrasp
