#include "tools/video/replay.h"

#include <algorithm>
#include <cmath>
#include <lcm/lcm-cpp.hpp>

#include "common/runtime/pose.h"
#include "lcmtypes/channels.h"

namespace vsgrasp::video {
namespace {

template <class Msg>
void DecodeInto(const lcm::LogEvent& event, std::vector<Msg>* out) {
  Msg msg;
  if (msg.decode(event.data, 0, event.datalen) < 0) {
    throw ReplayError("message " + std::to_string(event.eventnum) + " on " + event.channel +
                      " does not decode as " + Msg::getTypeName() +
                      " (a log of another protocol version?)");
  }
  out->push_back(std::move(msg));
}

template <class Msg>
void SortByUtime(std::vector<Msg>* v) {
  std::stable_sort(v->begin(), v->end(),
                   [](const Msg& a, const Msg& b) { return a.utime < b.utime; });
}

// The newest element with utime <= t, else the first; nullptr if empty.
template <class Msg>
const Msg* NewestAtOrBefore(const std::vector<Msg>& v, int64_t t) {
  if (v.empty()) return nullptr;
  auto it =
      std::upper_bound(v.begin(), v.end(), t, [](int64_t u, const Msg& m) { return u < m.utime; });
  return it == v.begin() ? &v.front() : &*(it - 1);
}

bool ValidPose(const vsgrasp_lcm::pose_t& p) {
  double q2 = 0;
  for (double v : p.position_m) {
    if (!std::isfinite(v)) return false;
  }
  for (double v : p.orientation_wxyz) {
    if (!std::isfinite(v)) return false;
    q2 += v * v;
  }
  return std::abs(std::sqrt(q2) - 1.0) < 1e-3;  // a unit quaternion, as pose_t says
}

// A message replay would turn into NaN or a wild pose: refuse the log, naming it.
void Validate(const vsgrasp_lcm::ground_truth_t& gt) {
  auto fail = [&](const std::string& what) {
    throw ReplayError("SIM_GROUND_TRUTH at utime " + std::to_string(gt.utime) + ": " + what);
  };
  if (!ValidPose(gt.world_T_base)) fail("world_T_base is not a finite pose with a unit quaternion");
  if (!ValidPose(gt.world_T_camera))
    fail("world_T_camera is not a finite pose with a unit quaternion");
  if (!std::isfinite(gt.gripper_width_m)) fail("gripper_width_m is not finite");
  for (const vsgrasp_lcm::object_state_t& o : gt.objects) {
    if (!ValidPose(o.world_T_object))
      fail("object " + o.id + ": world_T_object is not a finite pose");
  }
}

void Validate(const vsgrasp_lcm::arm_status_t& arm) {
  for (const vsgrasp_lcm::arm_module_status_t& m : arm.modules) {
    if (!std::isfinite(m.position_rad)) {
      throw ReplayError("ARM_STATUS seq " + std::to_string(arm.seq) + ": module " +
                        std::to_string(m.module_id) + " position is not finite");
    }
  }
}

}  // namespace

EpisodeLog ReadEpisodeLog(const std::string& path) {
  FILE* probe = std::fopen(path.c_str(), "rb");
  if (probe == nullptr) throw ReplayError("cannot open " + path);
  std::fclose(probe);
  lcm::LogFile file(path, "r");
  if (!file.good()) throw ReplayError(path + " is not an LCM log");
  EpisodeLog log;
  int64_t events = 0;
  while (const lcm::LogEvent* e = file.readNextEvent()) {
    ++events;
    if (e->channel == channels::kSimGroundTruth) {
      DecodeInto(*e, &log.ground_truth);
    } else if (e->channel == channels::kArmStatus) {
      DecodeInto(*e, &log.arm);
    } else if (e->channel == channels::kServoStatus) {
      DecodeInto(*e, &log.servo);
    }
  }
  if (events == 0) throw ReplayError(path + " is not an LCM log (no event read)");
  if (log.ground_truth.empty()) {
    throw ReplayError(path + ": no " + std::string(channels::kSimGroundTruth) +
                      " message (only simulated runs can be replayed)");
  }
  if (log.arm.empty())
    throw ReplayError(path + ": no " + std::string(channels::kArmStatus) + " message");
  for (const auto& gt : log.ground_truth) Validate(gt);
  for (const auto& arm : log.arm) Validate(arm);
  SortByUtime(&log.ground_truth);
  SortByUtime(&log.arm);
  SortByUtime(&log.servo);
  log.start_utime = log.ground_truth.front().utime;
  log.end_utime = log.ground_truth.back().utime;
  return log;
}

ReplayState StateAt(const EpisodeLog& log, int64_t utime) {
  ReplayState s;
  s.utime = utime;
  s.ground_truth = NewestAtOrBefore(log.ground_truth, utime);
  // The arm as it was at that ground truth's tick (vsgrasp-sim publishes both at
  // the same tick with the same utime), not a later one: the arm moves between.
  s.arm = NewestAtOrBefore(log.arm, s.ground_truth != nullptr ? s.ground_truth->utime : utime);
  s.servo = NewestAtOrBefore(log.servo, utime);
  return s;
}

SceneReplayer::SceneReplayer(sim::World* world) : world_(world) {
  world_->SetBasePose({0.0, 0.0, 0.0});
  base_body_in_joint_frame_cm_ = world_->world_T_base_cm();
  for (const std::string& body : world_->FreeBodies()) {
    bodies_by_id_[body] = body;
    body_in_object_frame_cm_[body] =
        world_->world_T_object_bottom_cm(body).inverse() * world_->world_T_body_cm(body);
  }
  // vsgrasp-sim names a marked body by its payload's name and serial (3 letters).
  for (const sim::MarkInfo& m : world_->marks()) {
    bodies_by_id_.erase(m.object_body);
    bodies_by_id_[m.payload_text.substr(0, 3)] = m.object_body;
  }
}

void SceneReplayer::Apply(const ReplayState& state) {
  const vsgrasp_lcm::ground_truth_t& gt = *state.ground_truth;
  // Base: world_T_base = planar(x, y, yaw) * base_body_in_joint_frame.
  const Transform planar =
      runtime::TransformFromPose(gt.world_T_base, 100.0) * base_body_in_joint_frame_cm_.inverse();
  sim::BasePose2d base;
  base.x_m = planar.translation().x() / 100.0;
  base.y_m = planar.translation().y() / 100.0;
  base.yaw_rad = std::atan2(planar.linear()(1, 0), planar.linear()(0, 0));
  world_->SetBasePose(base);

  std::array<double, 4> q{};
  std::array<bool, 4> seen{};
  for (const vsgrasp_lcm::arm_module_status_t& m : state.arm->modules) {
    if (m.module_id >= 1 && m.module_id <= 4) {
      q[m.module_id - 1] = m.position_rad;
      seen[m.module_id - 1] = true;
    }
  }
  for (int i = 0; i < 4; ++i) {
    if (!seen[i]) {
      throw ReplayError("ARM_STATUS seq " + std::to_string(state.arm->seq) + " has no module " +
                        std::to_string(i + 1));
    }
  }
  world_->SetArmPositions(q);
  world_->SetGripperWidth(gt.gripper_width_m);

  for (const vsgrasp_lcm::object_state_t& o : gt.objects) {
    auto it = bodies_by_id_.find(o.id);
    if (it == bodies_by_id_.end()) {
      throw ReplayError("object '" + o.id +
                        "' of the log is not in the scene (another scene file?)");
    }
    const Transform body_cm = runtime::TransformFromPose(o.world_T_object, 100.0) *
                              body_in_object_frame_cm_.at(it->second);
    world_->SetBodyPose(it->second, body_cm.translation() / 100.0,
                        Eigen::Quaterniond(body_cm.linear()));
  }
  world_->Forward();

  const Transform logged = runtime::TransformFromPose(gt.world_T_camera, 100.0);
  const Transform replayed = world_->world_T_cam_cm();
  camera_mismatch_m_ = (logged.translation() - replayed.translation()).norm() / 100.0;
  camera_mismatch_rad_ = Eigen::AngleAxisd(logged.linear().transpose() * replayed.linear()).angle();
}

}  // namespace vsgrasp::video
