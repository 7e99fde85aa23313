#include "common/m5/decode_error.h"

namespace vsgrasp {
namespace m5 {

const char* DecodeErrorName(DecodeError error) {
  switch (error) {
    case DecodeError::kNone:
      return "no error";
    case DecodeError::kExtendedId:
      return "extended (29-bit) id: M5 uses 11-bit ids";
    case DecodeError::kRemoteFrame:
      return "remote frame: M5 messages carry data";
    case DecodeError::kNotAReplyId:
      return "id not in the acknowledgement range 0x0A1..0x0BF";
    case DecodeError::kStateMessage:
      return "a module state message (0x060 + id), not a reply";
    case DecodeError::kNotARequestId:
      return "id is no M5 request id (0x0E0/0x0C0 + id, 0x100)";
    case DecodeError::kWrongDlc:
      return "wrong dlc: too short for the command";
    case DecodeError::kUnknownCommand:
      return "unknown command byte";
    case DecodeError::kWrongIdForCommand:
      return "command not expected on this id";
    case DecodeError::kUnknownParameter:
      return "unknown parameter id";
    case DecodeError::kUnknownMotionMode:
      return "unknown motion mode";
    case DecodeError::kBadAckByte:
      return "SET_EXTENDED acknowledgement without 0x64 in byte 2";
    case DecodeError::kNonFiniteFloat:
      return "non-finite float value";
    case DecodeError::kNotWritable:
      return "parameter is read-only";
  }
  return "?";
}

}  // namespace m5
}  // namespace vsgrasp
