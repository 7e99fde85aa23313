#pragma once

// Why an M5 frame could not be decoded, shared by both directions' decoders
// (host_codec.h ParseReply, module_codec.h DecodeRequest). A decoder never reads
// past dlc, never throws and never allocates: it returns one of these, with the
// length it needed for kWrongDlc. DecodeErrorName gives a fixed one-line reason.

#include <cstdint>

namespace vsgrasp {
namespace m5 {

enum class DecodeError : uint8_t {
  kNone,
  kExtendedId,         // M5 uses 11-bit identifiers only
  kRemoteFrame,        // a remote frame carries no M5 message
  kNotAReplyId,        // not 0x0A1..0x0BF (acknowledgement + module 1..31)
  kStateMessage,       // 0x061..0x07F: a module's state message, not a reply
  kNotARequestId,      // not 0x0E1..0x0FF, 0x0C1..0x0DF or 0x100
  kWrongDlc,           // shorter than the command needs (see dlc_needed)
  kUnknownCommand,     // byte 0 is no M5 command
  kWrongIdForCommand,  // a command that does not travel on this id (e.g. SAVE_POS
                       // to one module, GET_EXTENDED on the set id, a reply to START_MOVE)
  kUnknownParameter,   // byte 1 is no parameter this codec knows the type of
  kUnknownMotionMode,  // byte 1 of SET_MOTION is no motion mode
  kBadAckByte,         // SET_EXTENDED's reply without 0x64 in byte 2
  kNonFiniteFloat,     // a float value or position is NaN or infinite
  kNotWritable,        // SET_EXTENDED of a read-only parameter
};

const char* DecodeErrorName(DecodeError error);

}  // namespace m5
}  // namespace vsgrasp
