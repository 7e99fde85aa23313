# vsgrasp-arm-driver --modules FILE: the M5 modules on the bus (drivers/arm/arm_driver_settings.h)
# M5 ids of the arm's modules, in joint order (ARM_STATUS lists them so)
arm_module_ids: [1, 2, 3, 4]
# M5 id of the PG70 gripper; 0: no gripper on this bus
gripper_module_id: 5
# CAN bit rate (an slcan spec without @RATE gets it; the bus budget check uses it) [bit/s]
bitrate_bps: 1000000
# a configured module silent this long at start-up stops the driver [s]
startup_timeout_s: 1.0
# start-up requests are repeated this often [s]
startup_retry_s: 0.1
# each cycle waits this long at most for its replies [s]
reply_window_s: 0.006
# a module silent this long is in COMM_ERROR [s]
comm_loss_s: 0.05
# VELOCITY mode halts this long after the last command [s]
velocity_watchdog_s: 0.25
# the module watchdog broadcast's period [s]
module_watchdog_period_s: 0.04
# jaw opening per unit of the gripper module's position [m]
gripper_width_per_unit: 1.0
# gripping force per ampere of motor current [N/A]
gripper_newton_per_amp: 66.7
# largest GRIP force accepted [N]
gripper_max_force_n: 200.0
# force limit of a MOVE (stops at an obstacle) [N]
gripper_move_force_n: 30.0
# jaw speed when a command gives 0 [m/s]
gripper_default_speed_m_s: 0.05
# jaw ramp acceleration [m/s^2]
gripper_acceleration_m_s2: 0.5
# a GRIP stalled at the force limit wider than this holds an object [m]
gripper_min_object_width_m: 0.002
