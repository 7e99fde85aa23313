#include "drivers/arm/startup.h"

#include <cmath>
#include <cstdio>

#include "common/base/assert.h"
#include "common/m5/host_codec.h"

namespace vsgrasp::arm_driver {
namespace {

using m5::Parameter;

constexpr Parameter kSequence[] = {
    Parameter::kDefVersion, Parameter::kActFminPos, Parameter::kActFmaxPos, Parameter::kActFmaxVel,
    Parameter::kActFmaxAcc, Parameter::kActFpos,    Parameter::kActState};
constexpr int kSteps = sizeof(kSequence) / sizeof(kSequence[0]);

}  // namespace

Startup::Startup(std::vector<int> module_ids, double timeout_s, double retry_s)
    : ids_(std::move(module_ids)), timeout_s_(timeout_s), retry_s_(retry_s) {
  VSGRASP_DEMAND(timeout_s > 0 && retry_s > 0);
  for (int id : ids_) {
    VSGRASP_DEMAND(m5::IsValidModuleId(id));
    ModuleInfo info;
    info.id = id;
    info_.push_back(info);
  }
  progress_.resize(ids_.size());
  if (ids_.empty()) status_ = Status::kDone;
}

void Startup::Poll(int64_t now_utime, std::vector<CanFrame>* out) {
  if (status_ != Status::kRunning) return;
  if (start_utime_ < 0) start_utime_ = now_utime;
  for (size_t i = 0; i < ids_.size(); ++i) {
    Progress& p = progress_[i];
    if (p.step >= kSteps) continue;
    if (now_utime - start_utime_ > std::llround(timeout_s_ * 1e6)) {
      m5::ParameterInfo pi;
      m5::LookUpParameter(static_cast<uint8_t>(kSequence[p.step]), &pi);
      char buf[256];
      std::snprintf(buf, sizeof buf,
                    "module %d did not answer %s (0x%02X) within %g s: is it powered, on this "
                    "bus, at this bit rate, and is its id %d?",
                    ids_[i], pi.name, static_cast<unsigned>(kSequence[p.step]), timeout_s_,
                    ids_[i]);
      error_ = buf;
      status_ = Status::kFailed;
      return;
    }
    if (p.sent_utime < 0 || now_utime - p.sent_utime >= std::llround(retry_s_ * 1e6)) {
      out->push_back(m5::EncodeGetExtended(ids_[i], kSequence[p.step]));
      p.sent_utime = now_utime;
    }
  }
}

void Startup::OnFrame(const CanFrame& frame) {
  if (status_ != Status::kRunning) return;
  const m5::ReplyResult r = m5::ParseReply(frame);
  if (!r.ok() || r.reply.kind != m5::ReplyKind::kGetExtended) {
    ++ignored_;
    return;
  }
  for (size_t i = 0; i < ids_.size(); ++i) {
    Progress& p = progress_[i];
    if (ids_[i] != r.reply.module_id || p.step >= kSteps ||
        r.reply.parameter != kSequence[p.step]) {
      continue;
    }
    ModuleInfo& info = info_[i];
    const m5::Reply& y = r.reply;
    switch (y.parameter) {
      case Parameter::kDefVersion:
        info.version = static_cast<uint16_t>(y.value_uint32);
        break;
      case Parameter::kActFminPos:
        info.limits.min_position = y.value_float;
        break;
      case Parameter::kActFmaxPos:
        info.limits.max_position = y.value_float;
        break;
      case Parameter::kActFmaxVel:
        info.limits.max_velocity = y.value_float;
        break;
      case Parameter::kActFmaxAcc:
        info.limits.max_acceleration = y.value_float;
        break;
      case Parameter::kActFpos:
        info.position = y.value_float;
        break;
      case Parameter::kActState:
        info.state_word = y.value_uint32;
        break;
      default:
        break;
    }
    ++p.step;
    p.sent_utime = -1;  // the next read goes out at the next Poll
    bool all = true;
    for (const Progress& q : progress_) all = all && q.step >= kSteps;
    if (all) {
      for (const ModuleInfo& m : info_) {
        if (!(m.limits.min_position < m.limits.max_position) || !(m.limits.max_velocity > 0) ||
            !(m.limits.max_acceleration > 0)) {
          char buf[200];
          std::snprintf(buf, sizeof buf,
                        "module %d reports unusable limits (position [%g, %g], velocity %g, "
                        "acceleration %g): configure the module first",
                        m.id, m.limits.min_position, m.limits.max_position, m.limits.max_velocity,
                        m.limits.max_acceleration);
          error_ = buf;
          status_ = Status::kFailed;
          return;
        }
      }
      status_ = Status::kDone;
    }
    return;
  }
  ++ignored_;
}

std::vector<int> Startup::unhomed() const {
  std::vector<int> ids;
  for (const ModuleInfo& m : info_) {
    if (!(m.state_word & m5::state::kHome)) ids.push_back(m.id);
  }
  return ids;
}

}  // namespace vsgrasp::arm_driver
