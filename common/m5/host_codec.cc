#include "common/m5/host_codec.h"

#include <cmath>

#include "common/base/assert.h"
#include "common/m5/wire.h"

namespace vsgrasp {
namespace m5 {
namespace {

CanFrame Frame(uint32_t id, uint8_t dlc) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

CanFrame ToModule(uint32_t base, int module_id, uint8_t dlc) {
  VSGRASP_DEMAND(IsValidModuleId(module_id));
  return Frame(base + static_cast<uint32_t>(module_id), dlc);
}

CanFrame Command1(uint32_t id, Command command) {
  CanFrame f = Frame(id, kCommandDlc);
  f.data[0] = static_cast<uint8_t>(command);
  return f;
}

CanFrame SetExtended(int module_id, Parameter parameter, ValueType type) {
  ParameterInfo info;
  VSGRASP_DEMAND(LookUpParameter(static_cast<uint8_t>(parameter), &info));
  VSGRASP_DEMAND(info.type == type);
  VSGRASP_DEMAND(info.access != Access::kRead);
  CanFrame f = ToModule(kSetIdBase, module_id, kSetExtendedDlc);
  f.data[0] = static_cast<uint8_t>(Command::kSetExtended);
  f.data[1] = static_cast<uint8_t>(parameter);
  return f;
}

CanFrame Motion(int module_id, MotionMode plain, MotionReply reply, float value, uint8_t dlc) {
  VSGRASP_DEMAND(std::isfinite(value));
  CanFrame f = ToModule(kSetIdBase, module_id, dlc);
  f.data[0] = static_cast<uint8_t>(Command::kSetMotion);
  f.data[1] =
      static_cast<uint8_t>(reply == MotionReply::kWithState ? WithStateReply(plain) : plain);
  wire::PutFloat(&f.data[2], value);
  return f;
}

ReplyResult Error(DecodeError error, uint8_t dlc_needed = 0) {
  ReplyResult r;
  r.error = error;
  r.dlc_needed = dlc_needed;
  return r;
}

}  // namespace

CanFrame EncodeReset(int module_id) {
  VSGRASP_DEMAND(IsValidModuleId(module_id));
  return Command1(kSetIdBase + module_id, Command::kReset);
}
CanFrame EncodeHome(int module_id) {
  VSGRASP_DEMAND(IsValidModuleId(module_id));
  return Command1(kSetIdBase + module_id, Command::kHome);
}
CanFrame EncodeHalt(int module_id) {
  VSGRASP_DEMAND(IsValidModuleId(module_id));
  return Command1(kSetIdBase + module_id, Command::kHalt);
}
CanFrame EncodeBroadcastReset() { return Command1(kBroadcastId, Command::kReset); }
CanFrame EncodeBroadcastHome() { return Command1(kBroadcastId, Command::kHome); }
CanFrame EncodeBroadcastHalt() { return Command1(kBroadcastId, Command::kHalt); }
CanFrame EncodeWatchdogRefresh() { return Command1(kBroadcastId, Command::kWatchdog); }
CanFrame EncodeSavePos() { return Command1(kBroadcastId, Command::kSavePos); }
CanFrame EncodeStartMove() { return Command1(kBroadcastId, Command::kStartMove); }

CanFrame EncodeSetExtendedFloat(int module_id, Parameter parameter, float value) {
  VSGRASP_DEMAND(std::isfinite(value));
  CanFrame f = SetExtended(module_id, parameter, ValueType::kFloat);
  wire::PutFloat(&f.data[2], value);
  return f;
}
CanFrame EncodeSetExtendedInt32(int module_id, Parameter parameter, int32_t value) {
  CanFrame f = SetExtended(module_id, parameter, ValueType::kInt32);
  wire::PutInt32(&f.data[2], value);
  return f;
}
CanFrame EncodeSetExtendedUint32(int module_id, Parameter parameter, uint32_t value) {
  CanFrame f = SetExtended(module_id, parameter, ValueType::kUint32);
  wire::PutUint32(&f.data[2], value);
  return f;
}

CanFrame EncodeGetExtended(int module_id, Parameter parameter) {
  CanFrame f = ToModule(kGetIdBase, module_id, kGetExtendedDlc);
  f.data[0] = static_cast<uint8_t>(Command::kGetExtended);
  f.data[1] = static_cast<uint8_t>(parameter);
  return f;
}

CanFrame EncodeFramp(int module_id, float target_rad, MotionReply reply) {
  return Motion(module_id, MotionMode::kFramp, reply, target_rad, kMotionDlc);
}
CanFrame EncodeFstep(int module_id, float target_rad, uint16_t time_ms, MotionReply reply) {
  CanFrame f = Motion(module_id, MotionMode::kFstep, reply, target_rad, kFstepDlc);
  wire::PutUint16(&f.data[6], time_ms);
  return f;
}
CanFrame EncodeFvel(int module_id, float velocity_rad_s, MotionReply reply) {
  return Motion(module_id, MotionMode::kFvel, reply, velocity_rad_s, kMotionDlc);
}
CanFrame EncodeFcur(int module_id, float current_a, MotionReply reply) {
  return Motion(module_id, MotionMode::kFcur, reply, current_a, kMotionDlc);
}

ReplyResult ParseReply(const CanFrame& frame) {
  if (frame.extended) return Error(DecodeError::kExtendedId);
  if (frame.rtr) return Error(DecodeError::kRemoteFrame);
  if (frame.id > kStateIdBase && frame.id <= kStateIdBase + kMaxModuleId) {
    return Error(DecodeError::kStateMessage);
  }
  if (frame.id <= kAckIdBase || frame.id > kAckIdBase + kMaxModuleId) {
    return Error(DecodeError::kNotAReplyId);
  }
  if (frame.dlc < 1 || frame.dlc > kCanMaxDlc) return Error(DecodeError::kWrongDlc, 1);
  const uint8_t* d = frame.data;
  ReplyResult r;
  Reply& reply = r.reply;
  reply.module_id = static_cast<int>(frame.id - kAckIdBase);
  reply.command = static_cast<Command>(d[0]);
  switch (reply.command) {
    case Command::kReset:
    case Command::kHome:
    case Command::kHalt:
      reply.kind = ReplyKind::kCommandAck;
      return r;
    case Command::kSetExtended: {
      if (frame.dlc < kSetExtendedAckDlc) return Error(DecodeError::kWrongDlc, kSetExtendedAckDlc);
      ParameterInfo info;
      if (!LookUpParameter(d[1], &info)) return Error(DecodeError::kUnknownParameter);
      if (d[2] != kSetExtendedAckByte) return Error(DecodeError::kBadAckByte);
      reply.kind = ReplyKind::kSetExtendedAck;
      reply.parameter = info.parameter;
      return r;
    }
    case Command::kGetExtended: {
      if (frame.dlc < 2) return Error(DecodeError::kWrongDlc, 2);
      ParameterInfo info;
      if (!LookUpParameter(d[1], &info)) return Error(DecodeError::kUnknownParameter);
      reply.kind = ReplyKind::kGetExtended;
      reply.parameter = info.parameter;
      reply.value_type = info.type;
      const uint8_t needed = info.type == ValueType::kUint16        ? kGetReplyUint16Dlc
                             : info.type == ValueType::kPosStateDio ? kMotionAckStateDlc
                                                                    : kGetReplyDlc;
      if (frame.dlc < needed) return Error(DecodeError::kWrongDlc, needed);
      switch (info.type) {
        case ValueType::kFloat:
          reply.value_float = wire::GetFloat(&d[2]);
          if (!std::isfinite(reply.value_float)) return Error(DecodeError::kNonFiniteFloat);
          break;
        case ValueType::kInt32:
          reply.value_int32 = wire::GetInt32(&d[2]);
          break;
        case ValueType::kUint32:
          reply.value_uint32 = wire::GetUint32(&d[2]);
          break;
        case ValueType::kUint16:
          reply.value_uint32 = wire::GetUint16(&d[2]);
          break;
        case ValueType::kPosStateDio:
          reply.position_rad = wire::GetFloat(&d[2]);
          if (!std::isfinite(reply.position_rad)) return Error(DecodeError::kNonFiniteFloat);
          reply.short_state = d[6];
          reply.dio = d[7];
          break;
      }
      return r;
    }
    case Command::kSetMotion: {
      if (frame.dlc < kMotionEchoDlc) return Error(DecodeError::kWrongDlc, kMotionEchoDlc);
      if (!IsKnownMotionMode(d[1])) return Error(DecodeError::kUnknownMotionMode);
      reply.mode = static_cast<MotionMode>(d[1]);
      if (!IsAcknowledgedMode(reply.mode)) {
        reply.kind = ReplyKind::kMotionEcho;
        return r;
      }
      if (frame.dlc < kMotionAckStateDlc) return Error(DecodeError::kWrongDlc, kMotionAckStateDlc);
      reply.kind = ReplyKind::kMotionState;
      reply.position_rad = wire::GetFloat(&d[2]);
      if (!std::isfinite(reply.position_rad)) return Error(DecodeError::kNonFiniteFloat);
      reply.short_state = d[6];
      reply.dio = d[7];
      return r;
    }
    case Command::kWatchdog:
    case Command::kSavePos:
    case Command::kStartMove:
      return Error(DecodeError::kWrongIdForCommand);  // broadcasts are not acknowledged
  }
  return Error(DecodeError::kUnknownCommand);
}

bool IsReplyTo(const Reply& reply, const CanFrame& request) {
  if (request.extended || request.rtr || request.dlc < 1) return false;
  const uint32_t base = request.id - static_cast<uint32_t>(reply.module_id);
  if (base != kSetIdBase && base != kGetIdBase) return false;
  if (request.data[0] != static_cast<uint8_t>(reply.command)) return false;
  switch (reply.kind) {
    case ReplyKind::kCommandAck:
      return base == kSetIdBase;
    case ReplyKind::kSetExtendedAck:
      return base == kSetIdBase && request.dlc >= 2 &&
             request.data[1] == static_cast<uint8_t>(reply.parameter);
    case ReplyKind::kGetExtended:
      return base == kGetIdBase && request.dlc >= 2 &&
             request.data[1] == static_cast<uint8_t>(reply.parameter);
    case ReplyKind::kMotionEcho:
    case ReplyKind::kMotionState:
      return base == kSetIdBase && request.dlc >= 2 &&
             request.data[1] == static_cast<uint8_t>(reply.mode);
  }
  return false;
}

}  // namespace m5
}  // namespace vsgrasp
