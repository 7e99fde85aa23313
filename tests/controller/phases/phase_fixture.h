#pragma once

// A shared context and the phase objects on their own, without
// ServoController: a phase is entered and stepped with hand-made inputs.

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

#include "controller/controller_context.h"
#include "controller/driver_bits.h"
#include "controller/phases/phases.h"

namespace vsgrasp {

class PhaseTest : public ::testing::Test {
 protected:
  PhaseTest() { Rebuild(); }

  /// After changing config_.
  void Rebuild() {
    solver_ = std::make_unique<HomographyLookAndMove>(config_.look_and_move);
    ctx_ = std::make_unique<ControllerContext>(config_, solver_.get());
    phases_ = std::make_unique<Phases>(config_);
    ctx_->task.active = true;
    ctx_->task.name[0] = 'C';
    ctx_->task.name[1] = 'u';
    ctx_->task.serial = '1';
    // A robot at rest and ready: modules homed, gripper homed, base enabled.
    in_ = std::make_unique<ControllerInputs>();
    in_->base.utime = 0;
    in_->base.motors_enabled = true;
    in_->arm.utime = 0;
    for (auto& m : in_->arm.modules) {
      m.present = true;
      m.state = kModuleStateHome;
    }
    in_->gripper.utime = 0;
    in_->gripper.state = kModuleStateHome;
  }

  /// One cycle of the current phase at time t (s), as ServoController steps it.
  void StepAt(double t_s) {
    in_->now_utime = static_cast<std::int64_t>(t_s * 1e6);
    ctx_->clock.now_utime = in_->now_utime;
    ctx_->commands.BeginCycle();
    switch (ctx_->clock.phase) {
      case Phase::kSearch:
        phases_->search.Step(*ctx_, *phases_, *in_);
        break;
      case Phase::kApproach:
        phases_->approach.Step(*ctx_, *phases_, *in_);
        break;
      case Phase::kLook:
        phases_->look.Step(*ctx_, *phases_, *in_);
        break;
      case Phase::kMove:
        phases_->move.Step(*ctx_, *phases_, *in_);
        break;
      case Phase::kGrasp:
        phases_->grasp.Step(*ctx_, *phases_, *in_);
        break;
      case Phase::kLift:
        phases_->lift.Step(*ctx_, *phases_, *in_);
        break;
      case Phase::kDeliver:
        phases_->deliver.Step(*ctx_, *phases_, *in_);
        break;
      default:
        break;
    }
  }

  void SetArm(const Eigen::Vector3d& q_rad) {
    for (int i = 0; i < 3; ++i) in_->arm.modules[i].position_rad = q_rad[i];
  }

  ServoConfig config_;
  std::unique_ptr<HomographyLookAndMove> solver_;
  std::unique_ptr<ControllerContext> ctx_;
  std::unique_ptr<Phases> phases_;
  std::unique_ptr<ControllerInputs> in_;
};

}  // namespace vsgrasp
