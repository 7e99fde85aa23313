#pragma once

// The driver's start-up as a state machine fed with received frames and the time
// (docs/hardware.md §1, "Discovery"): for each configured module, in turn,
//   DEF_VERSION 0x1D   (it answers: the module exists)
//   ACT_FMINPOS 0x45, ACT_FMAXPOS 0x46, ACT_FMAXVEL 0x48, ACT_FMAXACC 0x4A (its limits)
//   ACT_FPOS 0x3C      (where it is: the first velocity step starts from there)
//   ACT_STATE 0x27     (homed? in error? halted?)
// one read outstanding per module, repeated every `retry_s` until answered. A module
// that has not answered everything within `timeout_s` of the start fails the whole
// start-up with a message naming its id and the read it did not answer. No motion
// frame is ever sent here: a module moves only once an ARM_COMMAND names it.
//
// Pure: no I/O, no clock read. The caller sends what Poll gives and feeds OnFrame
// every frame received (frames that are no reply to an outstanding read are
// ignored, counted in ignored_frames()).
//
// Ownership: a value; it owns its per-module progress.

#include <cstdint>
#include <string>
#include <vector>

#include "common/can/can_frame.h"
#include "drivers/arm/module_model.h"

namespace vsgrasp::arm_driver {

class Startup {
 public:
  enum class Status { kRunning, kDone, kFailed };

  Startup(std::vector<int> module_ids, double timeout_s, double retry_s);

  /// Appends the reads due at `now_utime` (the first call starts the clock).
  void Poll(int64_t now_utime, std::vector<CanFrame>* out);
  void OnFrame(const CanFrame& frame);

  Status status() const { return status_; }
  /// kFailed: "module 3 did not answer DEF_VERSION (0x1D) within 1 s: ...".
  const std::string& error() const { return error_; }
  /// kDone: what every module said, in configured order.
  const std::vector<ModuleInfo>& modules() const { return info_; }
  /// kDone: ids whose state word lacks HOME (they must be homed before they move).
  std::vector<int> unhomed() const;
  int64_t ignored_frames() const { return ignored_; }

 private:
  struct Progress {
    int step = 0;  // index into the read sequence
    int64_t sent_utime = -1;
  };
  std::vector<int> ids_;
  double timeout_s_, retry_s_;
  int64_t start_utime_ = -1;
  std::vector<Progress> progress_;
  std::vector<ModuleInfo> info_;
  Status status_ = Status::kRunning;
  std::string error_;
  int64_t ignored_ = 0;
};

}  // namespace vsgrasp::arm_driver
