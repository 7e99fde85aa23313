#include "controller/servo_settings.h"

#include <cmath>
#include <limits>
#include <utility>

#include "common/io/cli.h"

namespace vsgrasp {
namespace {

using settings::Range;
using settings::SettingsError;
using settings::SettingsTable;

// Bounds shared by many keys. They reject what cannot be meant (a negative
// time, a zero gain); what is sensible within them is the settings' business.
constexpr double kInf = std::numeric_limits<double>::max();
constexpr Range kPositive{1e-9, kInf};
constexpr Range kNonNegative{0, kInf};
constexpr Range kTimeout{1e-3, 3600};         // s
constexpr Range kAngle{-2 * M_PI, 2 * M_PI};  // rad
constexpr Range kFraction{0, 1};
constexpr Range kCount{0, 1000};

template <class T>
using Table = SettingsTable<T>;

// A fixed-size vector field as a list of N numbers in `range`.
template <class T, class V>
void AddVector(Table<T>& t, const std::string& key, V T::*field, Range range,
               const std::string& unit, const std::string& doc) {
  t.Custom(
      key,
      [field, range](const settings::Tree& v, T* out, const std::string& path) {
        V value = out->*field;
        const int n = static_cast<int>(value.size());
        if (!v.is_array() || static_cast<int>(v.size()) != n) {
          throw SettingsError(path + ": expected a list of " + std::to_string(n) + " numbers");
        }
        for (int i = 0; i < n; ++i) {
          value[i] = Table<T>::ReadNumber(v[i], range, path + "[" + std::to_string(i) + "]");
        }
        out->*field = value;
      },
      [field](const T& in) {
        settings::Tree out = settings::Tree::array();
        for (int i = 0; i < static_cast<int>((in.*field).size()); ++i)
          out.push_back((in.*field)[i]);
        return out;
      },
      unit, doc);
}

Table<CameraIntrinsics> CameraTable() {
  using C = CameraIntrinsics;
  Table<C> t;
  t.Number("fx", &C::fx, kPositive, "px", "focal length along x");
  t.Number("fy", &C::fy, kPositive, "px", "focal length along y");
  t.Number("cx", &C::cx, {-1e5, 1e5}, "px", "principal point, x");
  t.Number("cy", &C::cy, {-1e5, 1e5}, "px", "principal point, y");
  t.Integer("width", &C::width, {1, 100000}, "px", "image width");
  t.Integer("height", &C::height, {1, 100000}, "px", "image height");
  return t;
}

Table<ApproachGains> GainsTable() {
  using C = ApproachGains;
  Table<C> t;
  t.Number("alpha", &C::alpha, {1e-6, 10}, "",
           "the switch to LOOK at m00 = alpha m00* (docs/method.md §4.1)");
  t.Number("lambda1", &C::lambda1, kNonNegative, "m per time unit",
           "forward drive gain lambda1: the d2 rate is -lambda1 sgn(e2) (docs/method.md §4.1)");
  t.Number("lambda", &C::lambda, kNonNegative, "1 per time unit",
           "centring gain lambda: e1 decays as exp(-lambda t / time_unit_s)");
  t.Number("desired_depth_cm", &C::desired_depth_cm, kPositive, "cm",
           "Z*, the depth guess at the desired pose (used when depth_from_desired_grasp is false)");
  t.Number("time_unit_s", &C::time_unit_s, kPositive, "s",
           "the reading of the reference's time unit");
  t.Number("forward_speed_cm_s", &C::forward_speed_cm_s, kNonNegative, "cm/s",
           "an explicit forward speed; 0 uses lambda1");
  return t;
}

void ReadForces(const settings::Tree& v, GraspConfig* c, const std::string& path) {
  static const char* kNames[5] = {"H", "L", "M", "S", "T"};
  if (!v.is_object()) throw SettingsError(path + ": expected {H: N, L: N, M: N, S: N, T: N}");
  for (auto it = v.begin(); it != v.end(); ++it) {
    int i = 0;
    while (i < 5 && it.key() != kNames[i]) ++i;
    if (i == 5)
      throw SettingsError(path + "." + it.key() + ": unknown setting (known here: H, L, M, S, T)");
    c->force_n[i] = Table<GraspConfig>::ReadNumber(it.value(), {0, 1000}, path + "." + it.key());
  }
}

settings::Tree WriteForces(const GraspConfig& c) {
  return {{"H", c.force_n[0]},
          {"L", c.force_n[1]},
          {"M", c.force_n[2]},
          {"S", c.force_n[3]},
          {"T", c.force_n[4]}};
}

Table<GraspStyle> StyleTable() {
  using C = GraspStyle;
  Table<C> t;
  t.Number("pitch_rad", &C::pitch_rad, kAngle, "rad", "the approach axis pitched down by this");
  t.Flag("x_e_along_mark_x", &C::x_e_along_mark_x, "the jaws close along +x_m (false: -x_m)");
  t.Number("roll_rad", &C::roll_rad, kAngle, "rad", "roll about the approach axis");
  return t;
}

Table<MarkPlacement> PlacementTable() {
  Table<MarkPlacement> t;
  t.Number("mark_height_fraction", &MarkPlacement::mark_height_fraction, kFraction, "of the height",
           "the mark's centre sits at this fraction of the object's height");
  return t;
}

Table<GraspConfig> GraspTable() {
  using C = GraspConfig;
  Table<C> t;
  t.Section("placement", &C::placement, PlacementTable(), "where marks are stuck on objects");
  t.Number("default_diameter_mm", &C::default_diameter_mm, kPositive, "mm",
           "ring diameter D assumed when the payload is the canonical form (no ;v1;D)");
  t.Number("standoff_cm", &C::standoff_cm, kPositive, "cm",
           "the pre-grasp: the grasp pose backed off this far along -z_m");
  t.Number("max_standoff_cm", &C::max_standoff_cm, kPositive, "cm",
           "... grown in 1 cm steps up to this until the ring is in view at c*");
  t.Number("upper_fraction", &C::upper_fraction, kFraction, "of the height",
           "grasp height of operation position u (upper)");
  t.Number("middle_fraction", &C::middle_fraction, kFraction, "of the height", "... m (middle)");
  t.Number("bottom_fraction", &C::bottom_fraction, kFraction, "of the height", "... b (bottom)");
  t.Number("clearance_cm", &C::clearance_cm, kNonNegative, "cm",
           "the jaws open to the object's length plus this (capped at the widest opening)");
  t.Number("gripper_max_width_cm", &C::gripper_max_width_cm, kPositive, "cm",
           "the jaws' widest opening");
  t.Number("min_clearance_cm", &C::min_clearance_cm, kNonNegative, "cm",
           "an object needs at least this much room left at the widest opening");
  t.Custom("force_n", ReadForces, WriteForces, "N",
           "grip force per operation force letter of the payload");
  t.List("candidate_styles", &C::candidate_styles, StyleTable(),
         "grasp styles tried in order (SelectGraspStyle): approach pitch, jaw direction, roll");
  t.Number("refine_pitch_step_rad", &C::refine_pitch_step_rad, {0, 1}, "rad",
           "the best style's pitch is refined within +- this (0: the grid's pitch)");
  t.Number("image_margin_px", &C::image_margin_px, kNonNegative, "px",
           "the mark must stay this far inside the image at c*");
  return t;
}

Table<ModuleLimits> ModuleTable() {
  using C = ModuleLimits;
  Table<C> t;
  t.Number("min_position_rad", &C::min_position_rad, kAngle, "rad", "lowest position");
  t.Number("max_position_rad", &C::max_position_rad, kAngle, "rad", "highest position");
  t.Number("max_velocity_rad_s", &C::max_velocity_rad_s, kPositive, "rad/s", "velocity limit");
  t.Number("max_acceleration_rad_s2", &C::max_acceleration_rad_s2, kPositive, "rad/s^2",
           "acceleration limit");
  return t;
}

void CheckModule(const ModuleLimits& m, const std::string& path) {
  if (!(m.min_position_rad < m.max_position_rad)) {
    throw SettingsError(path + ": min_position_rad must be below max_position_rad");
  }
}

Table<PowercubeLimits> ArmLimitsTable() {
  using C = PowercubeLimits;
  Table<C> t;
  t.List("modules", &C::modules, ModuleTable(),
         "limits of theta4, theta5, theta6 (M5 ids 2, 3, 4), as the modules report them",
         CheckModule);
  t.Number("position_margin_rad", &C::position_margin_rad, {0, 1}, "rad",
           "the controller stays this far inside the position limits");
  t.Number("rate_fraction", &C::rate_fraction, {1e-3, 1}, "",
           "... and below this fraction of the velocity and acceleration limits");
  return t;
}

Table<BaseLimits> BaseLimitsTable() {
  using C = BaseLimits;
  Table<C> t;
  t.Number("max_v_cm_s", &C::max_v_cm_s, kPositive, "cm/s", "base speed limit");
  t.Number("max_w_rad_s", &C::max_w_rad_s, kPositive, "rad/s", "base turn rate limit");
  t.Number("max_acc_cm_s2", &C::max_acc_cm_s2, kPositive, "cm/s^2", "base acceleration limit");
  t.Number("max_wacc_rad_s2", &C::max_wacc_rad_s2, kPositive, "rad/s^2", "turn acceleration limit");
  return t;
}

Table<BaseMotionConfig> MotionTable() {
  using C = BaseMotionConfig;
  Table<C> t;
  t.Number("turn_gain_per_s", &C::turn_gain_per_s, kPositive, "1/s",
           "turning in place: w = gain * yaw error");
  t.Number("drive_gain_per_s", &C::drive_gain_per_s, kPositive, "1/s",
           "driving: v = gain * distance left");
  t.Number("heading_gain_per_s", &C::heading_gain_per_s, kNonNegative, "1/s",
           "steering while driving: w = heading_gain * heading error + ...");
  t.Number("cross_gain_rad_s_per_cm", &C::cross_gain_rad_s_per_cm, kNonNegative, "rad/s per cm",
           "... + cross_gain * cross-track error");
  t.Number("max_v_cm_s", &C::max_v_cm_s, kPositive, "cm/s", "speed of these motions at most");
  t.Number("max_w_rad_s", &C::max_w_rad_s, kPositive, "rad/s", "turn rate at most");
  t.Number("yaw_tolerance_rad", &C::yaw_tolerance_rad, kPositive, "rad",
           "a turn is done within this");
  t.Number("position_tolerance_cm", &C::position_tolerance_cm, kPositive, "cm",
           "a drive is done within this");
  t.Number("rest_v_cm_s", &C::rest_v_cm_s, kPositive, "cm/s", "at rest: measured speed below this");
  t.Number("rest_w_rad_s", &C::rest_w_rad_s, kPositive, "rad/s", "... and turn rate below this");
  return t;
}

Table<RansacOptions> RansacTable() {
  using C = RansacOptions;
  Table<C> t;
  t.Number("inlier_threshold", &C::inlier_threshold, kPositive, "normalized image units",
           "a correspondence within this of the model is an inlier");
  t.Number("confidence", &C::confidence, {0.5, 1 - 1e-12}, "",
           "stop when this sure of an outlier-free sample");
  t.Integer("max_iterations", &C::max_iterations, {1, 10000000}, "", "samples at most");
  t.Integer("min_inliers", &C::min_inliers, {4, 100000}, "", "a model needs this many inliers");
  t.Integer("refit_rounds", &C::refit_rounds, {0, 100}, "", "least-squares refits on the inliers");
  t.Custom(
      "seed",
      [](const settings::Tree& v, C* out, const std::string& path) {
        if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long long>() < 0)) {
          throw SettingsError(path + ": expected a whole number >= 0");
        }
        out->seed = v.is_number_unsigned() ? v.get<std::uint64_t>()
                                           : static_cast<std::uint64_t>(v.get<long long>());
      },
      [](const C& in) { return settings::Tree(in.seed); }, "",
      "the sampler's seed (runs are reproducible)");
  return t;
}

Table<HomographyLookAndMoveOptions> LookAndMoveTable() {
  using C = HomographyLookAndMoveOptions;
  Table<C> t;
  t.Flag("use_ransac", &C::use_ransac,
         "match the views' points by RANSAC (the reference's way) instead of by their ids");
  t.Section("ransac", &C::ransac, RansacTable(), "RANSAC's settings");
  return t;
}

Table<TurnSurveyOptions> SurveyTable() {
  using C = TurnSurveyOptions;
  Table<C> t;
  t.Number(
      "min_k", &C::min_k, kPositive, "",
      "the yaw scale k (true / odometric turn) is searched from this (slip only loses turn) ...");
  t.Number("max_k", &C::max_k, kPositive, "",
           "... to this (a little above 1 covers calibration error)");
  t.Number("max_row_diff_px", &C::max_row_diff_px, kNonNegative, "px",
           "a crossing matches an earlier one when their rows agree this well ...");
  t.Number("max_area_ratio", &C::max_area_ratio, {1, kInf}, "",
           "... and their areas within this ratio");
  t.Number("period_agreement_rad", &C::period_agreement_rad, kPositive, "rad",
           "two ambiguous crossings confirm a period when theirs agree this well");
  t.Number("max_row_step_px", &C::max_row_step_px, kNonNegative, "px",
           "frame to frame, a tracked ring's row moves at most this much ...");
  t.Number("col_shift_tolerance", &C::col_shift_tolerance, kNonNegative, "",
           "... and its column by the predicted shift within this fraction ...");
  t.Number("max_col_slack_px", &C::max_col_slack_px, kNonNegative, "px", "... plus this");
  return t;
}

Table<ServoConfig> SafetyGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("max_detection_age_s", &C::max_detection_age_s, kTimeout, "s",
           "APPROACH holds still on a detection older than this");
  t.Number("max_arm_status_age_s", &C::max_arm_status_age_s, kTimeout, "s",
           "all motion zero on arm status older than this (10 periods at 100 Hz)");
  t.Number("max_base_status_age_s", &C::max_base_status_age_s, kTimeout, "s",
           "... or base status older than this (2.5 SIP periods of an ARCOS base)");
  t.Number("stale_status_fail_s", &C::stale_status_fail_s, kTimeout, "s",
           "... and the task fails when it stays stale this long");
  return t;
}

Table<ServoConfig> SearchGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("prepare_timeout_s", &C::prepare_timeout_s, kTimeout, "s",
           "resetting and homing the modules, ramping to the search posture");
  t.Number("search_w_rad_s", &C::search_w_rad_s, kPositive, "rad/s", "turn rate while searching");
  t.Number("search_timeout_s", &C::search_timeout_s, kTimeout, "s", "SEARCH fails after this");
  t.Flag(
      "survey_turn", &C::survey_turn,
      "turn once in place first, measuring the tracks' yaw scale from rings that come round twice");
  t.Number("survey_w_rad_s", &C::survey_w_rad_s, kPositive, "rad/s", "the survey's turn rate");
  t.Number("survey_max_turn_rad", &C::survey_max_turn_rad, kPositive, "rad",
           "the survey ends after this much odometric turn at the latest");
  t.Flag("resurvey_turns", &C::resurvey_turns,
         "later turns in place measure the yaw scale again, a larger one replacing it");
  t.Number("resurvey_min_gain", &C::resurvey_min_gain, kNonNegative, "",
           "... when larger by more than this");
  t.Section("survey", &C::survey, SurveyTable(),
            "the survey's ring tracking (odometry_calibration.h)");
  AddVector(t, "search_arm_rad", &C::search_arm_rad, kAngle, "rad",
            "theta4, theta5, theta6 while searching: z_E forward and level");
  return t;
}

Table<ServoConfig> ApproachGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("lost_timeout_s", &C::lost_timeout_s, kTimeout, "s",
           "a mark unseen this long goes back to SEARCH");
  t.Integer("max_search_returns", &C::max_search_returns, kCount, "",
            "... at most this many times");
  t.Number("reject_radius_cm", &C::reject_radius_cm, kNonNegative, "cm",
           "a ring whose viewing ray passes this close to a rejected mark is that mark");
  t.Number(
      "oblique_candidate_rad", &C::oblique_candidate_rad, {0, M_PI / 2}, "rad",
      "an undecoded ring seen more obliquely is approached only when no other ring is in view");
  t.Number("oblique_abandon_rad", &C::oblique_abandon_rad, {0, M_PI / 2}, "rad",
           "an undecoded ring being approached that comes to be seen more obliquely is left");
  t.Integer(
      "max_bumper_recoveries", &C::max_bumper_recoveries, kCount, "",
      "contacts backed off from per task (bumpers in SEARCH, APPROACH, MOVE; the arm in SEARCH)");
  t.Number("backoff_cm", &C::backoff_cm, kNonNegative, "cm", "how far to back off from a contact");
  t.Number("arm_contact_rad", &C::arm_contact_rad, kNonNegative, "rad",
           "a held arm pushed off by more than this while SEARCH turns is a contact (0: off)");
  t.Number("backoff_timeout_s", &C::backoff_timeout_s, kTimeout, "s",
           "a back-off fails after this");
  t.Number("vantage_return_cm", &C::vantage_return_cm, kNonNegative, "cm",
           "SEARCH drives back to where it saw the rings when farther than this");
  t.Number("undecoded_diameter_mm", &C::undecoded_diameter_mm, kPositive, "mm",
           "ring diameter assumed for the depth of a ring whose code is not read yet");
  t.Number("undecoded_max_area_fraction", &C::undecoded_max_area_fraction, kFraction,
           "of the image", "a ring whose code never decodes is given up once it covers this much");
  t.Number("law_failure_timeout_s", &C::law_failure_timeout_s, kTimeout, "s",
           "the approach law failing this long fails the task");
  t.Number("look_border_margin", &C::look_border_margin, kNonNegative, "outer radii",
           "LOOK starts only with the ring's centre this far inside the image");
  t.Number("approach_timeout_s", &C::approach_timeout_s, kTimeout, "s",
           "APPROACH fails after this");
  return t;
}

Table<ServoConfig> LookGroup() {
  using C = ServoConfig;
  Table<C> t;
  AddVector(t, "look_delta_rad", &C::look_delta_rad, kAngle, "rad",
            "the known arm movement q_c' - q_c (theta4..6) between LOOK's views");
  AddVector(t, "look_delta_alt_rad", &C::look_delta_alt_rad, kAngle, "rad",
            "the other one, when that would lower the gripper or lose the ring");
  t.Number("settle_s", &C::settle_s, {0, 60}, "s", "wait after a movement before a snapshot");
  t.Integer("snapshot_frames", &C::snapshot_frames, {1, 1000}, "frames", "averaged per snapshot");
  t.Integer("min_points", &C::min_points, {4, 10000}, "", "identified points a snapshot needs");
  t.Number("look_timeout_s", &C::look_timeout_s, kTimeout, "s", "LOOK fails after this");
  t.Integer("snapshot_attempts", &C::snapshot_attempts, {1, 100}, "",
            "snapshots tried before failing");
  t.Flag("look_plane_from_view", &C::look_plane_from_view,
         "the mark's plane from the second view alone when the payload prints the diameter "
         "(false: from both views and the arm's movement, the reference's way)");
  return t;
}

Table<ServoConfig> MoveGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("arm_tolerance_rad", &C::arm_tolerance_rad, kPositive, "rad",
           "the arm is there within this");
  t.Number("arm_rest_rad_s", &C::arm_rest_rad_s, kPositive, "rad/s", "... and at rest below this");
  t.Number("move_timeout_s", &C::move_timeout_s, kTimeout, "s",
           "one motion (or stage) fails after this");
  t.Number("move_phase_timeout_s", &C::move_phase_timeout_s, kTimeout, "s",
           "MOVE as a whole fails after this");
  t.Integer("max_corrections", &C::max_corrections, kCount, "",
            "verification snapshots and corrective moves at the pre-grasp");
  t.Number("correction_tolerance_cm", &C::correction_tolerance_cm, kPositive, "cm",
           "no correction within this camera error");
  t.Number("correction_tolerance_rad", &C::correction_tolerance_rad, kPositive, "rad",
           "... and this");
  t.Flag("move_may_reverse", &C::move_may_reverse,
         "reach a goal behind the base by reversing instead of two turns of ~pi");
  t.Number("move_via_back_cm", &C::move_via_back_cm, kNonNegative, "cm",
           "route through the point this far behind the pre-grasp (0: the direct move always)");
  t.Number("move_via_min_saving_rad", &C::move_via_min_saving_rad, kNonNegative, "rad",
           "... when that saves this much turning");
  t.Number("move_via_recovery_extra_rad", &C::move_via_recovery_extra_rad, kNonNegative, "rad",
           "after a bumper contact, ... unless it turns this much more than the direct way");
  t.Number("verify_backoff_cm", &C::verify_backoff_cm, kNonNegative, "cm",
           "no view of the mark at the pre-grasp: back off this far, then look around");
  t.Flag("verify_plane_from_view", &C::verify_plane_from_view,
         "the verification takes the mark's plane from its own view when the diameter is printed");
  t.Number("verify_look_s", &C::verify_look_s, kTimeout, "s",
           "wait this long for a view to verify on");
  t.Integer("verify_sweep_steps", &C::verify_sweep_steps, kCount, "",
            "turns each way when looking around for the mark");
  t.Number("verify_sweep_step_rad", &C::verify_sweep_step_rad, {0, M_PI}, "rad",
           "... of this each");
  t.Number("verify_sweep_look_s", &C::verify_sweep_look_s, kTimeout, "s",
           "... waiting this at each stop");
  t.Integer("max_recenters", &C::max_recenters, kCount, "",
            "re-plans for a mark seen cut by the border at the pre-grasp");
  t.Number("recenter_max_cm", &C::recenter_max_cm, kNonNegative, "cm",
           "... when it shifts the mark at most this");
  t.Number("grasp_max_error_cm", &C::grasp_max_error_cm, kPositive, "cm",
           "beyond this camera error after the last correction: FAILED, not a blind grasp");
  return t;
}

Table<ServoConfig> GripperGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("gripper_speed_cm_s", &C::gripper_speed_cm_s, kPositive, "cm/s", "jaw speed");
  t.Number("gripper_timeout_s", &C::gripper_timeout_s, kTimeout, "s",
           "an opening or closing fails after this");
  t.Number("width_tolerance_cm", &C::width_tolerance_cm, kPositive, "cm",
           "the jaws are open within this");
  t.Number("empty_width_cm", &C::empty_width_cm, kNonNegative, "cm",
           "closing below this without an object detected: nothing was grasped");
  return t;
}

Table<ServoConfig> LiftGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("lift_cm", &C::lift_cm, {0, 100}, "cm", "raise the grasp centre straight up by this");
  t.Number("hold_s", &C::hold_s, {0, 600}, "s", "then hold still this long");
  return t;
}

Table<ServoConfig> DeliverGroup() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("deliver_timeout_s", &C::deliver_timeout_s, kTimeout, "s", "DELIVER fails after this");
  t.Flag("deliver_retrace", &C::deliver_retrace,
         "drive back along the path the base came by (false: straight after a turn in place)");
  t.Number("retrace_tolerance_cm", &C::retrace_tolerance_cm, kNonNegative, "cm",
           "a leg of the way back skips crumbs within this of it");
  return t;
}

void ReadTransform(const settings::Tree& v, ServoConfig* c, const std::string& path) {
  try {
    c->ee_T_cam = cli::TransformFromJson(v, path);
  } catch (const cli::CliError& e) {
    throw SettingsError(e.what());  // it names the path already
  }
}

settings::Tree WriteTransform(const ServoConfig& c) {
  // The matrix alone: it reads back exactly (roll-pitch-yaw would round).
  return {{"T", cli::TransformToJson(c.ee_T_cam)["T"]}};
}

}  // namespace

settings::SettingsTable<ServoConfig> ServoSettingsTable() {
  using C = ServoConfig;
  Table<C> t;
  t.Number("rate_hz", &C::rate_hz, {1, 2000}, "Hz", "control rate");
  t.Section(
      "camera", &C::camera, CameraTable(),
      "intrinsics until CAMERA_INFO arrives (vsgrasp-controller --camera sets them from a file)");
  t.Custom("ee_T_cam", ReadTransform, WriteTransform, "cm",
           "the camera's pose on the end-effector (docs/method.md §3), {T: 4x4} or {rpy, p}; "
           "--handeye sets it from vsgrasp-handeye's output");
  t.Section("gains", &C::gains, GainsTable(), "the approach law's gains (docs/method.md §4.1, §5)");
  t.Flag("depth_from_desired_grasp", &C::depth_from_desired_grasp,
         "Z* from the desired grasp's geometry (false: gains.desired_depth_cm, the reference's "
         "guess)");
  t.Number("depth_guess_scale", &C::depth_guess_scale, {0.5, 2}, "",
           "multiplies that Z* (a wrong depth guess on purpose)");
  t.Section("grasp", &C::grasp, GraspTable(), "grasp planning from the payload (desired_grasp.h)");
  t.Section("arm_limits", &C::arm_limits, ArmLimitsTable(), "the arm's limits (safety.h)");
  t.Section("base_limits", &C::base_limits, BaseLimitsTable(), "the base's limits (safety.h)");
  t.Section("motion", &C::motion, MotionTable(),
            "turn / drive / turn on odometry in MOVE, GRASP, DELIVER (base_motion.h)");
  t.Section("look_and_move", &C::look_and_move, LookAndMoveTable(),
            "homography look-and-move (docs/method.md §4.2, look_and_move.h)");
  t.Group("safety", SafetyGroup(), "stale inputs");
  t.Group("search", SearchGroup(), "SEARCH");
  t.Group("approach", ApproachGroup(), "APPROACH (docs/method.md §4.1) and its recoveries");
  t.Group("look", LookGroup(), "LOOK (docs/method.md §4.2)");
  t.Group("move", MoveGroup(), "MOVE to the pre-grasp, with verification and corrections");
  t.Group("gripper", GripperGroup(), "GRASP's gripper");
  t.Group("lift", LiftGroup(), "LIFT");
  t.Group("deliver", DeliverGroup(), "DELIVER");
  return t;
}

std::string ServoSettingsPath(const std::string& name_or_path) {
  return settings::SettingsPath(name_or_path, "controller");
}

ServoConfig LoadServoConfig(const std::string& name_or_path) {
  ServoConfig config;
  settings::ReadFile(ServoSettingsPath(name_or_path), ServoSettingsTable(), &config);
  return config;
}

std::string ServoConfigYaml(const ServoConfig& config, const std::string& title) {
  const Table<ServoConfig> table = ServoSettingsTable();
  return settings::ToYaml(table.Write(config), table.Docs(), title);
}

}  // namespace vsgrasp
