#pragma once

// The Schunk PowerCube M5 protocol over CAN: identifiers, command bytes, motion
// modes and parameters (docs/hardware.md §1, which names the public sources).
// Both directions' codecs use these: host_codec.h (what a driver sends and parses)
// and module_codec.h (what a module, or the simulator playing one, parses and sends).
//
// No Debian package implements the M5 protocol (the vendor's libm5api is not
// packaged, and its licence and blocking design do not suit a 100 Hz loop), so the
// codec is the project's own, written from the frame layout, not from that code.
//
// Frame layout (every message is one CAN frame, standard 11-bit id):
//   byte 0     command
//   byte 1     parameter id or motion mode
//   bytes 2-5  a 4-byte value: IEEE-754 float, int32 or uint32, little-endian
//   bytes 6-7  a uint16, little-endian (FSTEP's time in ms)

#include <cstdint>

namespace vsgrasp {
namespace m5 {

// CAN identifiers: a base plus the module id (1..31), or the broadcast id.
inline constexpr uint32_t kSetIdBase = 0x0E0;    // host -> module: commands, writes, motion
inline constexpr uint32_t kGetIdBase = 0x0C0;    // host -> module: parameter reads
inline constexpr uint32_t kAckIdBase = 0x0A0;    // module -> host: acknowledgements, replies
inline constexpr uint32_t kStateIdBase = 0x060;  // module -> host: state messages
inline constexpr uint32_t kBroadcastId = 0x100;  // host -> every module
inline constexpr int kMinModuleId = 1;
inline constexpr int kMaxModuleId = 31;

constexpr bool IsValidModuleId(int module_id) {
  return module_id >= kMinModuleId && module_id <= kMaxModuleId;
}

// Byte 0.
enum class Command : uint8_t {
  kReset = 0x00,        // clear an error (also as broadcast)
  kHome = 0x01,         // run the homing move (also as broadcast)
  kHalt = 0x02,         // stop, brake on (also as broadcast)
  kWatchdog = 0x07,     // refresh the module watchdog (broadcast)
  kSetExtended = 0x08,  // write a parameter
  kGetExtended = 0x0A,  // read a parameter
  kSetMotion = 0x0B,    // start a motion
  kSavePos = 0x0E,      // broadcast only
  kStartMove = 0x0F,    // broadcast only: start the motions set up on every module at once
};

// Byte 1 of SET_MOTION. The acknowledged form is the plain mode + 0x0A; its reply
// carries position, short state and digital I/O (host_codec.h, MotionAck).
enum class MotionMode : uint8_t {
  kFramp = 0x04,     // to a position (rad) on a trapezoidal ramp (parameters 0x4F, 0x50)
  kFstep = 0x06,     // to a position (rad) in a given time (ms, bytes 6-7)
  kFvel = 0x07,      // at a velocity (rad/s)
  kFcur = 0x08,      // at a motor current (A)
  kFrampAck = 0x0E,  // 14
  kFstepAck = 0x10,  // 16
  kFvelAck = 0x11,   // 17
  kFcurAck = 0x12,   // 18
};
inline constexpr uint8_t kAckModeOffset = 0x0A;

// Byte 1 of SET_EXTENDED / GET_EXTENDED.
enum class Parameter : uint8_t {
  kDefSerialNo = 0x1A,
  kDefConfig = 0x1B,
  kDefVersion = 0x1D,  // used for discovery
  kActState = 0x27,    // the 32-bit state word (state_word.h)
  kActConfig = 0x39,   // includes the watchdog-enable and synchronised-motion bits
  kActFpos = 0x3C,     // position, rad
  kActFvel = 0x41,     // velocity, rad/s
  kActFminPos = 0x45,  // soft limits, rad
  kActFmaxPos = 0x46,
  kActFmaxVel = 0x48,   // rad/s
  kActFmaxAcc = 0x4A,   // rad/s^2
  kActFmaxCur = 0x4C,   // A
  kActFcur = 0x4D,      // current, A
  kActFrampVel = 0x4F,  // ramp velocity for FRAMP, rad/s
  kActFrampAcc = 0x50,  // ramp acceleration for FRAMP, rad/s^2
  kActIpos = 0x5A,      // position in encoder ticks (int32)
  kActIminPos = 0x5C,   // soft limits in encoder ticks (int32)
  kActImaxPos = 0x5D,
  kActFposStateDio = 0x62,  // position, short state and digital I/O in one reply
};

// How a parameter's value travels in bytes 2.. of a reply or a write.
enum class ValueType : uint8_t {
  kFloat,        // bytes 2-5
  kInt32,        // bytes 2-5
  kUint32,       // bytes 2-5
  kUint16,       // bytes 2-3 (DEF_VERSION, as the public library reads it)
  kPosStateDio,  // float position bytes 2-5, short state byte 6, digital I/O byte 7
};

enum class Access : uint8_t { kRead, kWrite, kReadWrite };

struct ParameterInfo {
  Parameter parameter;
  ValueType type;
  Access access;
  const char* name;  // "ACT_FPOS"
};

/// The parameter's type, access and name; false for an id this codec does not know
/// (its value's type is then unknown, so a reply to it cannot be decoded).
bool LookUpParameter(uint8_t parameter_id, ParameterInfo* info);

/// The acknowledgement reply's byte 2 to SET_EXTENDED.
inline constexpr uint8_t kSetExtendedAckByte = 0x64;

// Lengths (dlc) of the frames the codecs write; readers accept longer frames (the
// extra bytes are ignored) and reject shorter ones.
inline constexpr uint8_t kCommandDlc = 1;         // RESET, HOME, HALT, WATCHDOG, broadcasts
inline constexpr uint8_t kGetExtendedDlc = 2;     // command, parameter
inline constexpr uint8_t kSetExtendedDlc = 6;     // command, parameter, value
inline constexpr uint8_t kMotionDlc = 6;          // command, mode, value
inline constexpr uint8_t kFstepDlc = 8;           // command, mode, position, time
inline constexpr uint8_t kSetExtendedAckDlc = 3;  // command, parameter, 0x64
inline constexpr uint8_t kMotionEchoDlc = 2;      // command, mode
inline constexpr uint8_t kMotionAckStateDlc = 8;  // command, mode, position, state, dio
inline constexpr uint8_t kGetReplyDlc = 6;        // command, parameter, value
inline constexpr uint8_t kGetReplyUint16Dlc = 4;  // command, parameter, uint16

constexpr bool IsKnownMotionMode(uint8_t mode) {
  return mode == 0x04 || mode == 0x06 || mode == 0x07 || mode == 0x08 || mode == 0x0E ||
         mode == 0x10 || mode == 0x11 || mode == 0x12;
}
constexpr bool IsAcknowledgedMode(MotionMode mode) { return static_cast<uint8_t>(mode) > 0x08; }
/// FRAMP -> FRAMP_ACK, ...; an acknowledged mode stays as it is.
constexpr MotionMode WithStateReply(MotionMode mode) {
  return IsAcknowledgedMode(mode)
             ? mode
             : static_cast<MotionMode>(static_cast<uint8_t>(mode) + kAckModeOffset);
}
/// FRAMP_ACK -> FRAMP, ...; a plain mode stays as it is.
constexpr MotionMode PlainMode(MotionMode mode) {
  return IsAcknowledgedMode(mode)
             ? static_cast<MotionMode>(static_cast<uint8_t>(mode) - kAckModeOffset)
             : mode;
}

/// "RESET", "SET_MOTION", ...; "?" for a byte that is no command.
const char* CommandName(uint8_t command);
/// "FRAMP", "FSTEP_ACK", ...; "?" for a byte that is no mode.
const char* MotionModeName(uint8_t mode);

}  // namespace m5
}  // namespace vsgrasp
