#include "common/m5/protocol.h"

namespace vsgrasp {
namespace m5 {
namespace {

// Types as the public library reads them (docs/hardware.md §1 "Parameters").
constexpr ParameterInfo kParameters[] = {
    {Parameter::kDefSerialNo, ValueType::kUint32, Access::kRead, "DEF_SERIALNO"},
    {Parameter::kDefConfig, ValueType::kUint32, Access::kRead, "DEF_CONFIG"},
    {Parameter::kDefVersion, ValueType::kUint16, Access::kRead, "DEF_VERSION"},
    {Parameter::kActState, ValueType::kUint32, Access::kRead, "ACT_STATE"},
    {Parameter::kActConfig, ValueType::kUint32, Access::kReadWrite, "ACT_CONFIG"},
    {Parameter::kActFpos, ValueType::kFloat, Access::kRead, "ACT_FPOS"},
    {Parameter::kActFvel, ValueType::kFloat, Access::kRead, "ACT_FVEL"},
    {Parameter::kActFminPos, ValueType::kFloat, Access::kReadWrite, "ACT_FMINPOS"},
    {Parameter::kActFmaxPos, ValueType::kFloat, Access::kReadWrite, "ACT_FMAXPOS"},
    {Parameter::kActFmaxVel, ValueType::kFloat, Access::kReadWrite, "ACT_FMAXVEL"},
    {Parameter::kActFmaxAcc, ValueType::kFloat, Access::kReadWrite, "ACT_FMAXACC"},
    {Parameter::kActFmaxCur, ValueType::kFloat, Access::kReadWrite, "ACT_FMAXCUR"},
    {Parameter::kActFcur, ValueType::kFloat, Access::kRead, "ACT_FCUR"},
    {Parameter::kActFrampVel, ValueType::kFloat, Access::kWrite, "ACT_FRAMPVEL"},
    {Parameter::kActFrampAcc, ValueType::kFloat, Access::kWrite, "ACT_FRAMPACC"},
    {Parameter::kActIpos, ValueType::kInt32, Access::kRead, "ACT_IPOS"},
    {Parameter::kActIminPos, ValueType::kInt32, Access::kReadWrite, "ACT_IMINPOS"},
    {Parameter::kActImaxPos, ValueType::kInt32, Access::kReadWrite, "ACT_IMAXPOS"},
    {Parameter::kActFposStateDio, ValueType::kPosStateDio, Access::kRead, "ACT_FPOSSTATEDIO"},
};

}  // namespace

bool LookUpParameter(uint8_t parameter_id, ParameterInfo* info) {
  for (const ParameterInfo& p : kParameters) {
    if (static_cast<uint8_t>(p.parameter) == parameter_id) {
      *info = p;
      return true;
    }
  }
  return false;
}

const char* CommandName(uint8_t command) {
  switch (command) {
    case 0x00:
      return "RESET";
    case 0x01:
      return "HOME";
    case 0x02:
      return "HALT";
    case 0x07:
      return "WATCHDOG";
    case 0x08:
      return "SET_EXTENDED";
    case 0x0A:
      return "GET_EXTENDED";
    case 0x0B:
      return "SET_MOTION";
    case 0x0E:
      return "SAVE_POS";
    case 0x0F:
      return "START_MOVE";
    default:
      return "?";
  }
}

const char* MotionModeName(uint8_t mode) {
  switch (mode) {
    case 0x04:
      return "FRAMP";
    case 0x06:
      return "FSTEP";
    case 0x07:
      return "FVEL";
    case 0x08:
      return "FCUR";
    case 0x0E:
      return "FRAMP_ACK";
    case 0x10:
      return "FSTEP_ACK";
    case 0x11:
      return "FVEL_ACK";
    case 0x12:
      return "FCUR_ACK";
    default:
      return "?";
  }
}

}  // namespace m5
}  // namespace vsgrasp
