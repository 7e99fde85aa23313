#include "common/m5/module_codec.h"

#include <cmath>

#include "common/base/assert.h"
#include "common/m5/wire.h"

namespace vsgrasp {
namespace m5 {
namespace {

RequestResult Error(DecodeError error, uint8_t dlc_needed = 0) {
  RequestResult r;
  r.error = error;
  r.dlc_needed = dlc_needed;
  return r;
}

CanFrame ToHost(int module_id, uint8_t dlc, uint8_t byte0, uint8_t byte1) {
  VSGRASP_DEMAND(IsValidModuleId(module_id));
  CanFrame f;
  f.id = kAckIdBase + static_cast<uint32_t>(module_id);
  f.dlc = dlc;
  f.data[0] = byte0;
  f.data[1] = byte1;
  return f;
}

CanFrame GetReply(int module_id, Parameter parameter, ValueType type, uint8_t dlc) {
  ParameterInfo info;
  VSGRASP_DEMAND(LookUpParameter(static_cast<uint8_t>(parameter), &info));
  VSGRASP_DEMAND(info.type == type);
  return ToHost(module_id, dlc, static_cast<uint8_t>(Command::kGetExtended),
                static_cast<uint8_t>(parameter));
}

}  // namespace

RequestResult DecodeRequest(const CanFrame& frame) {
  if (frame.extended) return Error(DecodeError::kExtendedId);
  if (frame.rtr) return Error(DecodeError::kRemoteFrame);
  RequestResult r;
  Request& q = r.request;
  bool on_get_id = false;
  if (frame.id == kBroadcastId) {
    q.broadcast = true;
  } else if (frame.id > kSetIdBase && frame.id <= kSetIdBase + kMaxModuleId) {
    q.module_id = static_cast<int>(frame.id - kSetIdBase);
  } else if (frame.id > kGetIdBase && frame.id <= kGetIdBase + kMaxModuleId) {
    q.module_id = static_cast<int>(frame.id - kGetIdBase);
    on_get_id = true;
  } else {
    return Error(DecodeError::kNotARequestId);
  }
  if (frame.dlc < 1 || frame.dlc > kCanMaxDlc) return Error(DecodeError::kWrongDlc, 1);
  const uint8_t* d = frame.data;
  q.command = static_cast<Command>(d[0]);
  switch (q.command) {
    case Command::kReset:
    case Command::kHome:
    case Command::kHalt:
      if (on_get_id) return Error(DecodeError::kWrongIdForCommand);
      return r;
    case Command::kWatchdog:
    case Command::kSavePos:
    case Command::kStartMove:
      if (!q.broadcast) return Error(DecodeError::kWrongIdForCommand);
      return r;
    case Command::kGetExtended: {
      if (!on_get_id) return Error(DecodeError::kWrongIdForCommand);
      if (frame.dlc < kGetExtendedDlc) return Error(DecodeError::kWrongDlc, kGetExtendedDlc);
      ParameterInfo info;
      if (!LookUpParameter(d[1], &info)) return Error(DecodeError::kUnknownParameter);
      q.parameter = info.parameter;
      q.value_type = info.type;
      return r;
    }
    case Command::kSetExtended: {
      if (on_get_id || q.broadcast) return Error(DecodeError::kWrongIdForCommand);
      if (frame.dlc < kSetExtendedDlc) return Error(DecodeError::kWrongDlc, kSetExtendedDlc);
      ParameterInfo info;
      if (!LookUpParameter(d[1], &info)) return Error(DecodeError::kUnknownParameter);
      if (info.access == Access::kRead) return Error(DecodeError::kNotWritable);
      q.parameter = info.parameter;
      q.value_type = info.type;
      switch (info.type) {
        case ValueType::kFloat:
          q.value_float = wire::GetFloat(&d[2]);
          if (!std::isfinite(q.value_float)) return Error(DecodeError::kNonFiniteFloat);
          break;
        case ValueType::kInt32:
          q.value_int32 = wire::GetInt32(&d[2]);
          break;
        case ValueType::kUint32:
          q.value_uint32 = wire::GetUint32(&d[2]);
          break;
        case ValueType::kUint16:       // no writable parameter has these types
        case ValueType::kPosStateDio:  // (LookUpParameter's table): a table error
          return Error(DecodeError::kNotWritable);
      }
      return r;
    }
    case Command::kSetMotion: {
      if (on_get_id || q.broadcast) return Error(DecodeError::kWrongIdForCommand);
      if (frame.dlc < 2) return Error(DecodeError::kWrongDlc, kMotionDlc);
      if (!IsKnownMotionMode(d[1])) return Error(DecodeError::kUnknownMotionMode);
      q.mode = static_cast<MotionMode>(d[1]);
      const bool step = PlainMode(q.mode) == MotionMode::kFstep;
      const uint8_t needed = step ? kFstepDlc : kMotionDlc;
      if (frame.dlc < needed) return Error(DecodeError::kWrongDlc, needed);
      q.motion_value = wire::GetFloat(&d[2]);
      if (!std::isfinite(q.motion_value)) return Error(DecodeError::kNonFiniteFloat);
      if (step) q.time_ms = wire::GetUint16(&d[6]);
      return r;
    }
  }
  return Error(DecodeError::kUnknownCommand);
}

CanFrame EncodeCommandAck(int module_id, Command command) {
  VSGRASP_DEMAND(command == Command::kReset || command == Command::kHome ||
                 command == Command::kHalt);
  CanFrame f = ToHost(module_id, kCommandDlc, static_cast<uint8_t>(command), 0);
  f.data[1] = 0;  // past dlc: kept 0
  return f;
}

CanFrame EncodeSetExtendedAck(int module_id, Parameter parameter) {
  ParameterInfo info;
  VSGRASP_DEMAND(LookUpParameter(static_cast<uint8_t>(parameter), &info));
  CanFrame f = ToHost(module_id, kSetExtendedAckDlc, static_cast<uint8_t>(Command::kSetExtended),
                      static_cast<uint8_t>(parameter));
  f.data[2] = kSetExtendedAckByte;
  return f;
}

CanFrame EncodeGetReplyFloat(int module_id, Parameter parameter, float value) {
  VSGRASP_DEMAND(std::isfinite(value));
  CanFrame f = GetReply(module_id, parameter, ValueType::kFloat, kGetReplyDlc);
  wire::PutFloat(&f.data[2], value);
  return f;
}
CanFrame EncodeGetReplyInt32(int module_id, Parameter parameter, int32_t value) {
  CanFrame f = GetReply(module_id, parameter, ValueType::kInt32, kGetReplyDlc);
  wire::PutInt32(&f.data[2], value);
  return f;
}
CanFrame EncodeGetReplyUint32(int module_id, Parameter parameter, uint32_t value) {
  CanFrame f = GetReply(module_id, parameter, ValueType::kUint32, kGetReplyDlc);
  wire::PutUint32(&f.data[2], value);
  return f;
}
CanFrame EncodeGetReplyUint16(int module_id, Parameter parameter, uint16_t value) {
  CanFrame f = GetReply(module_id, parameter, ValueType::kUint16, kGetReplyUint16Dlc);
  wire::PutUint16(&f.data[2], value);
  return f;
}
CanFrame EncodeGetReplyPosStateDio(int module_id, float position_rad, uint8_t short_state,
                                   uint8_t dio) {
  VSGRASP_DEMAND(std::isfinite(position_rad));
  CanFrame f =
      GetReply(module_id, Parameter::kActFposStateDio, ValueType::kPosStateDio, kMotionAckStateDlc);
  wire::PutFloat(&f.data[2], position_rad);
  f.data[6] = short_state;
  f.data[7] = dio;
  return f;
}

CanFrame EncodeMotionEcho(int module_id, MotionMode mode) {
  VSGRASP_DEMAND(IsKnownMotionMode(static_cast<uint8_t>(mode)) && !IsAcknowledgedMode(mode));
  return ToHost(module_id, kMotionEchoDlc, static_cast<uint8_t>(Command::kSetMotion),
                static_cast<uint8_t>(mode));
}

CanFrame EncodeMotionStateReply(int module_id, MotionMode mode, float position_rad,
                                uint8_t short_state, uint8_t dio) {
  VSGRASP_DEMAND(IsKnownMotionMode(static_cast<uint8_t>(mode)) && IsAcknowledgedMode(mode));
  VSGRASP_DEMAND(std::isfinite(position_rad));
  CanFrame f = ToHost(module_id, kMotionAckStateDlc, static_cast<uint8_t>(Command::kSetMotion),
                      static_cast<uint8_t>(mode));
  wire::PutFloat(&f.data[2], position_rad);
  f.data[6] = short_state;
  f.data[7] = dio;
  return f;
}

}  // namespace m5
}  // namespace vsgrasp
