#include "perception/perception_process.h"

#include <lcm/lcm_coretypes.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/base/assert.h"
#include "common/io/image_message.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"
#include "perception/detection_message.h"
#include "vsgrasp_lcm/camera_info_t.hpp"
#include "vsgrasp_lcm/image_t.hpp"
#include "vsgrasp_lcm/mark_detections_t.hpp"

namespace vsgrasp {
namespace {

// The fields of an encoded image_t read where they lie, the pixels left in
// LCM's receive buffer. LCM's wire format: the type's 8-byte fingerprint, then
// the fields in declaration order, big-endian, a string as an int32 length
// counting its NUL and the bytes; `data` is the last field, so it ends the
// message. lcm-gen's decode would copy the 921,600 pixels into a vector first.
struct ImageView {
  int64_t utime = 0, seq = 0;
  int32_t width = 0, height = 0, stride = 0, size = 0;
  int8_t pixel_format = 0;
  const uint8_t* data = nullptr;
};

// False when the bytes are not a whole image_t (wrong fingerprint, short, or
// data not ending the message): the caller then decodes the usual way and
// reports what is wrong.
bool ViewImage(const void* buf, size_t bytes, ImageView* v) {
  if (bytes > static_cast<size_t>(INT32_MAX)) return false;
  const int n = static_cast<int>(bytes);
  int pos = 0;
  auto take = [&](int len) {
    if (len < 0) return false;
    pos += len;
    return true;
  };
  int64_t hash = 0;
  if (!take(__int64_t_decode_array(buf, pos, n - pos, &hash, 1)) ||
      hash != vsgrasp_lcm::image_t::getHash())
    return false;
  if (!take(__int64_t_decode_array(buf, pos, n - pos, &v->utime, 1))) return false;
  if (!take(__int64_t_decode_array(buf, pos, n - pos, &v->seq, 1))) return false;
  int32_t id_len = 0;  // camera_id, skipped
  if (!take(__int32_t_decode_array(buf, pos, n - pos, &id_len, 1)) || id_len < 1 ||
      id_len > n - pos)
    return false;
  pos += id_len;
  if (!take(__int32_t_decode_array(buf, pos, n - pos, &v->width, 1))) return false;
  if (!take(__int32_t_decode_array(buf, pos, n - pos, &v->height, 1))) return false;
  if (!take(__int32_t_decode_array(buf, pos, n - pos, &v->stride, 1))) return false;
  if (!take(__int8_t_decode_array(buf, pos, n - pos, &v->pixel_format, 1))) return false;
  if (!take(__int32_t_decode_array(buf, pos, n - pos, &v->size, 1))) return false;
  if (v->size < 0 || v->size != n - pos) return false;
  v->data = static_cast<const uint8_t*>(buf) + pos;
  return true;
}

// At start-up: ViewImage reads what lcm-gen's encoder wrote.
void CheckImageView() {
  vsgrasp_lcm::image_t msg{};
  msg.utime = 0x0123456789abcdefLL;
  msg.seq = 0x7edcba9876543210LL;
  msg.camera_id = "check";
  msg.width = 2;
  msg.height = 1;
  msg.stride = 6;
  msg.pixel_format = vsgrasp_lcm::image_t::FORMAT_RGB8;
  msg.data = {1, 2, 3, 4, 5, 6};
  msg.size = 6;
  std::vector<uint8_t> bytes(static_cast<size_t>(msg.getEncodedSize()));
  VSGRASP_DEMAND(msg.encode(bytes.data(), 0, static_cast<int>(bytes.size())) ==
                 static_cast<int>(bytes.size()));
  ImageView v;
  VSGRASP_DEMAND(ViewImage(bytes.data(), bytes.size(), &v));
  VSGRASP_DEMAND(v.utime == msg.utime && v.seq == msg.seq && v.width == 2 && v.height == 1 &&
                 v.stride == 6 && v.pixel_format == msg.pixel_format && v.size == 6 &&
                 v.data[0] == 1 && v.data[5] == 6);
}

// Logs the first few occurrences of a kind of error, then every 100th.
class RateLimitedLog {
 public:
  void Error(const std::string& text) {
    ++count_;
    if (count_ <= 5 || count_ % 100 == 0) {
      std::fprintf(stderr, "vsgrasp-perception: error: %s (%lld so far)\n", text.c_str(), count_);
    }
  }

 private:
  long long count_ = 0;
};

}  // namespace

// The real-time scheduling first, so that LCM's receive thread, created at the
// first subscription, inherits it.
struct PerceptionProcess::Impl {
  Impl(const PerceptionProcessOptions& options, lcm::LCM* lcm)
      : realtime(TakeRealtime(options.rt_priority)),
        lcm_(lcm),
        clock_(lcm, options.sim_clock, "PERCEPTION"),
        heartbeat_(lcm, "PERCEPTION"),
        config_(options.detector),
        registry_(options.registry),
        camera_(options.camera) {
    config_.code.registry = registry_ ? &*registry_ : nullptr;
    CheckImageView();
    if (camera_) RebuildDetector();
    lcm_->subscribe(channels::kCameraImage, &Impl::OnImage, this);
    lcm_->subscribe(channels::kCameraInfo, &Impl::OnInfo, this);
  }

  // SCHED_FIFO `priority` for every thread (the main thread, OpenBLAS's pool,
  // which its library constructor starts before main) and, through
  // inheritance, every thread created afterwards; memory locked as it is
  // touched (MCL_ONFAULT: the libraries' pages never read stay unloaded). One
  // line on stderr for each refusal.
  static runtime::RealtimeStatus TakeRealtime(int priority) {
    runtime::RealtimeRequest request;
    request.priority = priority;
    request.threads = runtime::ThreadScope::kProcess;
    request.memory = runtime::MemoryLock::kOnFault;
    return runtime::EnterRealtimeOrWarn(request, "vsgrasp-perception");
  }

  bool StopRequested() const {
    return stop.load(std::memory_order_relaxed) || runtime::StopRequested();
  }

  PerceptionRunSummary Run() {
    PerceptionRunSummary result;
    heartbeat_.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
    int64_t window_start = runtime::WallUtime();
    int frames_in_window = 0;
    double rate_hz = 0;
    while (!StopRequested()) {
      if (runtime::HandleFor(*lcm_, 20) < 0) {
        std::fprintf(stderr, "vsgrasp-perception: error: LCM failed; stopping\n");
        result.exit_code = 1;
        Summarize(&result);
        return result;
      }
      // On the simulated clock a frame is processed once the tick it came with
      // (SIM_CLOCK N follows frame N) has been handled, never before: its
      // detections are then sent after SIM_CLOCK N by causality and reach the
      // controller on the same side of its cycle on every run (simulator/README.md,
      // "Reproducibility"). On the wall clock, at once.
      if (has_pending_ && (!clock_.is_sim() || clock_.tick() > pending_tick_)) {
        Process();
        ++frames_in_window;
      }
      clock_.Acknowledge();  // after every frame received before the newest tick
      const int64_t wall = runtime::WallUtime();
      if (wall - window_start >= 1000000) {
        rate_hz = frames_in_window * 1e6 / static_cast<double>(wall - window_start);
        frames_in_window = 0;
        window_start = wall;
      }
      heartbeat_.SetLoopStats(rate_hz, 0);
      const int64_t now = clock_.is_sim() ? clock_.NowUtime() : wall;
      if (now >= 0) heartbeat_.Tick(now);
    }
    heartbeat_.SetState(vsgrasp_lcm::heartbeat_t::STATE_STOPPING);
    heartbeat_.Tick(
        clock_.is_sim() ? std::max<int64_t>(clock_.NowUtime(), 0) : runtime::WallUtime(), true);
    Summarize(&result);
    return result;
  }

  void Summarize(PerceptionRunSummary* s) const {
    s->frames_published = published_;
    s->frames_skipped = skipped_total_;
    s->errors = heartbeat_.errors();
  }

  const runtime::RealtimeStatus realtime;
  std::atomic<bool> stop{false};
  bool ran = false;

  int64_t Now() const { return clock_.is_sim() ? clock_.NowUtime() : runtime::WallUtime(); }

  void RebuildDetector() {
    config_.ring.K = camera_->K;
    detector_ = std::make_unique<MarkDetector>(config_);
  }

  // Raw. A well-formed RGB8 or BGR8 frame (every camera of the project sends
  // one) is read in place (ViewImage) and converted to BGR straight from LCM's
  // receive buffer into bgr_, one pass over the pixels; decoding it into an
  // image_t would copy the 921,600 bytes once more. Anything else is decoded
  // into pending_ and converted, or rejected with its reason, by
  // FromImageMessage in Process. Received at the handler's start: where a
  // transport ends, as for the latency harness's floor (tools/latency/README.md);
  // the conversion counts as perception's work.
  void OnImage(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    const int64_t receive_utime = Now();
    if (has_pending_) {  // the older frame is dropped unprocessed
      ++skipped_;
      ++skipped_total_;
    }
    has_pending_ = false;
    ImageView v;
    if (ViewImage(rbuf->data, rbuf->data_size, &v) && ConvertInPlace(v)) {
      pending_.utime = v.utime;
      pending_.seq = v.seq;
      pending_converted_ = true;
    } else if (pending_.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) < 0) {
      image_log_.Error("undecodable CAMERA_IMAGE (" + std::to_string(rbuf->data_size) +
                       " bytes) ignored");
      heartbeat_.CountError();
      return;
    } else {
      pending_converted_ = false;
    }
    has_pending_ = true;
    pending_tick_ = clock_.tick();
    receive_utime_ = receive_utime;
  }

  // bgr_ from a view whose rows FromImageMessage would accept as they are (the
  // same checks); false leaves the frame to it.
  bool ConvertInPlace(const ImageView& v) {
    using M = vsgrasp_lcm::image_t;
    if (v.pixel_format != M::FORMAT_RGB8 && v.pixel_format != M::FORMAT_BGR8) return false;
    if (v.width <= 0 || v.height <= 0 || v.width > kMaxImageSide || v.height > kMaxImageSide)
      return false;
    const int64_t row_bytes = static_cast<int64_t>(v.width) * 3;
    if (v.stride < row_bytes ||
        v.size < static_cast<int64_t>(v.stride) * (v.height - 1) + row_bytes)
      return false;
    const cv::Mat view(v.height, v.width, CV_8UC3, const_cast<uint8_t*>(v.data),
                       static_cast<size_t>(v.stride));
    if (v.pixel_format == M::FORMAT_RGB8) {
      cv::cvtColor(view, bgr_, cv::COLOR_RGB2BGR);
    } else {
      view.copyTo(bgr_);
    }
    return true;
  }

  void OnInfo(const lcm::ReceiveBuffer*, const std::string&,
              const vsgrasp_lcm::camera_info_t* msg) {
    CameraModel c;
    c.width = msg->width;
    c.height = msg->height;
    for (int i = 0; i < 9; ++i) c.K(i / 3, i % 3) = msg->K[i];
    const bool valid = c.width > 0 && c.height > 0 && std::isfinite(c.K(0, 0)) &&
                       std::isfinite(c.K(1, 1)) && std::isfinite(c.K(0, 2)) &&
                       std::isfinite(c.K(1, 2)) && c.K(0, 0) > 0 && c.K(1, 1) > 0;
    if (!valid) {
      info_log_.Error("malformed CAMERA_INFO ignored");
      heartbeat_.CountError();
      return;
    }
    if (camera_ && camera_->width == c.width && camera_->height == c.height &&
        cv::norm(cv::Mat(camera_->K), cv::Mat(c.K)) == 0) {
      return;  // unchanged
    }
    camera_ = c;
    RebuildDetector();
  }

  void Process() {
    has_pending_ = false;
    if (!camera_) {
      image_log_.Error("no intrinsics yet (no CAMERA_INFO and no --camera): frame skipped");
      heartbeat_.SetState(vsgrasp_lcm::heartbeat_t::STATE_DEGRADED, "waiting for intrinsics");
      heartbeat_.CountError();
      return;
    }
    std::string error;
    if (!pending_converted_ && !FromImageMessage(pending_, &bgr_, &error)) {
      image_log_.Error("malformed image (seq " + std::to_string(pending_.seq) + "): " + error);
      heartbeat_.CountError();
      return;
    }
    if (bgr_.cols != camera_->width || bgr_.rows != camera_->height) {
      image_log_.Error("image is " + std::to_string(bgr_.cols) + "x" + std::to_string(bgr_.rows) +
                       " but the intrinsics are for " + std::to_string(camera_->width) + "x" +
                       std::to_string(camera_->height));
      heartbeat_.CountError();
      return;
    }
    heartbeat_.SetState(vsgrasp_lcm::heartbeat_t::STATE_RUNNING);
    const int64_t start = runtime::WallUtime();
    if (detector_->Detect(bgr_, &marks_) != MarkDetectStatus::kOk) marks_.clear();
    const int64_t end = runtime::WallUtime();
    FillDetectionsMessage(marks_, &out_);
    out_.image_utime = pending_.utime;
    out_.image_seq = pending_.seq;
    out_.width = bgr_.cols;
    out_.height = bgr_.rows;
    out_.receive_utime = receive_utime_;
    out_.process_ms = (end - start) / 1000.0;
    out_.frames_skipped = skipped_;
    skipped_ = 0;
    out_.utime = Now();
    lcm_->publish(channels::kMarkDetections, &out_);
    ++published_;
  }

  lcm::LCM* lcm_;
  runtime::Clock clock_;
  runtime::HeartbeatPublisher heartbeat_;
  MarkDetectorConfig config_;
  const std::optional<TagRegistry> registry_;
  std::optional<CameraModel> camera_;
  std::unique_ptr<MarkDetector> detector_;

  vsgrasp_lcm::image_t pending_{};
  bool has_pending_ = false;
  bool pending_converted_ =
      false;  // bgr_ holds the pending frame already (OnImage); pending_ only its header
  int64_t pending_tick_ = -1;  // the newest SIM_CLOCK tick when the frame arrived
  int64_t receive_utime_ = 0;
  int32_t skipped_ = 0;  // since the last detections sent
  int64_t skipped_total_ = 0, published_ = 0;
  cv::Mat bgr_;
  std::vector<MarkDetection> marks_;
  vsgrasp_lcm::mark_detections_t out_{};
  RateLimitedLog image_log_, info_log_;
};

PerceptionProcess::PerceptionProcess(const PerceptionProcessOptions& options, lcm::LCM* lcm)
    : impl_(std::make_unique<Impl>(options, lcm)) {}

PerceptionProcess::~PerceptionProcess() = default;

PerceptionRunSummary PerceptionProcess::Run() {
  VSGRASP_DEMAND(!impl_->ran);
  impl_->ran = true;
  return impl_->Run();
}

void PerceptionProcess::Stop() { impl_->stop.store(true, std::memory_order_relaxed); }

const runtime::RealtimeStatus& PerceptionProcess::realtime() const { return impl_->realtime; }

std::vector<std::string> PerceptionProcess::SubscribedChannels() {
  return {channels::kCameraImage, channels::kCameraInfo, channels::kSimClock};
}

}  // namespace vsgrasp
