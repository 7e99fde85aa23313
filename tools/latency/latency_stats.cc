#include "tools/latency/latency_stats.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace vsgrasp::latency {

double NearestRank(const std::vector<double>& sorted, double p) {
  assert(!sorted.empty() && p > 0 && p <= 1);
  const double n = static_cast<double>(sorted.size());
  // ceil(p n) - 1, guarded against p n landing a hair above an integer.
  auto k = static_cast<std::int64_t>(std::ceil(p * n - 1e-9)) - 1;
  k = std::clamp<std::int64_t>(k, 0, static_cast<std::int64_t>(sorted.size()) - 1);
  return sorted[static_cast<size_t>(k)];
}

std::optional<Percentiles> Summarize(std::vector<double> samples_ms) {
  samples_ms.erase(std::remove_if(samples_ms.begin(), samples_ms.end(),
                                  [](double v) { return !std::isfinite(v); }),
                   samples_ms.end());
  if (samples_ms.empty()) return std::nullopt;
  std::sort(samples_ms.begin(), samples_ms.end());
  Percentiles p;
  p.n = static_cast<std::int64_t>(samples_ms.size());
  p.p50_ms = NearestRank(samples_ms, 0.50);
  p.p90_ms = NearestRank(samples_ms, 0.90);
  p.p99_ms = NearestRank(samples_ms, 0.99);
  p.p999_ms = NearestRank(samples_ms, 0.999);
  p.max_ms = samples_ms.back();
  return p;
}

ImageTrace& TraceJoiner::Image(std::int64_t capture_utime) {
  ImageTrace& t = images_[capture_utime];
  t.capture_utime = capture_utime;
  return t;
}

void TraceJoiner::OnImage(std::int64_t capture_utime, std::int64_t seq, std::int64_t rx_utime,
                          std::int64_t recv_utime) {
  if (capture_utime <= 0) return;
  ImageTrace& t = Image(capture_utime);
  t.seq = seq;
  if (t.image_rx_utime < 0) t.image_rx_utime = rx_utime;
  if (t.image_recv_utime < 0) t.image_recv_utime = recv_utime;
}

void TraceJoiner::OnSimFrame(std::int64_t capture_utime, std::int64_t seq,
                             std::int64_t render_start_utime, std::int64_t render_end_utime,
                             std::int64_t publish_start_utime, std::int64_t publish_end_utime) {
  if (capture_utime <= 0) return;
  ImageTrace& t = Image(capture_utime);
  t.seq = seq;
  t.render_start_utime = render_start_utime;
  t.render_end_utime = render_end_utime;
  t.publish_start_utime = publish_start_utime;
  t.publish_end_utime = publish_end_utime;
}

void TraceJoiner::OnDetections(std::int64_t image_utime, std::int64_t image_seq,
                               std::int64_t receive_utime, std::int64_t publish_utime,
                               std::int64_t rx_utime) {
  if (image_utime <= 0) return;
  ImageTrace& t = Image(image_utime);
  if (t.seq < 0) t.seq = image_seq;
  if (t.detection_pub_utime >= 0) return;  // a repeat: keep the first
  t.perception_rx_utime = receive_utime;
  t.detection_pub_utime = publish_utime;
  t.detection_rx_utime = rx_utime;
}

void TraceJoiner::OnServoStatus(std::int64_t detection_image_utime, std::int64_t consumed_utime) {
  if (detection_image_utime <= 0 || consumed_utime <= 0) return;
  ImageTrace& t = Image(detection_image_utime);
  if (t.consumed_utime < 0) t.consumed_utime = consumed_utime;
}

std::int64_t CommandTrace::PublishedUtime() const {
  std::int64_t best = -1;
  for (std::int64_t t : {cycle_end_utime, recv_utime, rx_utime}) {
    if (t > 0 && (best < 0 || t < best)) best = t;
  }
  return best;
}

void TraceJoiner::OnCommand(std::int64_t utime, std::int64_t seq, std::int64_t source_image_utime,
                            std::int64_t rx_utime, std::int64_t recv_utime) {
  if (utime <= 0) return;
  CommandTrace& c = commands_[utime];
  if (c.rx_utime >= 0) return;  // a repeat
  c.utime = utime;
  c.seq = seq;
  c.source_image_utime = source_image_utime;
  c.rx_utime = rx_utime;
  c.recv_utime = recv_utime;
  if (source_image_utime <= 0) return;
  ImageTrace& t = Image(source_image_utime);
  // The first command computed from this image: the earliest by its own utime.
  if (t.command_utime < 0 || utime < t.command_utime) t.command_utime = utime;
}

void TraceJoiner::SetComputeBounds(const std::map<std::int64_t, double>& bound_ms_by_cycle) {
  for (auto& [utime, c] : commands_) {
    if (c.seq < 0) continue;
    auto it = bound_ms_by_cycle.find(c.seq + 1);
    c.cycle_end_utime = it == bound_ms_by_cycle.end()
                            ? -1
                            : utime + static_cast<std::int64_t>(std::ceil(it->second * 1e3));
  }
}

void TraceJoiner::OnBaseStatus(std::int64_t last_command_utime, std::int64_t applied_utime,
                               std::int64_t source_image_utime) {
  if (last_command_utime <= 0 || applied_utime <= 0) return;
  CommandTrace& c = commands_[last_command_utime];
  if (c.applied_utime >= 0) return;  // the same command reported again
  c.utime = last_command_utime;
  c.source_image_utime = source_image_utime;
  c.applied_utime = applied_utime;
}

void TraceJoiner::SetWindow(std::int64_t from_utime, std::int64_t to_utime) {
  from_ = from_utime;
  to_ = to_utime;
}

std::vector<ImageTrace> TraceJoiner::Images() const {
  std::vector<ImageTrace> out;
  for (const auto& [utime, t] : images_) {
    if (!InWindow(utime)) continue;
    ImageTrace copy = t;
    // The applied time belongs to the image only when the simulator reported
    // exactly the image's first command (it reports the last one it obeyed, at
    // 50 Hz, so about every other first command is seen).
    if (copy.command_utime > 0) {
      auto it = commands_.find(copy.command_utime);
      if (it != commands_.end()) {
        copy.applied_utime = it->second.applied_utime;
        copy.command_pub_utime = it->second.PublishedUtime();
      }
    }
    out.push_back(copy);
  }
  return out;
}

std::vector<CommandTrace> TraceJoiner::Commands() const {
  std::vector<CommandTrace> out;
  for (const auto& [utime, c] : commands_) {
    if (InWindow(utime)) out.push_back(c);
  }
  return out;
}

namespace {
double Ms(std::int64_t later, std::int64_t earlier) {
  if (later <= 0 || earlier <= 0) return std::numeric_limits<double>::quiet_NaN();
  return (later - earlier) * 1e-3;
}
}  // namespace

std::map<std::string, std::vector<double>> TraceJoiner::StageSamples() const {
  std::map<std::string, std::vector<double>> s;
  auto add = [&s](const char* name, double v) {
    if (std::isfinite(v)) s[name].push_back(v);
  };
  for (const ImageTrace& t : Images()) {
    add(kCaptureToPerceptionRx, Ms(t.perception_rx_utime, t.capture_utime));
    add(kPerceptionDetect, Ms(t.detection_pub_utime, t.perception_rx_utime));
    add(kDetectionToController, Ms(t.consumed_utime, t.detection_pub_utime));
    add(kControllerToCommand, Ms(t.command_pub_utime, t.consumed_utime));
    add(kCaptureToImageOnBus, Ms(t.image_rx_utime, t.capture_utime));
    add(kImageDeliveredToCommand, Ms(t.command_pub_utime, t.image_recv_utime));
    add(kDetectionTransport, Ms(t.detection_rx_utime, t.detection_pub_utime));
    add(kCaptureToCommand, Ms(t.command_pub_utime, t.capture_utime));
    add(kCaptureToApplied, Ms(t.applied_utime, t.capture_utime));
    add(kCaptureToRenderStart, Ms(t.render_start_utime, t.capture_utime));
    add(kRender, Ms(t.render_end_utime, t.render_start_utime));
    add(kImagePublish, Ms(t.publish_end_utime, t.publish_start_utime));
    add(kImageTransport, Ms(t.perception_rx_utime, t.publish_start_utime));
  }
  for (const CommandTrace& c : Commands()) {
    // From the command's own stamp: PublishedUtime is an upper bound, and the
    // simulator may take the command in before it (the step's compute is inside).
    add(kCommandToApplied, Ms(c.applied_utime, c.utime));
    add(kCommandTransport, Ms(c.rx_utime, c.utime));
  }
  return s;
}

std::vector<CycleBound> CycleBoundsFromWindows(const std::vector<std::int64_t>& cycles,
                                               const std::vector<double>& max_ms,
                                               const std::vector<double>& second_ms, int window) {
  assert(cycles.size() == max_ms.size() && window >= 1);
  assert(second_ms.empty() || second_ms.size() == cycles.size());
  struct Window {
    double max, second;
    std::int64_t argmax = -1;  // the cycle known to hold `max`, -1 if unknown
  };
  std::map<std::int64_t, Window> by_cycle;  // message's last cycle -> its window
  for (size_t i = 0; i < cycles.size(); ++i) {
    if (cycles[i] < 1 || !std::isfinite(max_ms[i])) continue;
    const double second = second_ms.empty() ? max_ms[i] : second_ms[i];
    by_cycle.emplace(cycles[i], Window{max_ms[i], std::isfinite(second) ? second : max_ms[i]});
  }
  std::vector<CycleBound> out;
  if (by_cycle.empty()) return out;
  // Where each window's largest value sits, where the messages tell: window n
  // is window n-1 without cycle n-window, with cycle n. A strictly larger max
  // than the previous window's can only be cycle n's own value, larger than
  // every other in the window (across a lost message it is one of the lost
  // cycles, so unknown); it stays known while the max is unchanged and it is
  // still inside.
  std::int64_t prev = -1;
  double prev_max = 0;
  std::int64_t arg = -1;
  for (auto& [n, w] : by_cycle) {
    const bool consecutive = prev >= 0 && n == prev + 1;
    if (n < window) {
      arg = -1;  // a window not yet full: its "second" is not the second largest
    } else if (consecutive && w.max > prev_max) {
      arg = n;
    } else if (!(arg >= 0 && w.max == prev_max && arg > n - window)) {
      // Unchanged max with its known cycle still inside: still a largest (its
      // value is that max), across lost messages too. Else unknown.
      arg = -1;
    }
    w.argmax = arg;
    prev = n;
    prev_max = w.max;
  }
  const std::int64_t first = by_cycle.begin()->first, last = by_cycle.rbegin()->first;
  // The message at cycle n covers cycles n - window + 1 .. n, so cycle c is in
  // the windows of the messages n in [c, c + window - 1].
  for (std::int64_t c = first; c <= last; ++c) {
    double bound = std::numeric_limits<double>::infinity();
    for (auto it = by_cycle.lower_bound(c); it != by_cycle.end() && it->first <= c + window - 1;
         ++it) {
      const Window& w = it->second;
      bound = std::min(bound, (w.argmax >= 0 && w.argmax != c) ? w.second : w.max);
    }
    if (std::isfinite(bound)) out.push_back({c, bound});
  }
  return out;
}

std::string FloorUrl(const std::string& bus_url, int port_offset) {
  const std::string scheme = "udpm://";
  if (bus_url.compare(0, scheme.size(), scheme) != 0) return bus_url;
  const size_t query = bus_url.find('?');
  const std::string network = bus_url.substr(
      scheme.size(), query == std::string::npos ? std::string::npos : query - scheme.size());
  const std::string options = query == std::string::npos ? "" : bus_url.substr(query);
  const size_t colon = network.find(':');
  const std::string group = colon == std::string::npos ? network : network.substr(0, colon);
  const long port =
      colon == std::string::npos ? 7667 : std::strtol(network.c_str() + colon + 1, nullptr, 10);
  return scheme + group + ":" + std::to_string(port + port_offset) + options;
}

}  // namespace vsgrasp::latency
