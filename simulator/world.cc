#include "simulator/world.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "common/base/assert.h"
#include "common/io/install_layout.h"
#include "common/mark/mark.h"
#include "simulator/contact_filter.h"

namespace vsgrasp::sim {
namespace {

constexpr double kGravity = 9.81;
constexpr double kMToCm = 100.0;

int RequireId(const mjModel* m, int type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw std::invalid_argument("robot model: no element named '" + name +
                                "' (of MuJoCo object type " + std::to_string(type) + ")");
  }
  return id;
}

std::vector<double> Numeric(const mjModel* m, const std::string& name, int expected_size) {
  const int id = mj_name2id(m, mjOBJ_NUMERIC, name.c_str());
  if (id < 0 || m->numeric_size[id] != expected_size) {
    throw std::invalid_argument("robot model: custom numeric '" + name +
                                "' missing or not of size " + std::to_string(expected_size));
  }
  return std::vector<double>(m->numeric_data + m->numeric_adr[id],
                             m->numeric_data + m->numeric_adr[id] + expected_size);
}

double Clamp(double x, double limit) { return std::clamp(x, -limit, limit); }

// MuJoCo stores a body's or camera's orientation as a row-major 3x3 matrix.
Eigen::Matrix3d RowMajor3(const mjtNum* xmat) {
  Eigen::Matrix3d R;
  R << xmat[0], xmat[1], xmat[2], xmat[3], xmat[4], xmat[5], xmat[6], xmat[7], xmat[8];
  return R;
}

Transform MakeTransformCm(const mjtNum* xpos_m, const Eigen::Matrix3d& R) {
  Transform T = Transform::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(xpos_m[0], xpos_m[1], xpos_m[2]) * kMToCm;
  return T;
}

// MuJoCo's camera looks along its -z with y up; the OpenCV camera frame {c} (x
// right, y down, z forward) is that frame turned by pi about x.
const Eigen::Matrix3d kMjCamToCvCam = Eigen::Vector3d(1, -1, -1).asDiagonal();

}  // namespace

std::string World::ModelsDirectory() { return io::DataPath("simulator/models"); }
std::string World::DefaultSceneFile() { return ModelsDirectory() + "/home.xml"; }

World::World(const std::string& scene_file) {
  // Skips the narrow phase of pairs that cannot touch; the same contacts
  // (simulator/contact_filter.h).
  InstallContactFilter();
  char error[1000] = "";
  model_ = mj_loadXML(scene_file.c_str(), nullptr, error, sizeof(error));
  if (model_ == nullptr) {
    throw std::invalid_argument("cannot load scene '" + scene_file + "': " + error);
  }
  data_ = mj_makeData(model_);
  try {
    ReadConfig();
  } catch (...) {
    mj_deleteData(data_);
    mj_deleteModel(model_);
    throw;
  }
  light_diffuse0_.assign(model_->light_diffuse, model_->light_diffuse + 3 * model_->nlight);
  slip_long_ = config_.base_slip_long;
  slip_yaw_ = config_.base_slip_yaw;
  grip_force_limit_ = config_.grip_max_force_n;
  grip_width_sp_ = GripperWidth();
  mj_forward(model_, data_);
}

World::~World() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void World::ReadConfig() {
  const mjModel* m = model_;
  RobotConfig& c = config_;
  auto scalar = [&](const char* name) { return Numeric(m, name, 1)[0]; };
  c.base_max_v_m_s = scalar("base_max_v");
  c.base_max_w_rad_s = scalar("base_max_w");
  c.base_max_acc_m_s2 = scalar("base_max_acc");
  c.base_max_wacc_rad_s2 = scalar("base_max_wacc");
  c.base_watchdog_s = scalar("base_watchdog_s");
  c.base_track_mu = scalar("base_track_mu");
  c.base_lateral_mu = scalar("base_lateral_mu");
  c.base_slip_long = scalar("base_slip_long");
  c.base_slip_yaw = scalar("base_slip_yaw");
  c.base_tau_s = scalar("base_tau_s");
  auto four = [&](const char* name, std::array<double, 4>& out) {
    const std::vector<double> v = Numeric(m, name, 4);
    std::copy(v.begin(), v.end(), out.begin());
  };
  four("arm_max_vel", c.arm_max_vel_rad_s);
  four("arm_max_acc", c.arm_max_acc_rad_s2);
  four("arm_soft_min", c.arm_soft_min_rad);
  four("arm_soft_max", c.arm_soft_max_rad);
  four("arm_kp", c.arm_kp);
  four("arm_kd", c.arm_kd);
  c.arm_tow_limit_rad = scalar("arm_tow_limit");
  c.grip_max_width_m = scalar("grip_max_width");
  c.grip_max_speed_m_s = scalar("grip_max_speed");
  c.grip_max_force_n = scalar("grip_max_force");
  c.grip_kp = scalar("grip_kp");
  c.grip_kd = scalar("grip_kd");

  auto joint = [&](const char* name, int* q, int* dof) {
    const int j = RequireId(m, mjOBJ_JOINT, name);
    *q = m->jnt_qposadr[j];
    *dof = m->jnt_dofadr[j];
    return j;
  };
  joint("base_x", &base_x_q_, &base_x_dof_);
  joint("base_y", &base_y_q_, &base_y_dof_);
  joint("base_yaw", &base_yaw_q_, &base_yaw_dof_);
  const char* arm_joints[4] = {"arm_j1", "theta4", "theta5", "theta6"};
  for (int i = 0; i < 4; ++i) {
    const int j = joint(arm_joints[i], &arm_q_[i], &arm_dof_[i]);
    arm_act_[i] = RequireId(m, mjOBJ_ACTUATOR, arm_joints[i]);
    c.arm_hard_min_rad[i] = m->jnt_range[2 * j];
    c.arm_hard_max_rad[i] = m->jnt_range[2 * j + 1];
    VSGRASP_THROW_UNLESS(c.arm_hard_min_rad[i] <= c.arm_soft_min_rad[i] &&
                         c.arm_soft_max_rad[i] <= c.arm_hard_max_rad[i]);
  }
  joint("finger_l", &finger_l_q_, &finger_l_dof_);
  joint("finger_r", &finger_r_q_, &finger_r_dof_);
  finger_act_ = RequireId(m, mjOBJ_ACTUATOR, "finger");
  pad_l_geom_ = RequireId(m, mjOBJ_GEOM, "pad_l");
  pad_r_geom_ = RequireId(m, mjOBJ_GEOM, "pad_r");
  ee_site_ = RequireId(m, mjOBJ_SITE, "ee");
  base_body_ = RequireId(m, mjOBJ_BODY, "base");
  floor_geom_ = mj_name2id(m, mjOBJ_GEOM, "floor");  // -1 if the scene has none
  camera_id_ = RequireId(m, mjOBJ_CAMERA, "eye_in_hand");

  // Marks: paint each declared mark into its blank texture (see home.xml).
  for (int t = 0; t < m->ntext; ++t) {
    const std::string name = mj_id2name(m, mjOBJ_TEXT, t);
    if (name.rfind("mark:", 0) != 0) continue;
    MarkInfo info;
    info.object_body = name.substr(5);
    info.payload_text = std::string(m->text_data + m->text_adr[t],
                                    strnlen(m->text_data + m->text_adr[t], m->text_size[t]));
    const std::vector<double> dims = Numeric(m, name, 2);
    info.diameter_mm = dims[0];
    info.margin_mm = dims[1];
    info.texture_file = "mark_" + info.object_body;
    info.label_geom = info.object_body + "_label";
    RequireId(m, mjOBJ_BODY, info.object_body);
    const int geom = RequireId(m, mjOBJ_GEOM, info.label_geom);
    const int tex = RequireId(m, mjOBJ_TEXTURE, info.texture_file);
    MarkSpec spec;
    spec.diameter_mm = info.diameter_mm;
    spec.margin_mm = info.margin_mm;
    spec.code = MarkCode::kQr;
    spec.payload_text = info.payload_text;
    ValidateMarkSpec(spec);
    const double side_mm = MarkLabelSideMm(spec);
    // The label geom must be printed at true scale: its face is the label.
    if (std::abs(2000.0 * model_->geom_size[3 * geom] - side_mm) > 0.1 ||
        std::abs(2000.0 * model_->geom_size[3 * geom + 1] - side_mm) > 0.1) {
      throw std::invalid_argument(
          "mark on '" + info.object_body + "': label geom side " +
          std::to_string(2000.0 * model_->geom_size[3 * geom]) +
          " mm differs from diameter + 2 margin = " + std::to_string(side_mm) + " mm");
    }
    const int w = m->tex_width[tex], h = m->tex_height[tex];
    VSGRASP_THROW_UNLESS(w == h && m->tex_type[tex] == mjTEXTURE_2D);
    cv::Mat bgr = RenderMark(spec, w / side_mm, 4);
    if (bgr.cols != w) cv::resize(bgr, bgr, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    // tex_rgb holds rows top-down, as MuJoCo's PNG loader stores them: the image's
    // top row lands at the label's +y edge (checked by the camera renderer test).
    VSGRASP_DEMAND(rgb.isContinuous());
    std::memcpy(model_->tex_rgb + m->tex_adr[tex], rgb.data, static_cast<size_t>(3 * w * h));
    marks_.push_back(info);
  }

  robot_mass_kg_ = m->body_subtreemass[base_body_];
}

void World::SetBaseTrackSpeeds(double v_m_s, double w_rad_s) {
  track_v_ = v_m_s;
  track_w_ = w_rad_s;
}

void World::SetBaseSlip(double slip_long, double slip_yaw) {
  VSGRASP_THROW_UNLESS(slip_long >= 0 && slip_long < 1 && slip_yaw >= 0 && slip_yaw < 1);
  slip_long_ = slip_long;
  slip_yaw_ = slip_yaw;
}

void World::SetArmSetpoint(int i, double position_rad, double velocity_rad_s) {
  VSGRASP_DEMAND(i >= 0 && i < 4);
  arm_pos_sp_[i] = position_rad;
  arm_vel_sp_[i] = velocity_rad_s;
}

void World::SetGripperServo(double width_m, double width_rate_m_s, double force_limit_n) {
  grip_width_sp_ = std::clamp(width_m, 0.0, config_.grip_max_width_m);
  grip_rate_sp_ = width_rate_m_s;
  grip_force_limit_ = std::clamp(force_limit_n, 0.0, config_.grip_max_force_n);
}

void World::ApplyControls() {
  const mjModel* m = model_;
  mjData* d = data_;
  // Base: friction-limited track forces (see the header).
  const double yaw = d->qpos[base_yaw_q_];
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double xd = d->qvel[base_x_dof_], yd = d->qvel[base_y_dof_];
  const double v_fwd = c * xd + s * yd, v_lat = -s * xd + c * yd;
  const double mass = d->qM[m->dof_Madr[base_x_dof_]];
  const double yaw_inertia = d->qM[m->dof_Madr[base_yaw_dof_]];
  const double tau = config_.base_tau_s;
  const double weight = robot_mass_kg_ * kGravity;
  const double f_fwd =
      Clamp(mass * ((1.0 - slip_long_) * track_v_ - v_fwd) / tau, config_.base_track_mu * weight);
  const double f_lat = Clamp(-mass * v_lat / tau, config_.base_lateral_mu * weight);
  // Turning torque limit: both tracks at their friction limit, at half the track
  // spacing (0.215 m in robot.xml) [assumed]; skid-steer turning needs it.
  const double t_yaw =
      Clamp(yaw_inertia * ((1.0 - slip_yaw_) * track_w_ - d->qvel[base_yaw_dof_]) / tau,
            config_.base_track_mu * weight * 0.215);
  d->qfrc_applied[base_x_dof_] = c * f_fwd - s * f_lat;
  d->qfrc_applied[base_y_dof_] = s * f_fwd + c * f_lat;
  d->qfrc_applied[base_yaw_dof_] = t_yaw;

  // Arm: stiff PD servo on the module setpoints + bias (gravity, Coriolis) feed-forward.
  for (int i = 0; i < 4; ++i) {
    const int dof = arm_dof_[i];
    const double torque = config_.arm_kp[i] * (arm_pos_sp_[i] - d->qpos[arm_q_[i]]) +
                          config_.arm_kd[i] * (arm_vel_sp_[i] - d->qvel[dof]) + d->qfrc_bias[dof];
    const int a = arm_act_[i];
    d->ctrl[a] = std::clamp(torque, m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1]);
  }

  // Gripper: the motor drives jaw l; the coupling carries jaw r. The motor force is
  // the gripping force (the sum over both jaws, Schunk's definition), limited by the
  // commanded force: closing on an object therefore squeezes it with that force.
  const double width = GripperWidth();
  const double rate = GripperWidthRate();
  const double f = config_.grip_kp * (grip_width_sp_ - width) +
                   config_.grip_kd * (grip_rate_sp_ - rate) + d->qfrc_bias[finger_l_dof_] +
                   d->qfrc_bias[finger_r_dof_];
  d->ctrl[finger_act_] = Clamp(f, grip_force_limit_);
}

void World::Step() {
  // mj_step1 computes the state-dependent quantities (mass matrix, bias forces) the
  // control laws need for this very state; mj_step2 integrates.
  mj_step1(model_, data_);
  ApplyControls();
  mj_step2(model_, data_);
  // mj_step2 integrates qpos but leaves the poses (xpos, geom and camera poses)
  // of the state before it; UpdatePoses() recomputes them when they are read, so
  // the ground truth and the rendered image describe the same instant as the
  // joint values (left as mj_step2 leaves them, they would lag by one physics
  // step: up to 1.7 mm / 0.3 deg of camera motion).
  poses_current_ = false;
}

void World::UpdatePoses() const {
  if (poses_current_) return;
  mj_kinematics(model_, data_);
  // The cameras' poses (cam_xpos, cam_xmat: the rendered view and world_T_cam)
  // come from mj_camlight, not mj_kinematics: without it the image would show
  // the geoms of the new state from the camera of the one before.
  mj_camlight(model_, data_);
  poses_current_ = true;
}

BasePose2d World::BasePose() const {
  return {data_->qpos[base_x_q_], data_->qpos[base_y_q_], data_->qpos[base_yaw_q_]};
}

double World::BaseForwardSpeed() const {
  const double yaw = data_->qpos[base_yaw_q_];
  return std::cos(yaw) * data_->qvel[base_x_dof_] + std::sin(yaw) * data_->qvel[base_y_dof_];
}

double World::BaseYawRate() const { return data_->qvel[base_yaw_dof_]; }
double World::ArmPosition(int i) const { return data_->qpos[arm_q_.at(i)]; }
double World::ArmVelocity(int i) const { return data_->qvel[arm_dof_.at(i)]; }
double World::ArmTorque(int i) const { return data_->ctrl[arm_act_.at(i)]; }
double World::GripperWidth() const { return data_->qpos[finger_l_q_] + data_->qpos[finger_r_q_]; }
double World::GripperWidthRate() const {
  return data_->qvel[finger_l_dof_] + data_->qvel[finger_r_dof_];
}

double World::GripperContactForce() const {
  double sum = 0;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    const bool pad = con.geom1 == pad_l_geom_ || con.geom2 == pad_l_geom_ ||
                     con.geom1 == pad_r_geom_ || con.geom2 == pad_r_geom_;
    if (!pad) continue;
    mjtNum force[6];
    mj_contactForce(model_, data_, i, force);
    sum += std::abs(force[0]);
  }
  // Schunk's gripping force is the sum over the jaws; with both jaws pressing the
  // object equally each carries half.
  return sum / 2.0;
}

double World::GripperMotorForce() const { return data_->ctrl[finger_act_]; }

Transform World::world_T_base_cm() const {
  UpdatePoses();
  return MakeTransformCm(data_->xpos + 3 * base_body_, RowMajor3(data_->xmat + 9 * base_body_));
}

Transform World::world_T_ee_cm() const {
  UpdatePoses();
  return MakeTransformCm(data_->site_xpos + 3 * ee_site_,
                         RowMajor3(data_->site_xmat + 9 * ee_site_));
}

Transform World::world_T_cam_cm() const {
  UpdatePoses();
  return MakeTransformCm(data_->cam_xpos + 3 * camera_id_,
                         RowMajor3(data_->cam_xmat + 9 * camera_id_) * kMjCamToCvCam);
}

Transform World::ee_T_cam_cm() const { return world_T_ee_cm().inverse() * world_T_cam_cm(); }

Transform World::world_T_body_cm(const std::string& body) const {
  UpdatePoses();
  const int b = BodyId(body);
  return MakeTransformCm(data_->xpos + 3 * b, RowMajor3(data_->xmat + 9 * b));
}

JointVector World::GeneralizedJoints() const {
  const BasePose2d base = BasePose();
  JointVector q;
  const double theta1 = std::atan2(base.y_m, base.x_m);
  q << theta1, std::hypot(base.x_m, base.y_m) * kMToCm,
      WrapAngle(base.yaw_rad + ArmPosition(0) - theta1), ArmPosition(1), ArmPosition(2),
      ArmPosition(3);
  return q;
}

void World::SetBasePose(const BasePose2d& pose) {
  data_->qpos[base_x_q_] = pose.x_m;
  data_->qpos[base_y_q_] = pose.y_m;
  data_->qpos[base_yaw_q_] = pose.yaw_rad;
  data_->qvel[base_x_dof_] = data_->qvel[base_y_dof_] = data_->qvel[base_yaw_dof_] = 0;
  Forward();
}

void World::SetArmPositions(const std::array<double, 4>& q_rad) {
  for (int i = 0; i < 4; ++i) {
    data_->qpos[arm_q_[i]] = q_rad[i];
    data_->qvel[arm_dof_[i]] = 0;
    arm_pos_sp_[i] = q_rad[i];
    arm_vel_sp_[i] = 0;
  }
  Forward();
}

void World::SetGripperWidth(double width_m) {
  const double half = std::clamp(width_m, 0.0, config_.grip_max_width_m) / 2.0;
  data_->qpos[finger_l_q_] = data_->qpos[finger_r_q_] = half;
  data_->qvel[finger_l_dof_] = data_->qvel[finger_r_dof_] = 0;
  grip_width_sp_ = 2.0 * half;
  grip_rate_sp_ = 0;
  Forward();
}

void World::SetBodyPose(const std::string& free_body, const Eigen::Vector3d& p_m,
                        const Eigen::Quaterniond& q) {
  const int b = BodyId(free_body);
  const int j = model_->body_jntadr[b];
  VSGRASP_THROW_UNLESS(j >= 0 && model_->jnt_type[j] == mjJNT_FREE);
  mjtNum* qpos = data_->qpos + model_->jnt_qposadr[j];
  const Eigen::Quaterniond qn = q.normalized();
  qpos[0] = p_m.x();
  qpos[1] = p_m.y();
  qpos[2] = p_m.z();
  qpos[3] = qn.w();
  qpos[4] = qn.x();
  qpos[5] = qn.y();
  qpos[6] = qn.z();
  std::fill(data_->qvel + model_->jnt_dofadr[j], data_->qvel + model_->jnt_dofadr[j] + 6, 0.0);
  Forward();
}

void World::Forward() {
  mj_forward(model_, data_);
  poses_current_ = true;
}

std::vector<std::string> World::FreeBodies() const {
  std::vector<std::string> out;
  for (int j = 0; j < model_->njnt; ++j) {
    if (model_->jnt_type[j] == mjJNT_FREE)
      out.push_back(mj_id2name(model_, mjOBJ_BODY, model_->jnt_bodyid[j]));
  }
  return out;
}

bool World::IsHeld(const std::string& body) const {
  const int b = BodyId(body);
  bool left = false, right = false;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    for (int side = 0; side < 2; ++side) {
      const int pad = side == 0 ? con.geom1 : con.geom2;
      const int other = side == 0 ? con.geom2 : con.geom1;
      if (model_->geom_bodyid[other] != b) continue;
      if (pad == pad_l_geom_) left = true;
      if (pad == pad_r_geom_) right = true;
    }
  }
  return left && right;
}

bool World::TouchesOtherThanJaws(const std::string& body) const {
  const int b = BodyId(body);
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    const int b1 = model_->geom_bodyid[con.geom1], b2 = model_->geom_bodyid[con.geom2];
    if (b1 != b && b2 != b) continue;
    const int other = b1 == b ? con.geom2 : con.geom1;
    if (other != pad_l_geom_ && other != pad_r_geom_) return true;
  }
  return false;
}

int World::BaseBumperContacts() const {
  const int floor = floor_geom_;
  // The base frame from the planar joints (the body "base" has no offset in
  // robot.xml), so this per-step check needs no pose update.
  const BasePose2d pose = BasePose();
  Transform world_T_base = Transform::Identity();
  world_T_base.linear() =
      Eigen::AngleAxisd(pose.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  world_T_base.translation() = Eigen::Vector3d(pose.x_m, pose.y_m, 0.0) * kMToCm;
  const Transform base_T_world = world_T_base.inverse();
  int bits = 0;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    const bool on_base1 = model_->geom_bodyid[c.geom1] == base_body_;
    const bool on_base2 = model_->geom_bodyid[c.geom2] == base_body_;
    if (on_base1 == on_base2) continue;  // neither, or (never) both
    const int other = on_base1 ? c.geom2 : c.geom1;
    if (other == floor) continue;
    // Robot geoms never collide with each other (robot.xml), so the other is the world's.
    const Eigen::Vector3d p =
        base_T_world * (100.0 * Eigen::Vector3d(c.pos[0], c.pos[1], c.pos[2]));
    bits |= p.x() >= 0.0 ? 1 : 2;
  }
  return bits;
}

Transform World::world_T_mark_cm(const std::string& body) const {
  UpdatePoses();
  for (const MarkInfo& mark : marks_) {
    if (mark.object_body != body) continue;
    const int g = mj_name2id(model_, mjOBJ_GEOM, mark.label_geom.c_str());
    // The face the texture is on is the geom's +z face, half its thickness out.
    const Eigen::Matrix3d R = RowMajor3(data_->geom_xmat + 9 * g);
    const Eigen::Vector3d face_m =
        Eigen::Vector3d(data_->geom_xpos[3 * g], data_->geom_xpos[3 * g + 1],
                        data_->geom_xpos[3 * g + 2]) +
        R.col(2) * model_->geom_size[3 * g + 2];
    Transform T = Transform::Identity();
    T.linear() = R * RotX(M_PI);
    T.translation() = 100.0 * face_m;
    return T;
  }
  throw std::invalid_argument("no mark on body '" + body + "'");
}

Transform World::world_T_object_bottom_cm(const std::string& body) const {
  Transform T = world_T_body_cm(body);
  const int g = mj_name2id(model_, mjOBJ_GEOM, body.c_str());
  if (g < 0) return T;
  double half_height_m = 0;
  switch (model_->geom_type[g]) {
    case mjGEOM_SPHERE:
      half_height_m = model_->geom_size[3 * g];
      break;
    case mjGEOM_CYLINDER:
    case mjGEOM_CAPSULE:
      half_height_m = model_->geom_size[3 * g + 1];
      break;
    case mjGEOM_BOX:
      half_height_m = model_->geom_size[3 * g + 2];
      break;
    default:
      break;
  }
  // The geom may sit off the body origin (pos in its body); the bottom face centre is
  // the geom centre minus half its height along the body's z.
  const Eigen::Vector3d geom_in_body(model_->geom_pos[3 * g], model_->geom_pos[3 * g + 1],
                                     model_->geom_pos[3 * g + 2]);
  T.translation() +=
      T.linear() * (100.0 * geom_in_body - Eigen::Vector3d(0, 0, 100.0 * half_height_m));
  return T;
}

void World::SetLightScale(double scale) {
  VSGRASP_THROW_UNLESS(std::isfinite(scale) && scale >= 0);
  for (size_t i = 0; i < light_diffuse0_.size(); ++i) {
    model_->light_diffuse[i] = static_cast<float>(light_diffuse0_[i] * scale);
  }
}

int World::BodyId(const std::string& name) const {
  const int id = mj_name2id(model_, mjOBJ_BODY, name.c_str());
  if (id < 0) throw std::invalid_argument("no body named '" + name + "' in the scene");
  return id;
}

}  // namespace vsgrasp::sim
