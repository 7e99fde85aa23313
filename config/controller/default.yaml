# vsgrasp-controller: effective settings (controller/servo_settings.h)
# control rate [Hz]
rate_hz: 100.0
# intrinsics until CAMERA_INFO arrives (vsgrasp-controller --camera sets them from a file)
camera:
  # focal length along x [px]
  fx: 816.09924
  # focal length along y [px]
  fy: 800.56461
  # principal point, x [px]
  cx: 391.05409
  # principal point, y [px]
  cy: 221.07601
  # image width [px]
  width: 640
  # image height [px]
  height: 480
# the camera's pose on the end-effector (docs/method.md §3), {T: 4x4} or {rpy, p}; --handeye sets it from vsgrasp-handeye's output [cm]
ee_T_cam:
  T:
    - [0.0, 0.9961946980917455, 0.08715574274765817, -6.0]
    - [-1.0, 0.0, 0.0, 0.0]
    - [0.0, -0.08715574274765817, 0.9961946980917455, -10.0]
    - [0.0, 0.0, 0.0, 1.0]
# the approach law's gains (docs/method.md §4.1, §5)
gains:
  # the switch to LOOK at m00 = alpha m00* (docs/method.md §4.1)
  alpha: 0.5
  # forward drive gain lambda1: the d2 rate is -lambda1 sgn(e2) (docs/method.md §4.1) [m per time unit]
  lambda1: 0.01
  # centring gain lambda: e1 decays as exp(-lambda t / time_unit_s) [1 per time unit]
  lambda: 0.15
  # Z*, the depth guess at the desired pose (used when depth_from_desired_grasp is false) [cm]
  desired_depth_cm: 25.0
  # the reading of the reference's time unit [s]
  time_unit_s: 0.1
  # an explicit forward speed; 0 uses lambda1 [cm/s]
  forward_speed_cm_s: 0.0
# Z* from the desired grasp's geometry (false: gains.desired_depth_cm, the reference's guess)
depth_from_desired_grasp: true
# multiplies that Z* (a wrong depth guess on purpose)
depth_guess_scale: 1.0
# grasp planning from the payload (desired_grasp.h)
grasp:
  # where marks are stuck on objects
  placement:
    # the mark's centre sits at this fraction of the object's height [of the height]
    mark_height_fraction: 0.5
  # ring diameter D assumed when the payload is the canonical form (no ;v1;D) [mm]
  default_diameter_mm: 80.0
  # the pre-grasp: the grasp pose backed off this far along -z_m [cm]
  standoff_cm: 15.0
  # ... grown in 1 cm steps up to this until the ring is in view at c* [cm]
  max_standoff_cm: 30.0
  # grasp height of operation position u (upper) [of the height]
  upper_fraction: 0.75
  # ... m (middle) [of the height]
  middle_fraction: 0.5
  # ... b (bottom) [of the height]
  bottom_fraction: 0.25
  # the jaws open to the object's length plus this (capped at the widest opening) [cm]
  clearance_cm: 1.5
  # the jaws' widest opening [cm]
  gripper_max_width_cm: 6.8
  # an object needs at least this much room left at the widest opening [cm]
  min_clearance_cm: 0.3
  # grip force per operation force letter of the payload [N]
  force_n:
    H: 160.0
    L: 100.0
    M: 60.0
    S: 30.0
    T: 12.0
  # grasp styles tried in order (SelectGraspStyle): approach pitch, jaw direction, roll
  candidate_styles:
    - {pitch_rad: 0.0, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.04363323129985824, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.04363323129985824, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.08726646259971647, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.08726646259971647, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.1308996938995747, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.1308996938995747, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.17453292519943295, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.17453292519943295, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.2181661564992912, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.2181661564992912, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.2617993877991494, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.2617993877991494, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.30543261909900765, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.30543261909900765, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.3490658503988659, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.3490658503988659, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.39269908169872414, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.39269908169872414, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.4363323129985824, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.4363323129985824, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.4799655442984406, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.4799655442984406, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.5235987755982988, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.5235987755982988, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.5672320068981571, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.5672320068981571, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.6108652381980153, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.6108652381980153, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.6544984694978736, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.6544984694978736, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.6981317007977318, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.6981317007977318, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.7417649320975901, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.7417649320975901, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.7853981633974483, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: -0.7853981633974483, x_e_along_mark_x: true, roll_rad: 0.0}
    - {pitch_rad: 0.0, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.04363323129985824, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.04363323129985824, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.08726646259971647, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.08726646259971647, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.1308996938995747, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.1308996938995747, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.17453292519943295, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.17453292519943295, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.2181661564992912, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.2181661564992912, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.2617993877991494, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.2617993877991494, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.30543261909900765, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.30543261909900765, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.3490658503988659, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.3490658503988659, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.39269908169872414, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.39269908169872414, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.4363323129985824, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.4363323129985824, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.4799655442984406, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.4799655442984406, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.5235987755982988, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.5235987755982988, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.5672320068981571, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.5672320068981571, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.6108652381980153, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.6108652381980153, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.6544984694978736, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.6544984694978736, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.6981317007977318, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.6981317007977318, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.7417649320975901, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.7417649320975901, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: 0.7853981633974483, x_e_along_mark_x: false, roll_rad: 0.0}
    - {pitch_rad: -0.7853981633974483, x_e_along_mark_x: false, roll_rad: 0.0}
  # the best style's pitch is refined within +- this (0: the grid's pitch) [rad]
  refine_pitch_step_rad: 0.04363323129985824
  # the mark must stay this far inside the image at c* [px]
  image_margin_px: 40.0
# the arm's limits (safety.h)
arm_limits:
  # limits of theta4, theta5, theta6 (M5 ids 2, 3, 4), as the modules report them
  modules:
    - {min_position_rad: -2.0, max_position_rad: 2.0, max_velocity_rad_s: 1.5, max_acceleration_rad_s2: 3.0}
    - {min_position_rad: -2.9, max_position_rad: 2.9, max_velocity_rad_s: 2.0, max_acceleration_rad_s2: 4.0}
    - {min_position_rad: -2.0, max_position_rad: 2.0, max_velocity_rad_s: 2.0, max_acceleration_rad_s2: 4.0}
  # the controller stays this far inside the position limits [rad]
  position_margin_rad: 0.05
  # ... and below this fraction of the velocity and acceleration limits
  rate_fraction: 0.8
# the base's limits (safety.h)
base_limits:
  # base speed limit [cm/s]
  max_v_cm_s: 30.0
  # base turn rate limit [rad/s]
  max_w_rad_s: 1.0
  # base acceleration limit [cm/s^2]
  max_acc_cm_s2: 50.0
  # turn acceleration limit [rad/s^2]
  max_wacc_rad_s2: 2.0
# turn / drive / turn on odometry in MOVE, GRASP, DELIVER (base_motion.h)
motion:
  # turning in place: w = gain * yaw error [1/s]
  turn_gain_per_s: 2.0
  # driving: v = gain * distance left [1/s]
  drive_gain_per_s: 1.5
  # steering while driving: w = heading_gain * heading error + ... [1/s]
  heading_gain_per_s: 2.0
  # ... + cross_gain * cross-track error [rad/s per cm]
  cross_gain_rad_s_per_cm: 0.05
  # speed of these motions at most [cm/s]
  max_v_cm_s: 15.0
  # turn rate at most [rad/s]
  max_w_rad_s: 0.6
  # a turn is done within this [rad]
  yaw_tolerance_rad: 0.002
  # a drive is done within this [cm]
  position_tolerance_cm: 0.2
  # at rest: measured speed below this [cm/s]
  rest_v_cm_s: 0.5
  # ... and turn rate below this [rad/s]
  rest_w_rad_s: 0.01
# homography look-and-move (docs/method.md §4.2, look_and_move.h)
look_and_move:
  # match the views' points by RANSAC (the reference's way) instead of by their ids
  use_ransac: false
  # RANSAC's settings
  ransac:
    # a correspondence within this of the model is an inlier [normalized image units]
    inlier_threshold: 0.0025
    # stop when this sure of an outlier-free sample
    confidence: 0.999
    # samples at most
    max_iterations: 2000
    # a model needs this many inliers
    min_inliers: 5
    # least-squares refits on the inliers
    refit_rounds: 3
    # the sampler's seed (runs are reproducible)
    seed: 1
# stale inputs
safety:
  # APPROACH holds still on a detection older than this [s]
  max_detection_age_s: 0.2
  # all motion zero on arm status older than this (10 periods at 100 Hz) [s]
  max_arm_status_age_s: 0.1
  # ... or base status older than this (2.5 SIP periods of an ARCOS base) [s]
  max_base_status_age_s: 0.25
  # ... and the task fails when it stays stale this long [s]
  stale_status_fail_s: 1.0
# SEARCH
search:
  # resetting and homing the modules, ramping to the search posture [s]
  prepare_timeout_s: 30.0
  # turn rate while searching [rad/s]
  search_w_rad_s: 0.4
  # SEARCH fails after this [s]
  search_timeout_s: 40.0
  # turn once in place first, measuring the tracks' yaw scale from rings that come round twice
  survey_turn: true
  # the survey's turn rate [rad/s]
  survey_w_rad_s: 0.5
  # the survey ends after this much odometric turn at the latest [rad]
  survey_max_turn_rad: 18.84955592153876
  # later turns in place measure the yaw scale again, a larger one replacing it
  resurvey_turns: true
  # ... when larger by more than this
  resurvey_min_gain: 0.01
  # the survey's ring tracking (odometry_calibration.h)
  survey:
    # the yaw scale k (true / odometric turn) is searched from this (slip only loses turn) ...
    min_k: 0.7
    # ... to this (a little above 1 covers calibration error)
    max_k: 1.02
    # a crossing matches an earlier one when their rows agree this well ... [px]
    max_row_diff_px: 4.0
    # ... and their areas within this ratio
    max_area_ratio: 1.35
    # two ambiguous crossings confirm a period when theirs agree this well [rad]
    period_agreement_rad: 0.01
    # frame to frame, a tracked ring's row moves at most this much ... [px]
    max_row_step_px: 6.0
    # ... and its column by the predicted shift within this fraction ...
    col_shift_tolerance: 0.6
    # ... plus this [px]
    max_col_slack_px: 12.0
  # theta4, theta5, theta6 while searching: z_E forward and level [rad]
  search_arm_rad: [0.9, 0.0, -0.6707963267948965]
# APPROACH (docs/method.md §4.1) and its recoveries
approach:
  # a mark unseen this long goes back to SEARCH [s]
  lost_timeout_s: 1.0
  # ... at most this many times
  max_search_returns: 3
  # a ring whose viewing ray passes this close to a rejected mark is that mark [cm]
  reject_radius_cm: 10.0
  # an undecoded ring seen more obliquely is approached only when no other ring is in view [rad]
  oblique_candidate_rad: 0.8726646259971648
  # an undecoded ring being approached that comes to be seen more obliquely is left [rad]
  oblique_abandon_rad: 0.9773843811168246
  # contacts backed off from per task (bumpers in SEARCH, APPROACH, MOVE; the arm in SEARCH)
  max_bumper_recoveries: 3
  # how far to back off from a contact [cm]
  backoff_cm: 15.0
  # a held arm pushed off by more than this while SEARCH turns is a contact (0: off) [rad]
  arm_contact_rad: 0.004
  # a back-off fails after this [s]
  backoff_timeout_s: 10.0
  # SEARCH drives back to where it saw the rings when farther than this [cm]
  vantage_return_cm: 30.0
  # ring diameter assumed for the depth of a ring whose code is not read yet [mm]
  undecoded_diameter_mm: 50.0
  # a ring whose code never decodes is given up once it covers this much [of the image]
  undecoded_max_area_fraction: 0.12
  # the approach law failing this long fails the task [s]
  law_failure_timeout_s: 0.5
  # LOOK starts only with the ring's centre this far inside the image [outer radii]
  look_border_margin: 1.3
  # APPROACH fails after this [s]
  approach_timeout_s: 120.0
# LOOK (docs/method.md §4.2)
look:
  # the known arm movement q_c' - q_c (theta4..6) between LOOK's views [rad]
  look_delta_rad: [0.2, 0.0, 0.2]
  # the other one, when that would lower the gripper or lose the ring [rad]
  look_delta_alt_rad: [0.0, 0.25, 0.0]
  # wait after a movement before a snapshot [s]
  settle_s: 0.3
  # averaged per snapshot [frames]
  snapshot_frames: 8
  # identified points a snapshot needs
  min_points: 6
  # LOOK fails after this [s]
  look_timeout_s: 15.0
  # snapshots tried before failing
  snapshot_attempts: 3
  # the mark's plane from the second view alone when the payload prints the diameter (false: from both views and the arm's movement, the reference's way)
  look_plane_from_view: true
# MOVE to the pre-grasp, with verification and corrections
move:
  # the arm is there within this [rad]
  arm_tolerance_rad: 0.01
  # ... and at rest below this [rad/s]
  arm_rest_rad_s: 0.02
  # one motion (or stage) fails after this [s]
  move_timeout_s: 60.0
  # MOVE as a whole fails after this [s]
  move_phase_timeout_s: 150.0
  # verification snapshots and corrective moves at the pre-grasp
  max_corrections: 3
  # no correction within this camera error [cm]
  correction_tolerance_cm: 0.5
  # ... and this [rad]
  correction_tolerance_rad: 0.02
  # reach a goal behind the base by reversing instead of two turns of ~pi
  move_may_reverse: true
  # route through the point this far behind the pre-grasp (0: the direct move always) [cm]
  move_via_back_cm: 20.0
  # ... when that saves this much turning [rad]
  move_via_min_saving_rad: 0.2
  # after a bumper contact, ... unless it turns this much more than the direct way [rad]
  move_via_recovery_extra_rad: 1.0
  # no view of the mark at the pre-grasp: back off this far, then look around [cm]
  verify_backoff_cm: 15.0
  # the verification takes the mark's plane from its own view when the diameter is printed
  verify_plane_from_view: true
  # wait this long for a view to verify on [s]
  verify_look_s: 3.0
  # turns each way when looking around for the mark
  verify_sweep_steps: 3
  # ... of this each [rad]
  verify_sweep_step_rad: 0.17
  # ... waiting this at each stop [s]
  verify_sweep_look_s: 0.6
  # re-plans for a mark seen cut by the border at the pre-grasp
  max_recenters: 3
  # ... when it shifts the mark at most this [cm]
  recenter_max_cm: 12.0
  # beyond this camera error after the last correction: FAILED, not a blind grasp [cm]
  grasp_max_error_cm: 1.5
# GRASP's gripper
gripper:
  # jaw speed [cm/s]
  gripper_speed_cm_s: 4.0
  # an opening or closing fails after this [s]
  gripper_timeout_s: 8.0
  # the jaws are open within this [cm]
  width_tolerance_cm: 0.3
  # closing below this without an object detected: nothing was grasped [cm]
  empty_width_cm: 0.3
# LIFT
lift:
  # raise the grasp centre straight up by this [cm]
  lift_cm: 8.0
  # then hold still this long [s]
  hold_s: 2.0
# DELIVER
deliver:
  # DELIVER fails after this [s]
  deliver_timeout_s: 120.0
  # drive back along the path the base came by (false: straight after a turn in place)
  deliver_retrace: true
  # a leg of the way back skips crumbs within this of it [cm]
  retrace_tolerance_cm: 8.0
