#include "controller/process_cycle.h"

#include <array>

namespace vsgrasp::controller_process {

using namespace controller_lcm;

bool StopRequested(const std::atomic<bool>& stop) {
  return stop.load(std::memory_order_relaxed) || runtime::StopRequested();
}

std::int64_t NextDeadline(std::int64_t deadline, std::int64_t now, std::int64_t period_us) {
  deadline += period_us;
  if (now - deadline > period_us) deadline = now + period_us - (now - deadline) % period_us;
  return deadline;
}

ProcessCycle::ProcessCycle(const ServoConfig& config, std::int64_t period_us,
                           const std::string& cycle_log, Inputs* inputs, Publisher* pub,
                           runtime::Clock* clock, runtime::HeartbeatPublisher* heartbeat)
    : period_us_(period_us),
      inputs_(inputs),
      pub_(pub),
      clock_(clock),
      heartbeat_(heartbeat),
      controller_(config),
      log_(cycle_log) {
  status_msg_.failure_reason.reserve(kReasonCapacity);
  status_msg_.phase_name.reserve(16);
}

bool ProcessCycle::Run(const CycleTiming& t, lcm::LCM* drain) {
  Times ms{};
  ms.start = MonoMs();
  if (drain != nullptr && runtime::DrainLcm(*drain) < 0) return false;
  ms.drained = MonoMs();
  ControllerInputs& in = inputs_->in;
  in.now_utime = clock_->NowUtime();
  const ControllerOutputs& out = controller_.Step(in);
  ms.stepped = MonoMs();
  in.task.fresh = false;
  if (in.detections.image_utime > 0 && in.detections.image_utime != traced_image_utime_) {
    traced_consumed_utime_ = in.now_utime;
    traced_image_utime_ = in.detections.image_utime;
  }
  PublishCommands(out, in.now_utime);
  ms.end = MonoMs();
  const std::int64_t end_utime = log_.enabled() ? runtime::WallUtime() : 0;
  Account(t, ms, end_utime, out, in.now_utime);
  return true;
}

void ProcessCycle::PublishCommands(const ControllerOutputs& out, std::int64_t now_utime) {
  BaseCommandToLcm(out.base, now_utime, seq_, &base_msg_);
  base_msg_.source_image_utime = traced_image_utime_;
  pub_->Publish(Publisher::kBase, base_msg_);
  ArmCommandToLcm(out.arm, now_utime, seq_, &arm_msg_);
  arm_msg_.source_image_utime = traced_image_utime_;
  pub_->Publish(Publisher::kArm, arm_msg_);
  if (out.gripper.active) {
    GripperCommandToLcm(out.gripper, now_utime, gripper_seq_++, &gripper_msg_);
    pub_->Publish(Publisher::kGripper, gripper_msg_);
  }
}

void ProcessCycle::Account(const CycleTiming& t, const Times& ms, std::int64_t end_utime,
                           const ControllerOutputs& out, std::int64_t now_utime) {
  const double compute_ms = ms.end - ms.start;
  // An overrun: this cycle finished after the next deadline was due:
  // started - D_n + compute > T, which for a timer cycle is lateness + compute
  // > T; an early cycle has D_{n+1} - start > T.
  const double from_deadline_ms = (t.started - t.deadline) * 1e-3;
  const bool overrun = from_deadline_ms + compute_ms > period_us_ * 1e-3;
  const bool past_own_deadline =
      t.trigger == Trigger::kDetection && from_deadline_ms + compute_ms > 0.0;
  parts_.Record(compute_ms, ms.drained - ms.start, ms.stepped - ms.drained, ms.end - ms.stepped,
                t.between_ms, t.lateness_ms, t.trigger, past_own_deadline);
  stats_.Record(compute_ms, t.lateness_ms, overrun, now_utime);
  const LoopStats::Summary summary = stats_.Summarize();
  ServoStatusToLcm(out.status, summary, now_utime, &status_msg_);
  status_msg_.detection_image_utime = traced_image_utime_;
  status_msg_.detection_consumed_utime = traced_consumed_utime_;
  pub_->Publish(Publisher::kStatus, status_msg_);
  heartbeat_->SetLoopStats(summary.rate_hz, summary.overruns);
  if (const vsgrasp_lcm::heartbeat_t* hb = heartbeat_->Due(now_utime))
    pub_->Publish(Publisher::kHeartbeat, *hb);
  ++seq_;
  log_.Record({t.period, t.deadline, t.scheduled, t.started, end_utime, traced_image_utime_,
               inputs_->detection_recv_utime, inputs_->detection_handled_utime, t.trigger,
               overrun});
}

void ProcessCycle::PublishStop(std::int64_t now_utime) {
  BaseCommandToLcm(BaseCommandOutput{BaseMode::kStop, 0.0, 0.0}, now_utime, seq_, &base_msg_);
  pub_->Publish(Publisher::kBase, base_msg_);
  std::array<ArmModuleCommandOutput, 3> zero{};
  ArmCommandToLcm(zero, now_utime, seq_, &arm_msg_);
  pub_->Publish(Publisher::kArm, arm_msg_);
  heartbeat_->SetState(vsgrasp_lcm::heartbeat_t::STATE_STOPPING);
  pub_->Publish(Publisher::kHeartbeat, *heartbeat_->Due(now_utime, true));
}

}  // namespace vsgrasp::controller_process
