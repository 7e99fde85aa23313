#include "common/arcos/commands.h"

#include <algorithm>

#include "common/base/assert.h"

namespace vsgrasp::arcos {

namespace {

Frame Bare(std::uint8_t number) {
  Packet p;
  p.Push(number);
  return FramePacket(p);
}

void PushInt(Packet* p, int value) {
  const int magnitude = value < 0 ? -value : value;
  p->Push(value < 0 ? kArgNegativeInt : kArgPositiveInt);
  p->Push(static_cast<std::uint8_t>(magnitude & 0xFF));
  p->Push(static_cast<std::uint8_t>((magnitude >> 8) & 0xFF));
}

int ClampUnits(int units, bool* clamped) {
  *clamped = units > kMaxVel2Units || units < -kMaxVel2Units;
  return std::clamp(units, -kMaxVel2Units, kMaxVel2Units);
}

// What each command takes.
enum class Takes { kUnknown, kNothing, kInt, kVel2 };

Takes WhatItTakes(std::uint8_t number) {
  switch (number) {
    case command::kSync0:
    case command::kSync1:
    case command::kSync2:
    case command::kStop:
    case command::kEStop:
      return Takes::kNothing;
    case command::kEnable:
    case command::kRotate:
    case command::kVel:
    case command::kRvel:
      return Takes::kInt;
    case command::kVel2:
      return Takes::kVel2;
    default:
      return Takes::kUnknown;
  }
}

}  // namespace

Frame EncodeSync(int n) {
  VSGRASP_DEMAND(n >= 0 && n <= 2);
  return Bare(static_cast<std::uint8_t>(n));
}
Frame EncodePulse() { return Bare(command::kPulse); }
Frame EncodeOpen() { return Bare(command::kOpen); }
Frame EncodeClose() { return Bare(command::kClose); }
Frame EncodeStop() { return Bare(command::kStop); }
Frame EncodeEStop() { return Bare(command::kEStop); }
Frame EncodeEnable(bool on) { return EncodeIntCommand(command::kEnable, on ? 1 : 0).frame; }

IntCommandFrame EncodeIntCommand(std::uint8_t number, int value) {
  IntCommandFrame out;
  out.clamped = value > kMaxIntArgument || value < -kMaxIntArgument;
  out.sent = std::clamp(value, -kMaxIntArgument, kMaxIntArgument);
  Packet p;
  p.Push(number);
  PushInt(&p, out.sent);
  out.frame = FramePacket(p);
  return out;
}

Vel2Frame EncodeVel2(int right_units, int left_units) {
  Vel2Frame out;
  out.right_sent = ClampUnits(right_units, &out.right_clamped);
  out.left_sent = ClampUnits(left_units, &out.left_clamped);
  Packet p;
  p.Push(command::kVel2);
  p.Push(kArgPositiveInt);  // two signed bytes, not a signed integer
  p.Push(static_cast<std::uint8_t>(static_cast<std::int8_t>(out.right_sent)));
  p.Push(static_cast<std::uint8_t>(static_cast<std::int8_t>(out.left_sent)));
  out.frame = FramePacket(p);
  return out;
}

bool EncodeStringCommand(std::uint8_t number, const char* text, std::size_t length, Frame* frame) {
  if (length + 3 > kMaxDataBytes || length > 255) return false;
  Packet p;
  p.Push(number);
  p.Push(kArgString);
  p.Push(static_cast<std::uint8_t>(length));
  for (std::size_t i = 0; i < length; ++i) p.Push(static_cast<std::uint8_t>(text[i]));
  *frame = FramePacket(p);
  return true;
}

const char* ToString(CommandError error) {
  switch (error) {
    case CommandError::kOk:
      return "ok";
    case CommandError::kEmpty:
      return "empty packet";
    case CommandError::kUnknownCommand:
      return "unknown command number";
    case CommandError::kMissingArgument:
      return "the command needs an argument";
    case CommandError::kUnexpectedArgument:
      return "the command takes no argument";
    case CommandError::kBadArgumentType:
      return "wrong argument type byte for the command";
    case CommandError::kTruncatedArgument:
      return "argument shorter than its type says";
    case CommandError::kTrailingBytes:
      return "bytes after the argument";
    case CommandError::kBadValue:
      return "argument value out of the command's range";
  }
  return "unknown error";
}

const char* CommandName(std::uint8_t number) {
  switch (number) {
    case command::kSync0:
      return "SYNC0/PULSE";
    case command::kSync1:
      return "SYNC1/OPEN";
    case command::kSync2:
      return "SYNC2/CLOSE";
    case command::kEnable:
      return "ENABLE";
    case command::kRotate:
      return "ROTATE";
    case command::kVel:
      return "VEL";
    case command::kRvel:
      return "RVEL";
    case command::kStop:
      return "STOP";
    case command::kVel2:
      return "VEL2";
    case command::kEStop:
      return "E_STOP";
    default:
      return "UNKNOWN";
  }
}

CommandError DecodeCommand(const Packet& packet, ClientCommand* out) {
  if (packet.size == 0) return CommandError::kEmpty;
  *out = ClientCommand{};
  out->number = packet.data[0];
  const Takes takes = WhatItTakes(out->number);
  if (takes == Takes::kUnknown) return CommandError::kUnknownCommand;
  const std::uint8_t* arg = packet.data.data() + 1;
  const std::size_t n = packet.size - 1;
  if (takes == Takes::kNothing)
    return n == 0 ? CommandError::kOk : CommandError::kUnexpectedArgument;
  if (n == 0) return CommandError::kMissingArgument;
  const std::uint8_t type = arg[0];
  if (type == kArgString) return CommandError::kBadArgumentType;  // no command here takes one
  if (type != kArgPositiveInt && type != kArgNegativeInt) return CommandError::kBadArgumentType;
  if (n < 3) return CommandError::kTruncatedArgument;
  if (n > 3) return CommandError::kTrailingBytes;
  if (takes == Takes::kVel2) {
    if (type != kArgPositiveInt) return CommandError::kBadArgumentType;
    out->argument = ArgumentKind::kVel2;
    out->right_units = static_cast<std::int8_t>(arg[1]);
    out->left_units = static_cast<std::int8_t>(arg[2]);
    if (out->right_units < -kMaxVel2Units || out->right_units > kMaxVel2Units ||
        out->left_units < -kMaxVel2Units || out->left_units > kMaxVel2Units) {
      return CommandError::kBadValue;
    }
    return CommandError::kOk;
  }
  const int magnitude = arg[1] | (arg[2] << 8);
  out->argument = ArgumentKind::kInt;
  out->value = type == kArgNegativeInt ? -magnitude : magnitude;
  if (out->number == command::kEnable && out->value != 0 && out->value != 1) {
    return CommandError::kBadValue;
  }
  return CommandError::kOk;
}

CommandError DecodeStringCommand(const Packet& packet, char* text, std::size_t capacity,
                                 std::size_t* length) {
  if (packet.size == 0) return CommandError::kEmpty;
  if (packet.size < 2) return CommandError::kMissingArgument;
  if (packet.data[1] != kArgString) return CommandError::kBadArgumentType;
  if (packet.size < 3) return CommandError::kTruncatedArgument;
  const std::size_t n = packet.data[2];
  if (packet.size < 3 + n) return CommandError::kTruncatedArgument;
  if (packet.size > 3 + n) return CommandError::kTrailingBytes;
  if (capacity < n + 1) return CommandError::kBadValue;
  for (std::size_t i = 0; i < n; ++i) text[i] = static_cast<char>(packet.data[3 + i]);
  text[n] = '\0';
  *length = n;
  return CommandError::kOk;
}

}  // namespace vsgrasp::arcos
