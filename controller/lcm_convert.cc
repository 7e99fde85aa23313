#include "controller/lcm_convert.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "common/io/cli.h"
#include "controller/phase.h"
#include "vsgrasp_lcm/arm_module_status_t.hpp"

namespace vsgrasp::controller_lcm {

namespace {

bool Finite(double x) { return std::isfinite(x); }

void Say(char* why, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void Say(char* why, const char* fmt, ...) {
  if (why == nullptr) return;
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(why, kReasonCapacity, fmt, args);
  va_end(args);
}

void CopyPayload(const vsgrasp_lcm::payload_t& p, PayloadInput* out) {
  *out = PayloadInput{};
  // A name that is not two characters cannot match a task: treat as undecoded.
  out->valid = p.valid && p.name.size() == 2;
  if (p.name.size() == 2) {
    out->name[0] = p.name[0];
    out->name[1] = p.name[1];
  }
  out->serial = static_cast<char>(p.serial);
  out->length_cm = p.length_cm;
  out->width_cm = p.width_cm;
  out->height_cm = p.height_cm;
  out->force = static_cast<char>(p.force);
  out->position = static_cast<char>(p.position);
  out->orientation = static_cast<char>(p.orientation);
  out->diameter_mm = Finite(p.diameter_mm) && p.diameter_mm > 0 ? p.diameter_mm : 0.0;
}

}  // namespace

bool DetectionsFromLcm(const vsgrasp_lcm::mark_detections_t& msg, const CameraIntrinsics& K,
                       DetectionsInput* out, char* why) {
  if (msg.num_marks < 0 || msg.num_marks != static_cast<int>(msg.marks.size())) {
    Say(why, "MARK_DETECTIONS: num_marks %d does not match %zu marks", msg.num_marks,
        msg.marks.size());
    return false;
  }
  for (int i = 0; i < msg.num_marks; ++i) {
    const auto& m = msg.marks[i];
    if (!Finite(m.center_norm[0]) || !Finite(m.center_norm[1]) || !Finite(m.m00_px) ||
        !Finite(m.center_px[0]) || !Finite(m.center_px[1])) {
      Say(why, "MARK_DETECTIONS: mark %d has a non-finite centre or m00", i);
      return false;
    }
    if (m.num_points < 0 || m.num_points != static_cast<int>(m.points.size())) {
      Say(why, "MARK_DETECTIONS: mark %d num_points %d does not match %zu", i, m.num_points,
          m.points.size());
      return false;
    }
    for (const auto& p : m.points) {
      if (!Finite(p.px[0]) || !Finite(p.px[1]) || !Finite(p.mark_mm[0]) || !Finite(p.mark_mm[1])) {
        Say(why, "MARK_DETECTIONS: mark %d has a non-finite point (id %d)", i, p.id);
        return false;
      }
    }
  }
  out->image_utime = msg.image_utime;
  out->image_seq = msg.image_seq;
  // Marks beyond kMaxMarks and points beyond kMaxMarkPoints are dropped (caps
  // documented in controller_io.h).
  out->num_marks = std::min(msg.num_marks, kMaxMarks);
  for (int i = 0; i < out->num_marks; ++i) {
    const auto& m = msg.marks[i];
    MarkInput& o = out->marks[i];
    o.center_px = Eigen::Vector2d(m.center_px[0], m.center_px[1]);
    o.center_normalized = Eigen::Vector2d(m.center_norm[0], m.center_norm[1]);
    o.m00_px = m.m00_px;
    const double major = m.outer.semi_axes_px[0], minor = m.outer.semi_axes_px[1];
    o.axis_ratio = Finite(major) && Finite(minor) && major > 0.0 && minor > 0.0
                       ? std::min(1.0, minor / major)
                       : 1.0;
    o.flags = m.flags;
    o.code_failed = (m.flags & vsgrasp_lcm::mark_detection_t::FLAG_CODE_FAILED) != 0;
    CopyPayload(m.payload, &o.payload);
    o.num_points = std::min(m.num_points, kMaxMarkPoints);
    for (int k = 0; k < o.num_points; ++k) {
      const auto& p = m.points[k];
      MarkPointInput& q = o.points[k];
      q.id = p.id;
      q.px = Eigen::Vector2d(p.px[0], p.px[1]);
      q.normalized = K.NormalizedFromPixel(q.px);
      q.mark_mm = Eigen::Vector2d(p.mark_mm[0], p.mark_mm[1]);
    }
  }
  return true;
}

bool BaseStatusFromLcm(const vsgrasp_lcm::base_status_t& msg, BaseStatusInput* out, char* why) {
  if (!Finite(msg.x_m) || !Finite(msg.y_m) || !Finite(msg.yaw_rad) || !Finite(msg.v_m_s) ||
      !Finite(msg.w_rad_s)) {
    Say(why, "BASE_STATUS: non-finite odometry");
    return false;
  }
  using B = vsgrasp_lcm::base_status_t;
  out->utime = msg.utime;
  out->x_cm = msg.x_m * kCmPerM;
  out->y_cm = msg.y_m * kCmPerM;
  out->yaw_rad = msg.yaw_rad;
  out->v_cm_s = msg.v_m_s * kCmPerM;
  out->w_rad_s = msg.w_rad_s;
  out->motors_enabled = (msg.flags & B::FLAG_MOTORS_ENABLED) != 0;
  out->estopped = (msg.flags & B::FLAG_ESTOPPED) != 0;
  out->motor_fault = (msg.flags & B::FLAG_MOTOR_FAULT) != 0;
  out->bumper = (msg.flags & (B::FLAG_BUMPER_FRONT | B::FLAG_BUMPER_REAR)) != 0;
  out->bumper_rear = (msg.flags & B::FLAG_BUMPER_REAR) != 0;
  return true;
}

bool ArmStatusFromLcm(const vsgrasp_lcm::arm_status_t& msg, ArmStatusInput* out, char* why) {
  if (msg.num_modules < 0 || msg.num_modules != static_cast<int>(msg.modules.size())) {
    Say(why, "ARM_STATUS: num_modules %d does not match %zu", msg.num_modules, msg.modules.size());
    return false;
  }
  for (const auto& m : msg.modules) {
    if (!Finite(m.position_rad) || !Finite(m.velocity_rad_s)) {
      Say(why, "ARM_STATUS: module %d non-finite position or velocity", m.module_id);
      return false;
    }
  }
  ArmStatusInput next;
  next.utime = msg.utime;
  for (const auto& m : msg.modules) {
    for (int i = 0; i < 3; ++i) {
      if (m.module_id != kArmModuleIds[i]) continue;
      ArmModuleInput& o = next.modules[i];
      o.present = true;
      o.position_rad = m.position_rad;
      o.velocity_rad_s = m.velocity_rad_s;
      o.state = m.state;
      o.error_code = m.error_code;
    }
  }
  *out = next;
  return true;
}

bool GripperStatusFromLcm(const vsgrasp_lcm::gripper_status_t& msg, GripperStatusInput* out,
                          char* why) {
  if (!Finite(msg.width_m) || !Finite(msg.velocity_m_s) || !Finite(msg.force_n)) {
    Say(why, "GRIPPER_STATUS: non-finite width, velocity or force");
    return false;
  }
  out->utime = msg.utime;
  out->width_cm = msg.width_m * kCmPerM;
  out->velocity_cm_s = msg.velocity_m_s * kCmPerM;
  out->force_n = msg.force_n;
  out->state = msg.state;
  out->error_code = msg.error_code;
  out->object_detected = msg.object_detected;
  return true;
}

void TaskFromLcm(const vsgrasp_lcm::task_request_t& msg, TaskInput* out) {
  *out = TaskInput{};
  out->fresh = true;
  out->task_id = msg.task_id;
  out->action = msg.action;
  out->name_length = static_cast<int>(msg.object_name.size());
  const size_t n = std::min<size_t>(msg.object_name.size(), kNameCapacity - 1);
  std::memcpy(out->name, msg.object_name.data(), n);
  out->name[n] = '\0';
  out->serial = msg.object_serial;
  out->deliver_x_cm = msg.deliver_x_m * kCmPerM;
  out->deliver_y_cm = msg.deliver_y_m * kCmPerM;
  out->deliver_yaw_rad = msg.deliver_yaw_rad;
}

void EstopFromLcm(const vsgrasp_lcm::estop_t& msg, EstopInput* out) { out->engaged = msg.engaged; }

bool CameraFromLcm(const vsgrasp_lcm::camera_info_t& msg, CameraIntrinsics* out, char* why) {
  const double fx = msg.K[0], fy = msg.K[4], cx = msg.K[2], cy = msg.K[5];
  if (!(Finite(fx) && Finite(fy) && Finite(cx) && Finite(cy) && fx > 0 && fy > 0) ||
      msg.width <= 0 || msg.height <= 0) {
    Say(why, "CAMERA_INFO: invalid K or size");
    return false;
  }
  out->fx = fx;
  out->fy = fy;
  out->cx = cx;
  out->cy = cy;
  out->width = msg.width;
  out->height = msg.height;
  return true;
}

void BaseCommandToLcm(const BaseCommandOutput& cmd, std::int64_t utime, std::int64_t seq,
                      vsgrasp_lcm::base_command_t* msg) {
  msg->utime = utime;
  msg->seq = seq;
  msg->mode = static_cast<std::int8_t>(cmd.mode);
  msg->v_m_s = cmd.v_cm_s / kCmPerM;
  msg->w_rad_s = cmd.w_rad_s;
}

void ArmCommandToLcm(const std::array<ArmModuleCommandOutput, 3>& cmd, std::int64_t utime,
                     std::int64_t seq, vsgrasp_lcm::arm_command_t* msg) {
  msg->utime = utime;
  msg->seq = seq;
  msg->num_modules = 3;
  msg->modules.resize(3);
  for (int i = 0; i < 3; ++i) {
    auto& m = msg->modules[i];
    m.module_id = static_cast<std::int8_t>(kArmModuleIds[i]);
    m.mode = static_cast<std::int8_t>(cmd[i].mode);
    m.position_rad = cmd[i].position_rad;
    m.velocity_rad_s = cmd[i].velocity_rad_s;
    m.max_velocity_rad_s = cmd[i].max_velocity_rad_s;
    m.max_acceleration_rad_s2 = cmd[i].max_acceleration_rad_s2;
  }
}

void GripperCommandToLcm(const GripperCommandOutput& cmd, std::int64_t utime, std::int64_t seq,
                         vsgrasp_lcm::gripper_command_t* msg) {
  msg->utime = utime;
  msg->seq = seq;
  msg->mode = static_cast<std::int8_t>(cmd.mode);
  msg->width_m = cmd.width_cm / kCmPerM;
  msg->speed_m_s = cmd.speed_cm_s / kCmPerM;
  msg->force_n = cmd.force_n;
}

void LoopStats::Record(double compute_ms, double lateness_ms, bool overrun, std::int64_t utime) {
  compute_[next_] = compute_ms;
  lateness_[next_] = lateness_ms;
  utime_[next_] = utime;
  next_ = (next_ + 1) % kWindow;
  count_ = std::min(count_ + 1, kWindow);
  ++cycles_;
  if (overrun) ++overruns_;
}

LoopStats::Summary LoopStats::Summarize() const {
  Summary s;
  s.cycles = cycles_;
  s.overruns = overruns_;
  if (count_ == 0) return s;
  std::array<double, kWindow> c = compute_, l = lateness_;
  // Percentile by rank: index ceil(p n) - 1 of the sorted window.
  auto pct = [this](std::array<double, kWindow>& a, double p) {
    const int k = std::clamp(static_cast<int>(std::ceil(p * count_)) - 1, 0, count_ - 1);
    std::nth_element(a.begin(), a.begin() + k, a.begin() + count_);
    return a[k];
  };
  s.compute_ms_p50 = pct(c, 0.5);
  s.compute_ms_p99 = pct(c, 0.99);
  s.compute_ms_max = *std::max_element(compute_.begin(), compute_.begin() + count_);
  s.lateness_ms_p99 = pct(l, 0.99);
  s.lateness_ms_max = *std::max_element(lateness_.begin(), lateness_.begin() + count_);
  if (count_ >= 2) {
    const int newest = (next_ + kWindow - 1) % kWindow;
    const int oldest = count_ < kWindow ? 0 : next_;
    const double span_s = (utime_[newest] - utime_[oldest]) * 1e-6;
    if (span_s > 0) s.rate_hz = (count_ - 1) / span_s;
  }
  return s;
}

void ServoStatusToLcm(const ServoStatusOutput& status, const LoopStats::Summary& loop,
                      std::int64_t utime, vsgrasp_lcm::servo_status_t* msg) {
  msg->utime = utime;
  msg->task_id = status.task_id;
  msg->phase = status.phase;
  msg->phase_name.assign(PhaseName(static_cast<Phase>(status.phase)));
  msg->e1[0] = status.e1.x();
  msg->e1[1] = status.e1.y();
  msg->e2_px = status.e2_px;
  msg->m00_px = status.m00_px;
  msg->m00_goal_px = status.m00_goal_px;
  msg->depth_estimate_m = status.depth_estimate_cm / kCmPerM;
  msg->detection_age_ms = status.detection_age_ms;
  for (int i = 0; i < 6; ++i) msg->qdot[i] = status.qdot[i];
  msg->qdot[1] = status.qdot[1] / kCmPerM;  // d2 rate in m/s on the wire
  msg->cam_error_m = status.cam_error_cm >= 0 ? status.cam_error_cm / kCmPerM : -1.0;
  msg->cam_error_rad = status.cam_error_rad;
  msg->has_goal = status.has_goal;
  {
    const Eigen::Matrix3d R = status.mark_T_cam_goal.topLeftCorner<3, 3>();
    Eigen::Quaterniond q(R);
    q.normalize();
    if (!status.has_goal || !R.allFinite()) q = Eigen::Quaterniond::Identity();
    for (int i = 0; i < 3; ++i)
      msg->mark_T_cam_goal.position_m[i] =
          status.has_goal ? status.mark_T_cam_goal(i, 3) / kCmPerM : 0.0;
    msg->mark_T_cam_goal.orientation_wxyz[0] = q.w();
    msg->mark_T_cam_goal.orientation_wxyz[1] = q.x();
    msg->mark_T_cam_goal.orientation_wxyz[2] = q.y();
    msg->mark_T_cam_goal.orientation_wxyz[3] = q.z();
  }
  msg->rate_hz = loop.rate_hz;
  msg->compute_ms_p50 = loop.compute_ms_p50;
  msg->compute_ms_p99 = loop.compute_ms_p99;
  msg->compute_ms_max = loop.compute_ms_max;
  msg->lateness_ms_p99 = loop.lateness_ms_p99;
  msg->lateness_ms_max = loop.lateness_ms_max;
  msg->cycles = loop.cycles;
  msg->overruns = loop.overruns;
  msg->search_attempts = static_cast<std::int16_t>(status.search_attempts);
  msg->odom_yaw_scale = status.odom_yaw_scale;
  msg->failure_reason.assign(status.failure_reason);
}

CameraIntrinsics CameraFromYamlFile(const std::string& path) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument("--camera " + path + ": cannot parse: " + e.what());
  }
  if (!fs.isOpened()) throw std::invalid_argument("--camera " + path + ": cannot open");
  cv::Mat K;
  fs["camera_matrix"] >> K;
  if (K.empty()) fs["K"] >> K;
  if (K.empty() || K.rows != 3 || K.cols != 3)
    throw std::invalid_argument("--camera " + path + ": no 3x3 camera_matrix (or K)");
  K.convertTo(K, CV_64F);
  CameraIntrinsics c;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  if (!fs["image_width"].empty()) c.width = static_cast<int>(fs["image_width"]);
  if (!fs["image_height"].empty()) c.height = static_cast<int>(fs["image_height"]);
  if (!(Finite(c.fx) && Finite(c.fy) && Finite(c.cx) && Finite(c.cy) && c.fx > 0 && c.fy > 0) ||
      c.width <= 0 || c.height <= 0)
    throw std::invalid_argument("--camera " + path + ": focal lengths must be finite and > 0");
  return c;
}

Transform EeTCamFromJsonFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::invalid_argument("--handeye " + path + ": cannot open");
  try {
    const nlohmann::json j = nlohmann::json::parse(file);
    const nlohmann::json& pose = j.contains("ee_T_cam") ? j.at("ee_T_cam") : j;
    return cli::TransformFromJson(pose, "ee_T_cam");
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("--handeye " + path + ": " + e.what());
  } catch (const cli::CliError& e) {
    throw std::invalid_argument("--handeye " + path + ": " + e.what());
  }
}

}  // namespace vsgrasp::controller_lcm
