# The whole system on the real robot: vsgrasp-launch config/robot.launch
# Same perception and controller as in simulation; the camera source replaces the
# simulator's camera, and the project's drivers replace its base, arm and
# gripper (drivers/: vsgrasp-base-driver on the base's serial line,
# vsgrasp-arm-driver on the modules' CAN bus). Any other program that speaks the
# lcmtypes protocol (lcmtypes/README.md) may take a driver's place.
# vsgrasp-launch --check config/robot.launch checks the file and finds every program.

[launch]
run_dir = runs
record = true
record_exclude = CAMERA_IMAGE
status_interval_s = 5

[process camera]
command = vsgrasp-camera --device /dev/video0 --camera ${LAUNCH_DIR}/camera.yaml
heartbeat = CAMERA

[process base_driver]
command = vsgrasp-base-driver --port /dev/ttyUSB0 --config default --write-config ${RUN_DIR}/base_driver.settings.yaml
heartbeat = BASE_DRIVER
respawn = never

[process arm_driver]
# drivers/arm (docs/hardware.md, "The arm driver"): the PowerCube modules and the
# PG70 on an SLCAN adapter at 1 Mbit/s; the module ids in the settings file
# (config/arm_driver/default.yaml; give a robot its own with --modules FILE, e.g.
# ${LAUNCH_DIR}/arm_modules.yaml; vsgrasp-arm-driver --can SPEC --probe lists the
# modules on the bus).
command = vsgrasp-arm-driver --can slcan:/dev/ttyACM0@1000000 --modules default
heartbeat = ARM_DRIVER
respawn = never

[process perception]
command = vsgrasp-perception --camera ${LAUNCH_DIR}/camera.yaml --write-config ${RUN_DIR}/perception.settings.yaml
after = camera
respawn = on-failure

[process controller]
command = vsgrasp-controller --rate 100 --camera ${LAUNCH_DIR}/camera.yaml --handeye ${LAUNCH_DIR}/handeye.json --write-config ${RUN_DIR}/controller.settings.yaml
after = perception, base_driver, arm_driver
respawn = never
