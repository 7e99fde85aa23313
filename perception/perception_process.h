#pragma once

// The vsgrasp-perception process loop: MarkDetector (mark_detector.h) on every
// CAMERA_IMAGE it processes, its marks published on MARK_DETECTIONS, as a class
// so that tests run it in process on LCM's memq://; perception_main.cc only
// parses the command line into PerceptionProcessOptions.
//
//  - Always the newest frame: frames that arrive while one waits or is being
//    processed replace it, and the skipped ones are counted in
//    mark_detections_t.frames_skipped (a queue would only add latency).
//  - A well-formed RGB8 or BGR8 frame is read where it lies in LCM's receive
//    buffer and converted to BGR in one pass; anything else is decoded the
//    usual way and converted, or rejected with its reason.
//  - Malformed images (wrong size, bad stride, unknown format) and camera infos
//    are logged (rate-limited), counted in the heartbeat's errors and skipped.
//  - Intrinsics: CAMERA_INFO when it arrives, else options.camera; with
//    neither, frames are skipped with an error (and the heartbeat DEGRADED)
//    rather than normalized with a guess.
//  - The simulated clock (sim_clock): a frame is processed once a SIM_CLOCK
//    tick later than the one it arrived with has been handled, and each tick
//    is acknowledged as "PERCEPTION" after every frame received before it, so
//    a --fast simulation is reproducible (simulator/README.md,
//    "Reproducibility"). On the wall clock, at once.
//  - HEARTBEAT_PERCEPTION at 5 Hz with the frames processed per second over
//    the last second (wall time).

#include <atomic>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <optional>

#include "common/io/camera_file.h"
#include "common/mark/registry.h"
#include "common/runtime/realtime.h"
#include "perception/mark_detector.h"

namespace vsgrasp {

struct PerceptionProcessOptions {
  /// Intrinsics until CAMERA_INFO arrives; nullopt: none until then.
  std::optional<CameraModel> camera;
  /// AprilTag id -> payload, for tag36h11 marks; nullopt: none.
  std::optional<TagRegistry> registry;
  /// The detector's settings (cache_codes false: decode every frame's codes
  /// afresh). detector.code.registry is the process's own (`registry`).
  MarkDetectorConfig detector;
  /// SIM_CLOCK instead of the wall clock, its ticks acknowledged.
  bool sim_clock = false;
  /// SCHED_FIFO priority for every thread of the process, those started later
  /// included (LCM's receive thread, which copies each 921 KB image in), with
  /// memory locked as touched; 0: normal scheduling. vsgrasp-perception's
  /// default is 30 on the wall clock: a frame is 1-5 ms of work every 33 ms,
  /// which at normal priority waited for whatever else ran.
  int rt_priority = 0;
};

/// What a run did.
struct PerceptionRunSummary {
  int exit_code = 0;                  ///< 0; 1 when LCM failed
  std::int64_t frames_published = 0;  ///< MARK_DETECTIONS sent
  std::int64_t frames_skipped = 0;    ///< replaced by a newer frame unprocessed
  std::int64_t errors = 0;            ///< malformed inputs, frames without intrinsics
};

class PerceptionProcess {
 public:
  /// Takes the real-time scheduling (options.rt_priority), printing a one-line
  /// warning for what is refused, and subscribes on `lcm` (borrowed; outlives
  /// this) to CAMERA_IMAGE, CAMERA_INFO and, on the simulated clock, SIM_CLOCK.
  PerceptionProcess(const PerceptionProcessOptions& options, lcm::LCM* lcm);
  ~PerceptionProcess();
  PerceptionProcess(const PerceptionProcess&) = delete;
  PerceptionProcess& operator=(const PerceptionProcess&) = delete;

  /// Runs until Stop(), runtime::StopRequested() (SIGINT, SIGTERM) or an LCM
  /// failure; sends a STOPPING heartbeat at the end.
  PerceptionRunSummary Run();

  /// Ends Run from any thread (or a signal handler: one atomic store) within
  /// 20 ms plus the frame in progress.
  void Stop();

  const runtime::RealtimeStatus& realtime() const;

  /// The channels subscribed to: vsgrasp-perception asks the kernel to drop
  /// the bus's other one-datagram messages (runtime::FilterUdpmReceive).
  static std::vector<std::string> SubscribedChannels();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vsgrasp
