#include "tools/task/task_cancel.h"

#include <chrono>
#include <nlohmann/json.hpp>

#include "common/base/assert.h"
#include "common/runtime/runtime.h"
#include "common/task/task_progress.h"
#include "lcmtypes/channels.h"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp::task {

namespace {

using vsgrasp_lcm::servo_status_t;

bool Running(const servo_status_t& s) {
  return s.task_id != 0 && s.phase != servo_status_t::PHASE_IDLE && !IsEndPhase(s.phase);
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int CancelOutcome::ExitCode() const {
  return kind == Kind::kCancelled || kind == Kind::kNothingToCancel ? 0 : 1;
}

std::string CancelOutcome::Json() const {
  const char* names[] = {"cancelled", "unconfirmed", "nothing_to_cancel", "no_controller"};
  nlohmann::ordered_json j;
  j["outcome"] = names[static_cast<int>(kind)];
  j["task_id"] = task_id;
  j["final_phase"] =
      final_phase.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(final_phase);
  return j.dump();
}

TaskCanceller::TaskCanceller(lcm::LCM* lcm) : lcm_(lcm) {
  VSGRASP_DEMAND(lcm_ != nullptr);
  subscription_ = lcm_->subscribe(channels::kServoStatus, &TaskCanceller::OnStatus, this);
}

TaskCanceller::~TaskCanceller() {
  if (subscription_ != nullptr) lcm_->unsubscribe(subscription_);
}

void TaskCanceller::OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                             const servo_status_t* status) {
  seen_ = true;
  last_ = *status;
}

CancelOutcome TaskCanceller::Run(double wait_s) {
  CancelOutcome out;
  auto start = std::chrono::steady_clock::now();
  while (!seen_ && SecondsSince(start) < wait_s) runtime::HandleFor(*lcm_, 20);
  if (!seen_) return out;  // kNoController
  out.final_phase = ServoPhaseName(last_.phase);
  if (!Running(last_)) {
    out.kind = CancelOutcome::Kind::kNothingToCancel;
    return out;
  }
  out.task_id = last_.task_id;
  vsgrasp_lcm::task_request_t cancel{};
  cancel.utime = runtime::WallUtime();
  cancel.task_id = out.task_id;
  cancel.action = vsgrasp_lcm::task_request_t::ACTION_CANCEL;
  for (int i = 0; i < 3; ++i) lcm_->publish(channels::kTaskRequest, &cancel);
  out.kind = CancelOutcome::Kind::kUnconfirmed;
  start = std::chrono::steady_clock::now();
  while (SecondsSince(start) < wait_s) {
    runtime::HandleFor(*lcm_, 20);
    out.final_phase = ServoPhaseName(last_.phase);
    if (last_.phase == servo_status_t::PHASE_IDLE) {
      out.kind = CancelOutcome::Kind::kCancelled;
      break;
    }
  }
  return out;
}

}  // namespace vsgrasp::task
