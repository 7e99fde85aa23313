#pragma once

// The arithmetic behind vsgrasp-latency (tools/latency/README.md): percentiles
// of latency samples, the join of one camera image's trace through the pipeline
// by its capture time, and per-cycle upper bounds of the controller's compute
// time recovered from the sliding-window maxima it publishes on SERVO_STATUS.
// No I/O: the CLI feeds it what it hears on LCM.
//
// Times are protocol utimes (microseconds, CLOCK_REALTIME); results are in ms.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vsgrasp::latency {

/// Percentiles of a set of samples, ms. `n` counts the finite samples used.
struct Percentiles {
  std::int64_t n = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, p999_ms = 0, max_ms = 0;
};

/// The nearest-rank percentile: element ceil(p n) - 1 of the sorted samples (the
/// definition the controller's LoopStats uses, so figures compare). `sorted`
/// must be sorted ascending and not empty; p in (0, 1].
double NearestRank(const std::vector<double>& sorted, double p);

/// Percentiles of `samples_ms`, ignoring non-finite values; nullopt when no
/// finite sample is left (the caller reports "no data", never a NaN).
std::optional<Percentiles> Summarize(std::vector<double> samples_ms);

/// Everything known about one camera image on its way through the pipeline.
/// -1: not seen (yet).
struct ImageTrace {
  std::int64_t capture_utime = -1;        // image_t.utime
  std::int64_t seq = -1;                  // image_t.seq
  std::int64_t image_rx_utime = -1;       // the harness got the image
  std::int64_t image_recv_utime = -1;     //   LCM's receive stamp of it (ReceiveBuffer::recv_utime)
  std::int64_t perception_rx_utime = -1;  // mark_detections_t.receive_utime
  std::int64_t detection_pub_utime = -1;  // mark_detections_t.utime
  std::int64_t detection_rx_utime = -1;   // the harness got the detections
  std::int64_t consumed_utime = -1;       // servo_status_t.detection_consumed_utime
  std::int64_t command_utime = -1;        // first base_command_t with this source: its utime
  std::int64_t command_pub_utime =
      -1;                           //   and when it was published (CommandTrace::PublishedUtime)
  std::int64_t applied_utime = -1;  // the simulator applied that very command
  // The simulator's --frame-log (wall times of its rendering and publication).
  std::int64_t render_start_utime = -1, render_end_utime = -1;
  std::int64_t publish_start_utime = -1, publish_end_utime = -1;
};

/// One command as heard on BASE_COMMAND.
struct CommandTrace {
  std::int64_t utime = -1;  // stamped by the controller after its drain, before its step
  std::int64_t seq = -1;    // the controller's cycle: its counter is seq + 1
  std::int64_t source_image_utime = 0;
  std::int64_t rx_utime = -1;         // the harness's handler got it
  std::int64_t recv_utime = -1;       // LCM's receive stamp (ReceiveBuffer::recv_utime)
  std::int64_t cycle_end_utime = -1;  // utime + that cycle's compute bound (SetComputeBounds)
  std::int64_t applied_utime = -1;    // from base_status_t, when it names this command
  /// When it was published, from above: the earliest of the times known to
  /// come after its publication (the cycle's end, LCM's stamp, the harness's
  /// receipt) -- -1 when none is known.
  std::int64_t PublishedUtime() const;
};

/// Stage names, in pipeline order (the keys of StageSamples and of the JSON).
inline constexpr char kCaptureToPerceptionRx[] = "capture_to_perception_rx";
inline constexpr char kPerceptionDetect[] = "perception_rx_to_detection_published";
inline constexpr char kDetectionToController[] = "detection_published_to_controller";
inline constexpr char kControllerToCommand[] = "controller_to_command_published";
inline constexpr char kCommandToApplied[] = "command_published_to_applied";
// Side measurements.
inline constexpr char kCaptureToImageOnBus[] = "capture_to_image_on_bus";
// From the image's delivery (LCM's receive stamp of its last datagram at the
// harness) to the command: the stack's own share, without render and transfer.
inline constexpr char kImageDeliveredToCommand[] = "image_delivered_to_command_published";
inline constexpr char kDetectionTransport[] = "transport_detections";
// From the simulator's frame log: its loop's delay before rendering a due frame
// (the capture stamp is the tick's scheduled time), the render itself, the
// publish call (15 datagrams of the 921,659-byte message), and the image's
// transport: the publish call's start to perception's handler (after LCM's
// decode), user space to user space like the floor.
inline constexpr char kCaptureToRenderStart[] = "sim_capture_to_render_start";
inline constexpr char kRender[] = "sim_render";
inline constexpr char kImagePublish[] = "sim_image_publish_call";
inline constexpr char kImageTransport[] = "transport_image";
inline constexpr char kCommandTransport[] = "transport_command";
// End to end.
inline constexpr char kCaptureToCommand[] = "capture_to_command_published";
inline constexpr char kCaptureToApplied[] = "capture_to_command_applied";

/// Joins the tracing fields of the protocol (lcmtypes/README.md, "Tracing") by
/// the image's capture time. Messages may arrive in any order; an event for an
/// image the joiner has not seen is kept (the image may come later or have
/// been lost to the harness). "Command published" is CommandTrace::PublishedUtime
/// of the first BASE_COMMAND naming the image: an upper bound, never the
/// command's own utime (stamped before the controller's step, it would flatter
/// the figure).
class TraceJoiner {
 public:
  void OnImage(std::int64_t capture_utime, std::int64_t seq, std::int64_t rx_utime,
               std::int64_t recv_utime = -1);
  /// One line of the simulator's --frame-log.
  void OnSimFrame(std::int64_t capture_utime, std::int64_t seq, std::int64_t render_start_utime,
                  std::int64_t render_end_utime, std::int64_t publish_start_utime,
                  std::int64_t publish_end_utime);
  void OnDetections(std::int64_t image_utime, std::int64_t image_seq, std::int64_t receive_utime,
                    std::int64_t publish_utime, std::int64_t rx_utime);
  void OnServoStatus(std::int64_t detection_image_utime, std::int64_t consumed_utime);
  void OnCommand(std::int64_t utime, std::int64_t seq, std::int64_t source_image_utime,
                 std::int64_t rx_utime, std::int64_t recv_utime = -1);
  /// The controller's per-cycle compute bounds (cycle -> ms, CycleBoundsFromWindows):
  /// a command of cycle c was published by its utime plus that bound.
  void SetComputeBounds(const std::map<std::int64_t, double>& bound_ms_by_cycle);
  /// base_status_t's trace of the last command it obeyed.
  void OnBaseStatus(std::int64_t last_command_utime, std::int64_t applied_utime,
                    std::int64_t source_image_utime);

  /// Only images captured in [from, to] count in the results (warm-up and
  /// shut-down are left out); commands likewise by their utime.
  void SetWindow(std::int64_t from_utime, std::int64_t to_utime);

  /// Samples per stage name (ms), computed from the traces inside the window.
  std::map<std::string, std::vector<double>> StageSamples() const;

  /// Traces inside the window, by capture time.
  std::vector<ImageTrace> Images() const;
  std::vector<CommandTrace> Commands() const;

 private:
  ImageTrace& Image(std::int64_t capture_utime);
  bool InWindow(std::int64_t utime) const { return utime >= from_ && utime <= to_; }

  std::map<std::int64_t, ImageTrace> images_;      // by capture utime
  std::map<std::int64_t, CommandTrace> commands_;  // by command utime
  std::int64_t from_ = INT64_MIN, to_ = INT64_MAX;
};

/// The controller publishes, every cycle, the largest and the second largest
/// (its "p99" of 128) of its last `window` cycles' compute times (servo_status_t
/// compute_ms_max and compute_ms_p99 over LoopStats' window, with its cycle
/// counter). From those this recovers an upper bound for every cycle c: the
/// least, over the windows that contain c, of the window's largest value -- or
/// of its second largest, when the window's largest is known to be another
/// cycle (it entered as a strict new maximum and has not left). Exact for a
/// cycle that was a window's largest (a spike), and a spike does not raise its
/// neighbours' bounds, so percentiles of the bounds bound the true percentiles
/// from above, closely. `cycles`, `max_ms` and `second_ms` are parallel (one
/// entry per message, gaps allowed; second_ms may be empty: maxima only).
/// Returns (cycle, bound) from the first message's cycle to the last, leaving
/// out cycles no received window covers.
struct CycleBound {
  std::int64_t cycle;
  double bound_ms;
};
std::vector<CycleBound> CycleBoundsFromWindows(const std::vector<std::int64_t>& cycles,
                                               const std::vector<double>& max_ms,
                                               const std::vector<double>& second_ms, int window);

/// The image-sized floor's own ports (README, "The floor"): `bus_url` with its
/// port + `port_offset`, same group and options (a udpm URL without a port has
/// LCM's 7667). The ping travels on the bus's port + 1, the pong on + 2, so each
/// datagram of either reaches exactly one full receiver, as an image reaches
/// only perception on the bus, where every other socket filters it out. Other
/// providers (memq://) are returned as they are: one bus.
std::string FloorUrl(const std::string& bus_url, int port_offset);

}  // namespace vsgrasp::latency
