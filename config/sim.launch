# The whole system in simulation, in real time: vsgrasp-launch config/sim.launch
# The simulator stands in for the base, arm, gripper and camera drivers and
# speaks exactly their protocol; perception and controller cannot tell.
# Send a task on TASK_REQUEST (vsgrasp-episode does it for one judged episode).

[launch]
run_dir = runs
record = true
record_exclude = CAMERA_IMAGE   # images are 27 MB/s; every other channel is kept
status_interval_s = 5

# In real time the simulator and perception raise themselves to SCHED_FIFO 40
# and 30, the controller to 50 (--rt-priority 0: normal priority; see
# tools/latency/README.md, "Real-time scheduling").
[process sim]
command = vsgrasp-sim --realtime --write-config ${RUN_DIR}/sim.settings.yaml
heartbeat = SIM
startup_timeout_s = 60          # the first frame compiles the scene and its textures

[process perception]
command = vsgrasp-perception --write-config ${RUN_DIR}/perception.settings.yaml
after = sim
respawn = on-failure            # a crash costs a few frames; the controller holds meanwhile

[process controller]
command = vsgrasp-controller --rate 100 --write-config ${RUN_DIR}/controller.settings.yaml
after = perception
respawn = never                 # a restarted controller would forget its task: stop instead
