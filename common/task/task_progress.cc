#include "common/task/task_progress.h"

namespace vsgrasp {

namespace {

using vsgrasp_lcm::servo_status_t;

constexpr const char* kPhaseNames[] = {"IDLE",  "SEARCH", "APPROACH", "LOOK", "MOVE",
                                       "GRASP", "LIFT",   "DELIVER",  "DONE", "FAILED"};
static_assert(sizeof kPhaseNames / sizeof kPhaseNames[0] == servo_status_t::PHASE_FAILED + 1,
              "one name per PHASE_*");

}  // namespace

const char* ServoPhaseName(int phase) {
  if (phase < servo_status_t::PHASE_IDLE || phase > servo_status_t::PHASE_FAILED) {
    return "UNKNOWN";
  }
  return kPhaseNames[phase];
}

bool TaskProgress::OnServoStatus(const servo_status_t& status) {
  const int phase = status.phase;
  if (phase < servo_status_t::PHASE_IDLE || phase > servo_status_t::PHASE_FAILED) return false;
  seen_ = true;
  if (ended_) return false;  // the ending stands
  last_phase_ = phase;
  if (phase != servo_status_t::PHASE_FAILED && phase > highest_phase_) highest_phase_ = phase;
  if (!IsEndPhase(phase)) return false;
  ended_ = true;
  failed_ = phase == servo_status_t::PHASE_FAILED;
  if (failed_) failure_reason_ = status.failure_reason;
  return true;
}

std::string TaskProgress::Reason() const {
  if (!failed_) return "";
  return failure_reason_.empty() ? "controller FAILED without a reason"
                                 : "controller FAILED: " + failure_reason_;
}

}  // namespace vsgrasp
