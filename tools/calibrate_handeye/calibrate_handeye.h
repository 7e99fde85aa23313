#pragma once

// Active calibration (the reference's "active vision" step, docs/method.md §3 and §5):
// the arm visits known joint configurations with the base still, the camera
// images a fixed checkerboard at each, and from those views this library fits
// the intrinsics (Zhang, tools/calibrate_camera) and the hand-eye transform
// ee_T_cam (common/handeye_opencv/handeye_opencv.h, every method), then judges whether the
// result is good enough to write and, if not, which movements to add.
//
// No I/O: vsgrasp-calibrate-handeye (calibrate_handeye_main.cc) drives the arm
// over LCM and hands the views here; tests call it on rendered views.

#include <array>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/handeye_opencv/handeye_opencv.h"
#include "common/math/rotation.h"
#include "tools/calibrate_camera/calibrate_camera.h"

namespace vsgrasp::handeye_cal {

/// The arm's four PowerCube modules (M5 ids 1..4): arm_j1 (vertical, coincident
/// with docs/method.md's theta3, held at its start by the servo controller but moved
/// here for a rotation about a third axis), theta4, theta5, theta6. rad.
using ArmJoints = std::array<double, 4>;
inline constexpr std::array<int, 4> kModuleIds = {1, 2, 3, 4};

/// 0T_E of docs/method.md §2 with the base still: q = (0, 0, j1, theta4, theta5,
/// theta6). The base part is the same for every view, so it cancels in the
/// motions A_i = EiT_E that the hand-eye methods use.
Transform BaseTEeOfArm(const ArmJoints& joints);

/// The configurations to visit. Relative ones are offsets from the arm's
/// configuration when the tool starts (the board in view, about 25 cm in front of
/// the camera): the default set is relative, so it works wherever the arm starts
/// with the board so placed.
struct MovementSet {
  bool relative = true;
  std::vector<ArmJoints> configurations;
};

/// 24 offsets chosen (tools/calibrate_handeye/README.md) to keep the 4 x 4 board
/// in view from 24-33 cm while turning the end-effector up to 15 deg about axes
/// that span all three directions (the square roots of the eigenvalues of
/// sum(angle^2 axis axis^T) are 12, 19 and 37 deg).
MovementSet DefaultMovements();

/// {"relative": bool (default true), "configurations": [[j1, t4, t5, t6], ...]}
/// (rad; at least 2). Unknown keys, wrong counts and non-finite values are
/// errors: throws cli::CliError naming the key.
MovementSet MovementsFromJson(const nlohmann::json& j);

/// The joint targets: each configuration, plus `start` when relative.
std::vector<ArmJoints> Targets(const MovementSet& set, const ArmJoints& start);

/// One captured view: the joints measured while the image was taken.
struct BoardView {
  std::string name;
  ArmJoints joints{};
  cv::Mat image;  // 8-bit grey or BGR
};

struct Settings {
  CheckerboardSpec board{3, 3, 22.0};  // docs/method.md §5: 4 x 4 squares of 22 mm
  CalibrationOptions intrinsics;       // Zhang (distortion model, max RMS)
  HandEyeOptions handeye;
  /// Acceptance: the pairwise residuals of the answer (HandEyeResidual, RMS).
  double max_rotation_residual_rad = 0.3 * M_PI / 180.0;
  double max_translation_residual_cm = 0.3;
  /// Acceptance: the reprojection RMS of the joint fit (every corner, px).
  double max_joint_rms_px = 1.0;
  /// Acceptance: the leave-one-view-out (jackknife) standard error of ee_T_cam.
  /// What the controller can live with; the simulator's run gives 0.08 deg, 0.13 mm.
  double max_rotation_std_rad = 0.2 * M_PI / 180.0;
  double max_translation_std_cm = 0.15;
  /// Acceptance: every direction of the camera offset must be observed: the
  /// smallest singular value of the stacked (I - RA_i) (docs/method.md §3's translation
  /// system) at least this (a rotation by theta about an axis perpendicular to a
  /// direction contributes 2 sin(theta / 2) to it).
  double min_translation_observability = 0.25;
  /// Views whose board pose disagrees with the arm's motion by more than this
  /// (rotation angle of B_i against A_i) are dropped as misdetections.
  double max_view_angle_mismatch_rad = 3.0 * M_PI / 180.0;
  int min_views = 6;
};

struct ViewReport {
  std::string name;
  bool used = false;
  std::string reject_reason;
  double rms_px = 0;                               // reprojection RMS (Zhang), when found
  Transform cam_T_target = Transform::Identity();  // cm, when used
  Transform base_T_ee = Transform::Identity();
};

struct Result {
  bool accepted = false;
  std::vector<std::string> problems;  // why not accepted (empty when accepted)
  std::vector<std::string> advice;    // what to add or change
  CalibrationResult intrinsics;       // Zhang alone: the starting point
  bool handeye_solved = false;
  /// The answer: intrinsics, ee_T_cam and the board's pose fitted together to
  /// every corner of every view (maximum likelihood; see RefineJointly in the .cc).
  CameraModel camera;
  Transform ee_T_cam = Transform::Identity();
  Transform base_T_target = Transform::Identity();
  double joint_rms_px = 0;
  HandEyeResidual residual;  // of ee_T_cam on the board poses the joint intrinsics give
  /// Every hand-eye method of common/handeye_opencv/handeye_opencv.h on those board poses.
  HandEyeResult handeye;
  double rotation_std_rad = 0, translation_std_cm = 0;  // jackknife, when solved
  double translation_observability = 0;
  std::vector<ViewReport> views;
};

/// Zhang on every view, the board pose of each (solvePnP with the fitted
/// intrinsics; the symmetries of the board resolved against the arm's motion),
/// every hand-eye method, then intrinsics, ee_T_cam and the board pose refined
/// together on the reprojection error, the jackknife, and the verdict.
/// Throws std::invalid_argument only for bad settings.
Result Calibrate(const std::vector<BoardView>& views, const Settings& settings);

/// The hand-eye file perception and controller read with --handeye
/// ({"ee_T_cam": POSE, ...} as vsgrasp-handeye prints it, plus the views and the
/// verdict).
nlohmann::json HandEyeFileJson(const Result& result);

/// Unit axis (in {E} at `joints`) of each module's rotation: how a movement of
/// module k turns the end-effector. Used for the advice.
std::array<Eigen::Vector3d, 4> ModuleAxesInEe(const ArmJoints& joints);

}  // namespace vsgrasp::handeye_cal
