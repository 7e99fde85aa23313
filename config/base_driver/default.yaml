# vsgrasp-base-driver settings (drivers/base/base_driver_settings.h)
# the base's conversion factors and speed limits (common/arcos/arcos_protocol.h)
geometry:
  # effective track width: w = (v_right - v_left) / this [assumed: the P3-AT's] [m]
  track_width_m: 0.588
  # SIP position count (XPOS, YPOS) [assumed] [mm]
  mm_per_count: 1.0
  # SIP wheel velocity unit [assumed] [mm/s]
  mm_s_per_velocity_unit: 1.0
  # SIP heading unit (THPOS) [assumed: 2 pi / 4096] [rad]
  rad_per_angle_unit: 0.001534
  # one VEL2 step per track [assumed] [mm/s]
  vel2_divisor_mm_s: 20.0
  # forward speed limit: a command beyond it is refused and counted [assumed] [m/s]
  max_v_m_s: 0.6
  # yaw rate limit: a command beyond it is refused and counted [assumed] [rad/s]
  max_w_rad_s: 1.5
# no BASE_COMMAND this long: STOP and FLAG_WATCHDOG_STOPPED [s]
watchdog_s: 0.25
# no status packet this long: comm fault, base stopped (2.5 SIP periods) [s]
status_timeout_s: 0.25
# no status packet this long: run the connect sequence again [s]
reconnect_after_s: 2.0
# FLAG_BATTERY_LOW below this [V]
battery_low_v: 23.0
# the ARCOS connect sequence (common/arcos/connect_sequence.h)
connect:
  # no reply this long: the sequence starts again from SYNC0 [s]
  retry_s: 0.5
  # starts of the sequence before it reports a failure (then it starts over)
  max_attempts: 10
