#pragma once

// The client's side of the task protocol: how far one task got and how it
// ended, from the controller's SERVO_STATUS (lcmtypes/servo_status_t.lcm).
// vsgrasp-episode's judge and vsgrasp-task both decide "ended, and how" here,
// so they cannot disagree:
//
//   ended      the first status in PHASE_DONE or PHASE_FAILED (latched: a later
//              status does not reopen or change the ending)
//   succeeded  it ended in DONE
//   reason     FAILED: "controller FAILED: <failure_reason>" (or "controller
//              FAILED without a reason"); "" otherwise
//   highest    the furthest phase reached before the ending, FAILED excluded
//              (phases are ordered IDLE < SEARCH < ... < DONE)
//
// The caller passes only the statuses of the task it follows (task_id). A
// phase outside PHASE_IDLE..PHASE_FAILED is ignored. Pure logic; owns only its
// fields.

#include <cstdint>
#include <string>

#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp {

/// "IDLE", "SEARCH", ..., "DONE", "FAILED" for servo_status_t's PHASE_*; "UNKNOWN" else.
const char* ServoPhaseName(int phase);

/// True for PHASE_DONE and PHASE_FAILED: the controller's task has ended.
inline bool IsEndPhase(int phase) {
  return phase == vsgrasp_lcm::servo_status_t::PHASE_DONE ||
         phase == vsgrasp_lcm::servo_status_t::PHASE_FAILED;
}

class TaskProgress {
 public:
  /// Takes one status of the followed task. Returns true when this status
  /// ended it (the first DONE or FAILED), false otherwise.
  bool OnServoStatus(const vsgrasp_lcm::servo_status_t& status);

  bool seen() const { return seen_; }  // any valid status taken
  bool ended() const { return ended_; }
  bool succeeded() const { return ended_ && !failed_; }
  int last_phase() const { return last_phase_; }
  int highest_phase() const { return highest_phase_; }
  /// servo_status_t.failure_reason of the FAILED status, as sent ("" else).
  const std::string& failure_reason() const { return failure_reason_; }
  /// The failure for a person: "controller FAILED: ..." ("" unless FAILED).
  std::string Reason() const;

 private:
  bool seen_ = false;
  bool ended_ = false;
  bool failed_ = false;
  int last_phase_ = vsgrasp_lcm::servo_status_t::PHASE_IDLE;
  int highest_phase_ = vsgrasp_lcm::servo_status_t::PHASE_IDLE;
  std::string failure_reason_;
};

}  // namespace vsgrasp
