#pragma once

// The simulated world: the MuJoCo 2.2 model of simulator/models/ (robot + scene),
// the low-level physics of the robot's actuators, and read-out of poses. No LCM and
// no driver logic here: the driver behaviour (watchdogs, ramps, error bits) lives in
// base_driver.h, powercube_module.h and gripper_model.h, which feed this class with
// setpoints every physics step.
//
// Base motion model (a documented choice): MuJoCo's track-ground contact
// is hard to make both stable and honest, so the base is a planar x / y / yaw joint
// chain (frame 0 of docs/method.md §2 on the ground under the turning centre). Every step
// the tracks, running at the driver's (v, w), push the body through generalized
// forces that are friction-limited: longitudinal |F| <= mu_long m g, lateral
// |F| <= mu_lat m g (the tracks resist sideways sliding), yaw torque limited
// likewise. The body follows (1 - slip_long) v and (1 - slip_yaw) w with a time
// constant; odometry integrates the track speeds, so odometry and truth drift apart
// by the slip, as on a real skid-steer base. Deterministic: no noise unless a
// scenario injects it.
//
// Arm: each PowerCube joint is a stiff servo (PD on the module's setpoint plus
// gravity/Coriolis feed-forward, torque-limited), as the modules' own position
// loops are. Gripper: one force-limited jaw servo; the two jaws are coupled like
// the PG70's mechanism.
//
// Units: SI inside (MuJoCo's); functions returning vsgrasp::Transform give cm, as
// the math core expects, and say so in their names.

#include <mujoco/mujoco.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/math/kinematics.h"
#include "common/math/rotation.h"

namespace vsgrasp::sim {

/// Limits and model parameters read from the <custom> numerics of
/// simulator/models/robot.xml (the single documented robot configuration).
struct RobotConfig {
  double base_max_v_m_s = 0, base_max_w_rad_s = 0;
  double base_max_acc_m_s2 = 0, base_max_wacc_rad_s2 = 0;
  double base_watchdog_s = 0;
  double base_track_mu = 0, base_lateral_mu = 0;
  double base_slip_long = 0, base_slip_yaw = 0, base_tau_s = 0;
  static constexpr int kNumModules = 4;  // M5 ids 1..4: arm_j1, theta4, theta5, theta6
  std::array<double, kNumModules> arm_max_vel_rad_s{}, arm_max_acc_rad_s2{};
  std::array<double, kNumModules> arm_soft_min_rad{}, arm_soft_max_rad{};
  std::array<double, kNumModules> arm_hard_min_rad{}, arm_hard_max_rad{};
  std::array<double, kNumModules> arm_kp{}, arm_kd{};
  double arm_tow_limit_rad = 0;
  double grip_max_width_m = 0, grip_max_speed_m_s = 0, grip_max_force_n = 0;
  double grip_kp = 0, grip_kd = 0;
};

struct BasePose2d {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

/// One mark wearing object: its texture file, payload text and printed diameter.
struct MarkInfo {
  std::string texture_file;  // e.g. "mark_cup.png" (in the model's VFS)
  std::string payload_text;
  double diameter_mm = 0;
  double margin_mm = 0;
  std::string label_geom;   // the geom that shows it, e.g. "cup_label"
  std::string object_body;  // the body it is stuck on, e.g. "cup"
};

class World {
 public:
  /// Loads `scene_file` (an MJCF in a directory whose *.xml it may include). Mark
  /// textures the scene declares in <custom> (text "mark:<file>" = payload,
  /// numeric "mark:<file>" = [diameter_mm, margin_mm]) are rendered with
  /// common/mark/mark.h and handed to MuJoCo in memory. Throws
  /// std::invalid_argument with MuJoCo's message if the model does not load.
  explicit World(const std::string& scene_file);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// The default scene: simulator/models/home.xml of this source tree.
  static std::string DefaultSceneFile();
  static std::string ModelsDirectory();

  const mjModel* model() const { return model_; }
  mjModel* mutable_model() { return model_; }
  /// The state, with the poses (bodies, geoms, sites, cameras) of its joint values:
  /// Step() leaves them to be computed here, on the first read (see UpdatePoses).
  mjData* data() {
    UpdatePoses();
    return data_;
  }
  const mjData* data() const {
    UpdatePoses();
    return data_;
  }
  const RobotConfig& config() const { return config_; }
  const std::vector<MarkInfo>& marks() const { return marks_; }

  double time_s() const { return data_->time; }
  double timestep_s() const { return model_->opt.timestep; }

  // ---- Actuator inputs, held until changed (set by the drivers every step). ----
  /// Track speeds as the motors run them (after the driver's limits).
  void SetBaseTrackSpeeds(double v_m_s, double w_rad_s);
  /// Slip ratios (0 = none); defaults from the config, scenarios may change them.
  void SetBaseSlip(double slip_long, double slip_yaw);
  /// Servo setpoint of module index i (0..3 = M5 ids 1..4).
  void SetArmSetpoint(int i, double position_rad, double velocity_rad_s);
  /// Jaw servo: target opening, opening-rate feed-forward, and force limit per jaw.
  void SetGripperServo(double width_m, double width_rate_m_s, double force_limit_n);

  /// One physics step (model timestep) with the control laws above applied.
  void Step();
  /// Computes the poses of the stepped state (mj_kinematics, mj_camlight) if a
  /// Step() left them stale; data() and every pose accessor call it. mj_step2
  /// integrates qpos but leaves the poses of the state before it, and the next
  /// mj_step1 recomputes them anyway, so they are computed only when read (for a
  /// frame at 30 Hz, the ground truth at 50 Hz): 2.2 us of a 55-60 us step.
  void UpdatePoses() const;

  // ---- State read-out. ----
  BasePose2d BasePose() const;
  /// Body-frame forward speed and yaw rate (truth).
  double BaseForwardSpeed() const;
  double BaseYawRate() const;
  double ArmPosition(int i) const;
  double ArmVelocity(int i) const;
  /// Joint torque the servo applied in the last step (Nm).
  double ArmTorque(int i) const;
  double GripperWidth() const;  // total opening between the pads (m)
  double GripperWidthRate() const;
  /// Gripping force (N) from the pads' contacts: half the sum of their normal forces
  /// (with both jaws pressing one object, the force each jaw exerts).
  double GripperContactForce() const;
  /// Force the jaw motor applied in the last step (N), what a current reading gives.
  double GripperMotorForce() const;

  /// Poses in cm (vsgrasp::Transform convention).
  Transform world_T_base_cm() const;
  Transform world_T_ee_cm() const;
  /// The OpenCV camera frame {c} (x right, y down, z optical axis).
  Transform world_T_cam_cm() const;
  /// ET_c from the model (constant; the hand-eye ground truth).
  Transform ee_T_cam_cm() const;
  Transform world_T_body_cm(const std::string& body) const;

  /// docs/method.md §2 joint vector of the simulated robot relative to the world frame used
  /// as frame 0: theta1 = atan2(y, x), d2 = |(x, y)|, theta3 = yaw + arm_j1 - theta1.
  JointVector GeneralizedJoints() const;

  /// Test/scenario helpers: set state directly and recompute kinematics.
  void SetBasePose(const BasePose2d& pose);
  void SetArmPositions(const std::array<double, 4>& q_rad);
  void SetGripperWidth(double width_m);
  void SetBodyPose(const std::string& free_body, const Eigen::Vector3d& p_m,
                   const Eigen::Quaterniond& q);
  void Forward();

  /// Objects with a free joint (cup, bottle, ...), by body name.
  std::vector<std::string> FreeBodies() const;
  /// Bumper contacts of the base: any geom of the body "base" itself (chassis,
  /// tracks, deck) touching something other than the floor (a geom named
  /// "floor", if any) and the robot. Bit 1: a contact ahead of the turning
  /// centre (front), bit 2: behind it (rear); 0 when clear.
  int BaseBumperContacts() const;
  /// True if both jaw pads touch `body`.
  bool IsHeld(const std::string& body) const;
  /// True if `body` touches anything but the jaw pads (its support, another object).
  bool TouchesOtherThanJaws(const std::string& body) const;
  /// The object frame of ground_truth_t: the body's frame moved to the centre of its
  /// bottom face (down its z by the half height of the geom named like the body).
  Transform world_T_object_bottom_cm(const std::string& body) const;
  /// The frame of the mark on `body` as printed (the controller's {m},
  /// controller/desired_grasp.h, and mark_point_t.mark_mm's axes): origin at
  /// the label's centre on its face, x right and y down as printed, z into the
  /// label. The label geom's own frame (home.xml: x the image's right, y its
  /// up, +z out of the face) turned by pi about x. Throws std::invalid_argument
  /// if `body` wears no mark.
  Transform world_T_mark_cm(const std::string& body) const;

  /// Multiplies every light's diffuse colour by `scale` (1 = as in the model).
  void SetLightScale(double scale);

  int BodyId(const std::string& name) const;  // throws std::invalid_argument
  int CameraId() const { return camera_id_; }

 private:
  void ReadConfig();
  void ApplyControls();

  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  mutable bool poses_current_ = true;  // data_'s poses are those of its qpos
  RobotConfig config_;
  std::vector<MarkInfo> marks_;
  std::vector<float> light_diffuse0_;

  int base_x_dof_ = -1, base_y_dof_ = -1, base_yaw_dof_ = -1;
  int base_x_q_ = -1, base_y_q_ = -1, base_yaw_q_ = -1;
  std::array<int, 4> arm_q_{}, arm_dof_{}, arm_act_{};
  int finger_l_q_ = -1, finger_r_q_ = -1, finger_l_dof_ = -1, finger_r_dof_ = -1;
  int finger_act_ = -1;
  int pad_l_geom_ = -1, pad_r_geom_ = -1;
  int ee_site_ = -1, base_body_ = -1, camera_id_ = -1;
  int floor_geom_ = -1;  // the geom named "floor", or -1
  double robot_mass_kg_ = 0, robot_yaw_inertia_ = 0;

  double track_v_ = 0, track_w_ = 0;
  double slip_long_ = 0, slip_yaw_ = 0;
  std::array<double, 4> arm_pos_sp_{}, arm_vel_sp_{};
  double grip_width_sp_ = 0, grip_rate_sp_ = 0, grip_force_limit_ = 0;
};

}  // namespace vsgrasp::sim
