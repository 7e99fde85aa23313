#include "tools/task/task_follower.h"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/base/assert.h"
#include "common/io/cli.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "vsgrasp_lcm/task_request_t.hpp"

namespace vsgrasp::task {

namespace {

bool IsLetter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool IsSerial(char c) { return (c >= '1' && c <= '9') || IsLetter(c); }

constexpr double kResendS = 0.5;

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void ParseObjectId(const std::string& text, FetchRequest* request) {
  if (text.size() != 3 || !IsLetter(text[0]) || !IsLetter(text[1]) || !IsSerial(text[2])) {
    throw cli::CliError("object '" + text +
                        "': expected NAME+SERIAL, two letters and a serial 1-9, A-Z or a-z "
                        "(e.g. Cu1)");
  }
  request->object_name = text.substr(0, 2);
  request->object_serial = text[2];
}

void ParseDeliverPose(const std::string& text, FetchRequest* request) {
  std::stringstream ss(text);
  std::string part;
  double v[3];
  for (int k = 0; k < 3; ++k) {
    if (!std::getline(ss, part, ','))
      throw cli::CliError("--deliver '" + text + "': expected X,Y,YAW (m, m, rad)");
    v[k] = cli::ParseFiniteDouble(part, "--deliver value " + std::to_string(k + 1));
  }
  if (std::getline(ss, part, ','))
    throw cli::CliError("--deliver '" + text + "': expected three numbers X,Y,YAW");
  request->deliver_x_m = v[0];
  request->deliver_y_m = v[1];
  request->deliver_yaw_rad = v[2];
}

const char* ToString(TaskOutcome::Kind kind) {
  switch (kind) {
    case TaskOutcome::Kind::kSuccess:
      return "success";
    case TaskOutcome::Kind::kFailure:
      return "failure";
    case TaskOutcome::Kind::kTimeout:
      return "timeout";
    case TaskOutcome::Kind::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

int TaskOutcome::ExitCode() const {
  switch (kind) {
    case Kind::kSuccess:
      return 0;
    case Kind::kFailure:
      return 1;
    case Kind::kTimeout:
      return 4;
    case Kind::kCancelled:
      return 130;
  }
  return 1;
}

std::string TaskOutcome::Json() const {
  nlohmann::ordered_json j;
  j["outcome"] = ToString(kind);
  j["object"] = object;
  j["serial"] = std::string(1, serial);
  j["failure_reason"] =
      failure_reason.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(failure_reason);
  j["elapsed_s"] = std::round(elapsed_s * 1000.0) / 1000.0;
  j["final_phase"] =
      final_phase.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(final_phase);
  j["task_id"] = task_id;
  j["acknowledged"] = acknowledged;
  return j.dump();
}

std::int64_t NewTaskId() { return runtime::WallUtime() / 1000; }

TaskFollower::TaskFollower(lcm::LCM* lcm, FetchRequest request, std::int64_t task_id)
    : lcm_(lcm), request_(std::move(request)), task_id_(task_id) {
  VSGRASP_DEMAND(lcm_ != nullptr && task_id_ > 0);
  subscription_ = lcm_->subscribe(channels::kServoStatus, &TaskFollower::OnStatus, this);
}

TaskFollower::~TaskFollower() {
  if (subscription_ != nullptr) lcm_->unsubscribe(subscription_);
}

void TaskFollower::OnStatus(const lcm::ReceiveBuffer*, const std::string&,
                            const vsgrasp_lcm::servo_status_t* status) {
  if (status->task_id != task_id_) return;  // another task's, or the idle controller's
  acknowledged_ = true;
  progress_.OnServoStatus(*status);
}

void TaskFollower::PublishTask(std::int8_t action) {
  vsgrasp_lcm::task_request_t task{};
  task.utime = runtime::WallUtime();
  task.task_id = task_id_;
  task.action = action;
  task.object_name = request_.object_name;
  task.object_serial = static_cast<std::int8_t>(request_.object_serial);
  task.deliver_x_m = request_.deliver_x_m;
  task.deliver_y_m = request_.deliver_y_m;
  task.deliver_yaw_rad = request_.deliver_yaw_rad;
  lcm_->publish(channels::kTaskRequest, &task);
}

TaskOutcome TaskFollower::Run(const std::function<bool()>& cancel_requested) {
  const auto start = std::chrono::steady_clock::now();
  PublishTask(vsgrasp_lcm::task_request_t::ACTION_FETCH);
  double last_sent_s = 0;
  TaskOutcome out;
  out.task_id = task_id_;
  out.object = request_.object_name;
  out.serial = request_.object_serial;
  while (true) {
    runtime::HandleFor(*lcm_, 20);
    const double now_s = SecondsSince(start);
    if (progress_.ended()) {
      out.kind = progress_.succeeded() ? TaskOutcome::Kind::kSuccess : TaskOutcome::Kind::kFailure;
      out.failure_reason = progress_.Reason();
      break;
    }
    const bool cancel = cancel_requested && cancel_requested();
    const bool timed_out = now_s >= request_.timeout_s;
    if (cancel || timed_out) {
      // Three copies: CANCEL is idempotent for the controller, and one lost
      // datagram must not leave the robot working.
      for (int i = 0; i < 3; ++i) PublishTask(vsgrasp_lcm::task_request_t::ACTION_CANCEL);
      out.kind = cancel ? TaskOutcome::Kind::kCancelled : TaskOutcome::Kind::kTimeout;
      if (cancel) {
        out.failure_reason = "cancelled by the user (CANCEL sent)";
      } else if (!acknowledged_) {
        out.failure_reason =
            "no SERVO_STATUS for the task within the timeout (is "
            "vsgrasp-controller running on this LCM URL?); CANCEL sent";
      } else {
        char text[160];
        std::snprintf(text, sizeof text, "timeout after %g s in phase %s; CANCEL sent",
                      request_.timeout_s, ServoPhaseName(progress_.last_phase()));
        out.failure_reason = text;
      }
      break;
    }
    if (!acknowledged_ && now_s - last_sent_s >= kResendS) {
      PublishTask(vsgrasp_lcm::task_request_t::ACTION_FETCH);
      last_sent_s = now_s;
    }
  }
  out.elapsed_s = SecondsSince(start);
  out.acknowledged = acknowledged_;
  if (progress_.seen()) out.final_phase = ServoPhaseName(progress_.last_phase());
  return out;
}

}  // namespace vsgrasp::task
