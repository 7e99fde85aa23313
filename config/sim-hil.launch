# The whole system in simulation with the real drivers in the loop, in real time:
# vsgrasp-launch config/sim-hil.launch
# The simulator plays the hardware instead of the drivers (simulator/README.md,
# "Hardware in the loop"): its PowerCube modules and gripper answer M5 frames
# behind an SLCAN adapter on one pseudo-terminal, its base answers ARCOS on
# another; vsgrasp-arm-driver and vsgrasp-base-driver open them through the
# symlinks in the run folder and speak LCM to perception and the controller, as
# on the robot (config/robot.launch). The camera is still the simulator's.

[launch]
run_dir = runs
record = true
record_exclude = CAMERA_IMAGE   # images are 27 MB/s; every other channel is kept
status_interval_s = 5

[process sim]
command = vsgrasp-sim --realtime --hil-arm ${RUN_DIR}/arm.pty --hil-base ${RUN_DIR}/base.pty --write-config ${RUN_DIR}/sim.settings.yaml
heartbeat = SIM
startup_timeout_s = 60          # the first frame compiles the scene and its textures

[process arm_driver]
command = vsgrasp-arm-driver --can slcan:${RUN_DIR}/arm.pty
heartbeat = ARM_DRIVER
after = sim                     # the symlink exists once the simulator runs
respawn = never

[process base_driver]
command = vsgrasp-base-driver --port ${RUN_DIR}/base.pty
heartbeat = BASE_DRIVER
after = sim
respawn = never

[process perception]
command = vsgrasp-perception --write-config ${RUN_DIR}/perception.settings.yaml
after = sim
respawn = on-failure            # a crash costs a few frames; the controller holds meanwhile

[process controller]
command = vsgrasp-controller --rate 100 --write-config ${RUN_DIR}/controller.settings.yaml
after = perception, arm_driver, base_driver
respawn = never                 # a restarted controller would forget its task: stop instead
