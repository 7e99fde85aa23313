# The whole system on the real robot: vsgrasp-launch config/robot.launch
# Same perception and controller as in simulation; the camera source replaces the
# simulator's camera, and the base and arm drivers are given by name. The
# project has no hardware drivers of its own yet: put here programs that speak
# the lcmtypes protocol (lcmtypes/README.md: BASE_COMMAND /
# BASE_STATUS for the Grandar AS-RF, ARM_COMMAND / ARM_STATUS for the PowerCube
# modules, GRIPPER_COMMAND / GRIPPER_STATUS, each with its HEARTBEAT_<NAME>).
# vsgrasp-launch --check config/robot.launch says which programs are missing.

[launch]
run_dir = runs
record = true
record_exclude = CAMERA_IMAGE
status_interval_s = 5

[process camera]
command = vsgrasp-camera --device /dev/video0 --camera config/camera.yaml
heartbeat = CAMERA

[process base_driver]
command = vsgrasp-base-driver --port /dev/ttyUSB0 --config default --write-config ${RUN_DIR}/base_driver.settings.yaml
heartbeat = BASE_DRIVER
respawn = never

[process arm_driver]
command = vsgrasp-arm-driver --can can0
heartbeat = ARM_DRIVER
respawn = never

[process perception]
command = vsgrasp-perception --camera config/camera.yaml --write-config ${RUN_DIR}/perception.settings.yaml
after = camera
respawn = on-failure

[process controller]
command = vsgrasp-controller --rate 100 --camera config/camera.yaml --handeye config/handeye.json --write-config ${RUN_DIR}/controller.settings.yaml
after = perception, base_driver, arm_driver
respawn = never
