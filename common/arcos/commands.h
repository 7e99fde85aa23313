#pragma once

// ARCOS client commands (client to robot): their numbers, argument encoding, an
// encoder for each, and the robot side's decoder (the simulator plays the robot
// in hardware-in-the-loop mode, and tests script one).
//
// A command packet's data is the command number, then at most one argument:
//
//   0x3B lo hi      a positive integer (or zero), 2 bytes, low byte first
//   0x1B lo hi      a negative integer: its magnitude, 2 bytes, low byte first
//   0x2B n c1..cn   a string: length byte, then the characters
//
// Command          number  argument
//   SYNC0 / PULSE    0     none (SYNC0 at connection, PULSE as keep-alive after)
//   SYNC1 / OPEN     1     none (OPEN starts the controller and its SIPs)
//   SYNC2 / CLOSE    2     none (CLOSE stops the controller)
//   ENABLE           4     int 1 motors on, 0 off
//   ROTATE           9     int deg/s
//   VEL             11     int mm/s, signed
//   RVEL            21     int deg/s, signed (counter-clockwise positive)
//   STOP            29     none
//   VEL2            32     0x3B R L: right and left wheel speeds as two signed
//                          bytes (right in the low byte, left in the high byte,
//                          as the Pioneer manual lays out VEL2 [assumed for the
//                          Grandar]), each in units of the VEL2 divisor
//                          (20 mm/s by default) and limited to +-126
//   E_STOP          55     none
//
// The same numbers mean SYNCn during the handshake and PULSE/OPEN/CLOSE after
// it; the decoder reports the number and the robot knows which it is in.
//
// Pure codec: no I/O, no allocation, no exceptions.

#include <cstdint>

#include "common/arcos/packet.h"

namespace vsgrasp::arcos {

/// Command numbers (data[0] of a client packet).
namespace command {
inline constexpr std::uint8_t kSync0 = 0;
inline constexpr std::uint8_t kSync1 = 1;
inline constexpr std::uint8_t kSync2 = 2;
inline constexpr std::uint8_t kPulse = 0;
inline constexpr std::uint8_t kOpen = 1;
inline constexpr std::uint8_t kClose = 2;
inline constexpr std::uint8_t kEnable = 4;
inline constexpr std::uint8_t kRotate = 9;
inline constexpr std::uint8_t kVel = 11;
inline constexpr std::uint8_t kRvel = 21;
inline constexpr std::uint8_t kStop = 29;
inline constexpr std::uint8_t kVel2 = 32;
inline constexpr std::uint8_t kEStop = 55;
}  // namespace command

/// Argument type bytes.
inline constexpr std::uint8_t kArgPositiveInt = 0x3B;
inline constexpr std::uint8_t kArgNegativeInt = 0x1B;
inline constexpr std::uint8_t kArgString = 0x2B;

/// The largest magnitude an integer argument carries: the clients (ARIA's
/// comInt) send a signed 16-bit value, so the robot side need not take more.
inline constexpr int kMaxIntArgument = 32767;
/// VEL2's limit per wheel, in divisor units.
inline constexpr int kMaxVel2Units = 126;

// ---- Encoders (client side). Each returns the framed wire bytes. ----

/// SYNC0, SYNC1 or SYNC2 (n = 0, 1, 2).
Frame EncodeSync(int n);
Frame EncodePulse();
Frame EncodeOpen();
Frame EncodeClose();
Frame EncodeEnable(bool on);
Frame EncodeStop();
Frame EncodeEStop();

/// A command with an integer argument: VEL (mm/s), RVEL and ROTATE (deg/s).
/// What was sent, and whether `value` had to be limited to +-kMaxIntArgument.
struct IntCommandFrame {
  Frame frame;
  int sent = 0;          // the value on the wire
  bool clamped = false;  // |value| > kMaxIntArgument: sent +-kMaxIntArgument
};
IntCommandFrame EncodeIntCommand(std::uint8_t number, int value);
inline IntCommandFrame EncodeVel(int mm_s) { return EncodeIntCommand(command::kVel, mm_s); }
inline IntCommandFrame EncodeRvel(int deg_s) { return EncodeIntCommand(command::kRvel, deg_s); }
inline IntCommandFrame EncodeRotate(int deg_s) { return EncodeIntCommand(command::kRotate, deg_s); }

/// VEL2 with the right and left wheel speeds in divisor units. A wheel outside
/// +-kMaxVel2Units is limited to it, and the result says so (the caller reports
/// it: a silently clamped wheel turns a commanded arc into another arc).
struct Vel2Frame {
  Frame frame;
  int right_sent = 0, left_sent = 0;  // the units on the wire
  bool right_clamped = false, left_clamped = false;
  bool clamped() const { return right_clamped || left_clamped; }
};
Vel2Frame EncodeVel2(int right_units, int left_units);

/// A command with a string argument (ARCOS has some, e.g. SAY; none of the
/// above). False when the command and text do not fit a packet (at most
/// kMaxDataBytes - 3 = 192 characters).
bool EncodeStringCommand(std::uint8_t number, const char* text, std::size_t length, Frame* frame);

// ---- Decoder (robot side). ----

enum class ArgumentKind { kNone, kInt, kVel2 };

/// One decoded client command. `number` is data[0]; which of the value fields
/// is meaningful follows `argument`.
struct ClientCommand {
  std::uint8_t number = 0;
  ArgumentKind argument = ArgumentKind::kNone;
  int value = 0;        // kInt: the signed integer
  int right_units = 0;  // kVel2: signed byte, right wheel
  int left_units = 0;   // kVel2: signed byte, left wheel
};

enum class CommandError {
  kOk = 0,
  kEmpty,               // no data bytes
  kUnknownCommand,      // a number not in the table above
  kMissingArgument,     // the command needs an argument and has none
  kUnexpectedArgument,  // the command takes none and has one
  kBadArgumentType,     // not 0x3B / 0x1B / 0x2B, or the wrong one for the command
  kTruncatedArgument,   // fewer argument bytes than the type says
  kTrailingBytes,       // bytes after the argument
  kBadValue,            // a value the command does not take (ENABLE not 0 or 1)
};
const char* ToString(CommandError error);

/// Decodes one command packet (the data bytes a PacketStreamParser returned).
/// On an error `*out` is unspecified; the robot ignores the packet.
CommandError DecodeCommand(const Packet& packet, ClientCommand* out);

/// Decodes a command with a string argument (EncodeStringCommand's): copies
/// the characters to `text` (NUL-terminated; `capacity` >= 193 always fits).
CommandError DecodeStringCommand(const Packet& packet, char* text, std::size_t capacity,
                                 std::size_t* length);

/// The name of a command number ("SYNC0/PULSE", "VEL2", ...), "UNKNOWN" else.
const char* CommandName(std::uint8_t number);

}  // namespace vsgrasp::arcos
