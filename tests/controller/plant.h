#pragma once

// A small kinematic plant for the controller tests: a unicycle base whose
// tracks may slip (it moves (1 - long_slip) v and turns (1 - yaw_slip) w while
// its odometry integrates v and w, as a skid-steer driver does), three PowerCube modules that
// integrate velocity commands and follow position ramps with velocity and acceleration limits, a
// gripper, and a synthetic camera that projects a mark (ring centre, ring area and a grid of
// identified points) with K into detection frames at 30 Hz, delivered after a latency, optionally
// dropped (seeded) or frozen.
//
// Independent of the controller's geometry code on purpose: the ring area is
// computed here by a 360-gon of its own, the mark points by plain projection.

#include <cmath>
#include <cstring>
#include <deque>
#include <random>

#include "common/math/approach_law.h"
#include "common/math/kinematics.h"
#include "controller/controller_io.h"
#include "controller/desired_grasp.h"
#include "controller/servo_controller.h"

namespace vsgrasp::test {

struct PlantObject {
  PayloadInput payload;
  /// world_T_mark in the controller's mark convention (z into the label).
  Transform world_T_mark = Transform::Identity();
  bool graspable = true;
};

/// A front-facing object at (x, y) cm with its front face toward -x (toward a
/// robot at the origin), standing on a surface `surface_cm` high.
inline PlantObject MakeObject(const char* name, char serial, double x_cm, double y_cm,
                              double surface_cm, int length = 6, int width = 6, int height = 10,
                              double diameter_mm = 50.0, char orientation = 'f') {
  PlantObject o;
  PayloadInput& p = o.payload;
  p.valid = true;
  p.name[0] = name[0];
  p.name[1] = name[1];
  p.serial = serial;
  p.length_cm = length;
  p.width_cm = width;
  p.height_cm = height;
  p.force = 'M';
  p.position = 'm';
  p.orientation = orientation;
  p.diameter_mm = diameter_mm;
  // z_m = +x (into the label), y_m = down, x_m = y_m x z_m = -y.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  o.world_T_mark.linear() = R;
  o.world_T_mark.translation() = Eigen::Vector3d(x_cm, y_cm, surface_cm + 0.5 * height);
  return o;
}

class Plant {
 public:
  // Base.
  double x_cm = 0, y_cm = 0, yaw = 0, v = 0, w = 0;   // the true pose
  double odom_x_cm = 0, odom_y_cm = 0, odom_yaw = 0;  // what the driver reports
  double long_slip = 0, yaw_slip = 0;
  bool motors_enabled = true;
  // An obstacle the camera does not see: the base's front stops at x =
  // wall_x_cm while |y| < wall_half_width_cm, and the front bumper reports it.
  double wall_x_cm = 1e9, wall_half_width_cm = 0.0;
  // A corner of the base meets furniture when it turns in place at the start
  // (within 5 cm of it; BlockTurnsHere moves that place) into headings
  // (blocked_yaw_lo, blocked_yaw_hi), counter-clockwise from lo (the range may
  // pass pi).
  double blocked_yaw_lo = 1e9, blocked_yaw_hi = -1e9;
  bool blocked_by_rear = false;  // the rear corner meets it, not the front
  // Something only the gripper (out in front of the base) meets, a wall the
  // base clears: turning in place within 5 cm of the start into headings
  // (arm_blocked_yaw_lo, arm_blocked_yaw_hi) it drags along it, so the base
  // turns arm_blocked_turn_fraction of what it would, no bumper sees it, and
  // modules 0 and 2 report arm_push_rad off their positions while it touches.
  double arm_blocked_yaw_lo = 1e9, arm_blocked_yaw_hi = -1e9;
  double arm_blocked_turn_fraction = 0.3;
  double arm_push_rad = 0.011;
  bool arm_contact = false;
  // A table's edge: with the base beyond x = table_zone_x_cm, its front
  // corner meets the table once the heading is more than table_zone_max_yaw
  // off +x (turning in place there to go back).
  double table_zone_x_cm = 1e9, table_zone_max_yaw = 0.7;
  bool bumper_front = false, bumper_rear = false;
  // Arm.
  std::array<double, 3> q{{0.9, 0.0, -0.85}};
  std::array<double, 3> qd{};
  std::array<std::int32_t, 3> state{{2, 2, 2}};  // homed
  std::array<std::int32_t, 3> error{};
  // Gripper.
  double grip_width_cm = 0.0, grip_velocity = 0.0, grip_target = 0.0;
  bool gripping = false, object_detected = false;
  std::int32_t grip_state = 2;
  // World.
  std::vector<PlantObject> objects;
  int held = -1;
  Transform ee_T_object_held = Transform::Identity();
  double max_lift_cm = 0.0;

  // Camera and perception model.
  CameraIntrinsics K;
  Transform ee_T_cam = DefaultEeTCam();
  double frame_period_s = 1.0 / 30.0;
  double latency_s = 0.05;
  double drop_fraction = 0.0;
  double pixel_noise = 0.1;
  double decode_min_area_px = 1500.0;  // codes decode only from close by
  bool perception_alive = true;
  bool hide_marks = false;
  /// Every mark comes flagged FLAG_BORDER_CUT (the detector's flag for a ring
  /// the image border cuts), wherever it is.
  bool flag_border_cut = false;
  /// A ring the image border cuts is reported as the detector does: flagged
  /// FLAG_BORDER_CUT, its code unread, no points, its centre the true one with
  /// pixel noise (the fit of its visible arcs); false drops it.
  bool report_cut_rings = false;
  bool arm_status_alive = true;
  std::mt19937 rng{7};

  /// > 0: the base reports only this often, each report stamped when it was
  /// measured (an ARCOS base's SIP every 0.1 s); 0: every cycle.
  double base_report_period_s = 0.0;

  // Timing.
  std::int64_t t_us = 1000000;
  std::int64_t last_frame_us = 0;

  Transform WorldTBase() const {
    Transform T = Transform::Identity();
    T.linear() = RotZ(yaw);
    T.translation() = Eigen::Vector3d(x_cm, y_cm, 0);
    return T;
  }
  Transform WorldTEe() const {
    return WorldTBase() * ForwardKinematics(ApproachJointVector({q[0], q[1], q[2]}));
  }
  Transform WorldTCam() const { return WorldTEe() * ee_T_cam; }

  /// Applies the controller's outputs for dt seconds.
  void Integrate(const ControllerOutputs& out, double dt) {
    // Base: velocity mode follows (v, w) (with the driver's own limits);
    // STOP brakes; ENABLE enables.
    double vc = 0, wc = 0;
    if (out.base.mode == BaseMode::kVelocity && motors_enabled) {
      vc = out.base.v_cm_s;
      wc = out.base.w_rad_s;
    }
    if (out.base.mode == BaseMode::kEnable) motors_enabled = true;
    v = vc;
    w = wc;
    const double vt = (1.0 - long_slip) * v;
    double wt = (1.0 - yaw_slip) * w;
    const bool near_start = std::hypot(x_cm - start_x_, y_cm - start_y_) < 5.0;
    const double next_yaw = WrapAngle(yaw + wt * dt);
    const bool table_hit = x_cm > table_zone_x_cm && std::abs(next_yaw) > table_zone_max_yaw &&
                           std::abs(next_yaw) > std::abs(yaw);
    const bool corner_hit =
        (near_start && WrapAngle(next_yaw - blocked_yaw_lo) > 0.0 &&
         WrapAngle(next_yaw - blocked_yaw_lo) < blocked_yaw_hi - blocked_yaw_lo) ||
        table_hit;
    if (corner_hit) wt = 0.0;
    arm_contact =
        near_start && WrapAngle(next_yaw - arm_blocked_yaw_lo) > 0.0 &&
        WrapAngle(next_yaw - arm_blocked_yaw_lo) < arm_blocked_yaw_hi - arm_blocked_yaw_lo;
    if (arm_contact) wt *= arm_blocked_turn_fraction;
    const double mid = yaw + 0.5 * wt * dt;
    x_cm += vt * dt * std::cos(mid);
    y_cm += vt * dt * std::sin(mid);
    yaw = WrapAngle(yaw + wt * dt);
    const double odom_mid = odom_yaw + 0.5 * w * dt;
    odom_x_cm += v * dt * std::cos(odom_mid);
    odom_y_cm += v * dt * std::sin(odom_mid);
    odom_yaw = WrapAngle(odom_yaw + w * dt);
    bumper_front = corner_hit && (!blocked_by_rear || table_hit);
    bumper_rear = corner_hit && blocked_by_rear && !table_hit;
    if (x_cm > wall_x_cm && std::abs(y_cm) < wall_half_width_cm) {
      x_cm = wall_x_cm;
      bumper_front = true;
    }
    // Arm.
    const PowercubeLimits lim;
    for (int i = 0; i < 3; ++i) {
      const ArmModuleCommandOutput& c = out.arm[i];
      const ModuleLimits& m = lim.modules[i];
      if (c.mode == ArmMode::kReset) {
        state[i] &= ~(1 | 4);
        error[i] = 0;
      } else if (c.mode == ArmMode::kHome) {
        state[i] |= 2;
      } else if (c.mode == ArmMode::kHalt) {
        state[i] |= 4;
        qd[i] = 0;
      }
      if (state[i] & (1 | 4)) {
        qd[i] = 0;
        continue;
      }
      if (c.mode == ArmMode::kVelocity) {
        qd[i] = c.velocity_rad_s;
      } else if (c.mode == ArmMode::kPositionRamp) {
        const double e = c.position_rad - q[i];
        const double a =
            c.max_acceleration_rad_s2 > 0 ? c.max_acceleration_rad_s2 : m.max_acceleration_rad_s2;
        const double vmax = c.max_velocity_rad_s > 0 ? c.max_velocity_rad_s : m.max_velocity_rad_s;
        double vdes = std::copysign(std::min(vmax, std::sqrt(2 * a * std::abs(e))), e);
        if (std::abs(e) < 1e-4) vdes = 0;
        const double dv = std::clamp(vdes - qd[i], -a * dt, a * dt);
        qd[i] += dv;
        if (std::abs(e) < std::abs(qd[i]) * dt) {  // land on the target
          q[i] = c.position_rad;
          qd[i] = 0;
          continue;
        }
      }
      if (std::abs(qd[i]) > m.max_velocity_rad_s * 1.001) {
        state[i] |= 1;
        error[i] = 2;
        qd[i] = 0;
      }
      q[i] += qd[i] * dt;
      if (q[i] > m.max_position_rad || q[i] < m.min_position_rad) {
        state[i] |= 1;
        error[i] = 1;
        qd[i] = 0;
      }
    }
    // Gripper.
    if (out.gripper.active) {
      if (out.gripper.mode == GripperMode::kMove) {
        gripping = false;
        grip_target = out.gripper.width_cm;
        object_detected = false;
        if (held >= 0) held = -1;  // released
      } else if (out.gripper.mode == GripperMode::kGrip) {
        gripping = true;
      }
    }
    const double speed = 4.0;
    double target = gripping ? 0.0 : grip_target;
    if (gripping && !object_detected) {
      const int o = ObjectBetweenJaws();
      if (o >= 0 && grip_width_cm <= objects[o].payload.length_cm + 1e-9) {
        object_detected = true;
        held = o;
        ee_T_object_held = WorldTEe().inverse() * objects[o].world_T_mark;
      }
    }
    if (object_detected) target = grip_width_cm;
    const double step = std::clamp(target - grip_width_cm, -speed * dt, speed * dt);
    grip_velocity = step / dt;
    grip_width_cm += step;
    // STATE_MOTION while the jaws move (arm_module_status_t).
    grip_state = std::abs(grip_velocity) > 1e-9 ? (grip_state | 0x800) : (grip_state & ~0x800);
    if (gripping && !object_detected) {
      const int o = ObjectBetweenJaws();
      if (o >= 0 && grip_width_cm < objects[o].payload.length_cm)
        grip_width_cm = objects[o].payload.length_cm;
    }
    if (held >= 0) {
      const double z0 = objects[held].world_T_mark.translation().z();
      objects[held].world_T_mark = WorldTEe() * ee_T_object_held;
      max_lift_cm =
          std::max(max_lift_cm, objects[held].world_T_mark.translation().z() - start_z_[held]);
      (void)z0;
    }
    t_us += static_cast<std::int64_t>(std::llround(dt * 1e6));
  }

  /// The object whose axis the TCP is on (within 1 cm across, 1.5 cm in depth,
  /// inside its height), or -1.
  int ObjectBetweenJaws() const {
    for (size_t i = 0; i < objects.size(); ++i) {
      const PlantObject& o = objects[i];
      if (!o.graspable) continue;
      const Eigen::Vector3d tcp = o.world_T_mark.inverse() * WorldTEe().translation();
      const double h = o.payload.height_cm;
      if (std::abs(tcp.x()) < 1.0 && std::abs(tcp.z() - 0.5 * o.payload.width_cm) < 1.5 &&
          tcp.y() > -0.5 * h && tcp.y() < 0.5 * h)
        return static_cast<int>(i);
    }
    return -1;
  }

  /// Turns in place within 5 cm of the base's current place into headings
  /// (lo, hi) meet furniture from now on (instead of those at the start).
  void BlockTurnsHere(double lo, double hi) {
    start_x_ = x_cm;
    start_y_ = y_cm;
    blocked_yaw_lo = lo;
    blocked_yaw_hi = hi;
  }

  /// Call after setting the start pose: the odometry starts there.
  void Start() {
    start_x_ = x_cm;
    start_y_ = y_cm;
    odom_x_cm = x_cm;
    odom_y_cm = y_cm;
    odom_yaw = yaw;
    start_z_.clear();
    for (const auto& o : objects) start_z_.push_back(o.world_T_mark.translation().z());
  }

  /// Fills the controller inputs for the current time.
  void FillInputs(ControllerInputs* in) {
    in->now_utime = t_us;
    in->task.fresh = false;
    if (base_report_period_s <= 0.0 || last_base_report_us_ < 0 ||
        t_us - last_base_report_us_ >= static_cast<std::int64_t>(base_report_period_s * 1e6)) {
      last_base_report_us_ = t_us;
      reported_base_ = in->base;
      reported_base_.utime = t_us;
      reported_base_.x_cm = odom_x_cm;
      reported_base_.y_cm = odom_y_cm;
      reported_base_.yaw_rad = odom_yaw;
      reported_base_.v_cm_s = v;
      reported_base_.w_rad_s = w;
      reported_base_.motors_enabled = motors_enabled;
      reported_base_.bumper = bumper_front || bumper_rear;
      reported_base_.bumper_rear = bumper_rear;
    }
    in->base = reported_base_;
    if (arm_status_alive) {
      in->arm.utime = t_us;
      for (int i = 0; i < 3; ++i) {
        ArmModuleInput& m = in->arm.modules[i];
        m.present = true;
        m.position_rad = q[i] + (arm_contact && i != 1 ? -arm_push_rad : 0.0);
        m.velocity_rad_s = qd[i];
        m.state = state[i];
        m.error_code = error[i];
      }
    }
    in->gripper.utime = t_us;
    in->gripper.width_cm = grip_width_cm;
    in->gripper.velocity_cm_s = grip_velocity;
    in->gripper.state = grip_state;
    in->gripper.object_detected = object_detected;
    // Camera frames at 30 Hz, delivered after the latency.
    if (static_cast<double>(t_us - last_frame_us) >= frame_period_s * 1e6 - 1) {
      last_frame_us = t_us;
      std::uniform_real_distribution<double> u(0, 1);
      const bool dropped = u(rng) < drop_fraction;
      if (perception_alive && !dropped) {
        pending_.emplace_back();
        Render(&pending_.back());
      }
    }
    while (!pending_.empty() &&
           static_cast<double>(t_us - pending_.front().image_utime) >= latency_s * 1e6) {
      in->detections = pending_.front();
      pending_.pop_front();
    }
  }

  void Render(DetectionsInput* d) {
    d->image_utime = t_us;
    d->image_seq = ++seq_;
    d->num_marks = 0;
    if (hide_marks) return;
    std::normal_distribution<double> noise(0.0, pixel_noise);
    const Transform cam_T_world = WorldTCam().inverse();
    for (const PlantObject& o : objects) {
      const Transform cam_T_mark = cam_T_world * o.world_T_mark;
      const double r_out = o.payload.diameter_mm / 20.0;
      double area[2] = {0, 0};
      bool visible = true;
      int outer_inside = 0;  // of the outer circle's 361 points
      for (int c = 0; c < 2 && visible; ++c) {
        const double r = c == 0 ? r_out : 0.8 * r_out;
        Eigen::Vector2d prev;
        for (int k = 0; k <= 360; ++k) {
          const double a = k * M_PI / 180.0;
          const Eigen::Vector3d p =
              cam_T_mark * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0);
          if (p.z() < 1.0) {
            visible = false;
            break;
          }
          const Eigen::Vector2d px(K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy);
          if (c == 0 &&
              (px.x() < 0 || px.y() < 0 || px.x() > K.width - 1 || px.y() > K.height - 1)) {
            if (report_cut_rings) {
              // Count what stays inside; the ring is reported cut below.
              for (int j = 0; j <= 360; ++j) {
                const double b = j * M_PI / 180.0;
                const Eigen::Vector3d q =
                    cam_T_mark * Eigen::Vector3d(r * std::cos(b), r * std::sin(b), 0);
                const Eigen::Vector2d qx(K.fx * q.x() / q.z() + K.cx, K.fy * q.y() / q.z() + K.cy);
                outer_inside += q.z() >= 1.0 && qx.x() >= 0 && qx.y() >= 0 &&
                                qx.x() <= K.width - 1 && qx.y() <= K.height - 1;
              }
            }
            visible = false;
            break;
          }
          if (k > 0) area[c] += prev.x() * px.y() - px.x() * prev.y();
          prev = px;
        }
      }
      // The detector keeps a cut ring when at least 5 of the outer boundary's
      // 16 sectors are off the border (RingDetectorConfig), and fits its
      // ellipses to the arcs it sees, so its centre is the mark's, with noise.
      if (!visible && outer_inside >= 361 * 5 / 16 && d->num_marks < kMaxMarks) {
        const Eigen::Vector3d c = cam_T_mark.translation();
        if (c.z() < 1.0) continue;
        MarkInput& m = d->marks[d->num_marks++];
        m = MarkInput{};
        m.flags = 1 | 2;  // FLAG_BORDER_CUT | FLAG_OCCLUDED
        const double r_px = K.fx * r_out / c.z();
        m.m00_px = 0.36 * M_PI * r_px * r_px * outer_inside / 361.0;
        const Eigen::Vector2d true_px(K.fx * c.x() / c.z() + K.cx, K.fy * c.y() / c.z() + K.cy);
        m.center_px = true_px + Eigen::Vector2d(noise(rng), noise(rng));
        m.center_normalized = K.NormalizedFromPixel(m.center_px);
        m.code_failed = true;
        continue;
      }
      if (!visible || d->num_marks >= kMaxMarks) continue;
      MarkInput& m = d->marks[d->num_marks++];
      m = MarkInput{};
      m.m00_px = 0.5 * (std::abs(area[0]) - std::abs(area[1]));
      if (flag_border_cut) m.flags |= 1;
      // Seen off its normal by the angle between the ray and -z_m (a small
      // ring: the outer ellipse's axis ratio is its cosine).
      m.axis_ratio =
          std::abs(cam_T_mark.translation().normalized().dot(cam_T_mark.linear().col(2)));
      const Eigen::Vector3d c = cam_T_mark.translation();
      m.center_px = Eigen::Vector2d(K.fx * c.x() / c.z() + K.cx + noise(rng),
                                    K.fy * c.y() / c.z() + K.cy + noise(rng));
      m.center_normalized = K.NormalizedFromPixel(m.center_px);
      if (m.m00_px >= decode_min_area_px) {
        m.payload = o.payload;
      } else {
        m.code_failed = true;
      }
      // A 5 x 5 grid over the code (side 0.5 D) plus nothing else: ids 100+.
      const double half_mm = 0.25 * o.payload.diameter_mm * 0.8;
      for (int r = 0; r < 5; ++r)
        for (int col = 0; col < 5; ++col) {
          const Eigen::Vector2d mm(-half_mm + col * half_mm / 2, -half_mm + r * half_mm / 2);
          const Eigen::Vector3d p = cam_T_mark * Eigen::Vector3d(mm.x() / 10, mm.y() / 10, 0);
          MarkPointInput& pt = m.points[m.num_points++];
          pt.id = 100 + r * 5 + col;
          pt.px = Eigen::Vector2d(K.fx * p.x() / p.z() + K.cx + noise(rng),
                                  K.fy * p.y() / p.z() + K.cy + noise(rng));
          pt.normalized = K.NormalizedFromPixel(pt.px);
          pt.mark_mm = mm;
        }
    }
  }

 private:
  std::deque<DetectionsInput> pending_;
  std::int64_t seq_ = 0;
  std::vector<double> start_z_;
  double start_x_ = 0.0, start_y_ = 0.0;  // where turns may be blocked
  BaseStatusInput reported_base_;         // the base's last report (base_report_period_s)
  std::int64_t last_base_report_us_ = -1;
};

inline TaskInput FetchTask(const char* name, char serial, double dx = 0, double dy = 0,
                           double dyaw = 0, std::int64_t id = 1) {
  TaskInput t;
  t.fresh = true;
  t.task_id = id;
  t.action = 1;
  t.name_length = static_cast<int>(std::strlen(name));
  std::strncpy(t.name, name, kNameCapacity - 1);
  t.serial = serial;
  t.deliver_x_cm = dx;
  t.deliver_y_cm = dy;
  t.deliver_yaw_rad = dyaw;
  return t;
}

/// Runs the closed loop: controller and plant at the controller's rate.
class Loop {
 public:
  Loop(const ServoConfig& config, LookAndMoveSolver* solver = nullptr)
      : controller(config, solver), dt(1.0 / config.rate_hz) {}

  const ControllerOutputs& Cycle() {
    plant.Integrate(out, dt);
    plant.FillInputs(&in);
    if (have_task) {
      in.task = task;
      have_task = false;
    }
    out = controller.Step(in);
    ++cycles;
    return out;
  }
  void Send(const TaskInput& t) {
    task = t;
    have_task = true;
  }
  /// Cycles until `phase` is reached or `max_s` of time passes; true if reached.
  bool RunUntil(Phase phase, double max_s) {
    const int n = static_cast<int>(max_s / dt);
    for (int i = 0; i < n; ++i) {
      Cycle();
      if (controller.phase() == phase) return true;
      if (controller.phase() == Phase::kFailed && phase != Phase::kFailed) return false;
    }
    return controller.phase() == phase;
  }

  ServoController controller;
  Plant plant;
  ControllerInputs in;
  ControllerOutputs out;
  TaskInput task;
  bool have_task = false;
  double dt;
  int cycles = 0;
};

}  // namespace vsgrasp::test
