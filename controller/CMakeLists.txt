# vsgrasp_controller: the phase machine of the switching servo (docs/method.md §4) and
# its safety layer. Pure: no LCM, no I/O; stepped by the process below.
# servo_controller.cc steps one phase object per cycle (phases/, one file per
# phase) on the shared context (controller_context.cc); safety.cc applies the
# limits to what the phase asked for.
vsgrasp_library(vsgrasp_controller
  safety.cc
  base_motion.cc
  breadcrumbs.cc
  controller_context.cc
  desired_grasp.cc
  grasp_planning.cc
  look_and_move.cc
  odometry_calibration.cc
  search_memory.cc
  servo_config.cc
  servo_controller.cc
  snapshot.cc
  target_tracking.cc
  phases/approach.cc
  phases/deliver.cc
  phases/grasp.cc
  phases/lift.cc
  phases/look.cc
  phases/move.cc
  phases/search.cc
)
target_link_libraries(vsgrasp_controller PUBLIC vsgrasp_math)

# The process's protocol pieces (message conversion, loop statistics, the
# --camera and --handeye files, the settings file), tested in-process. Settings
# names ("paper") are files of config/controller/.
vsgrasp_library(vsgrasp_controller_lcm lcm_convert.cc servo_settings.cc)
target_link_libraries(vsgrasp_controller_lcm PUBLIC vsgrasp_controller vsgrasp_lcmtypes vsgrasp_io)

# The process loop, a class so tests run it in process on LCM memq://;
# vsgrasp-controller only parses its command line. controller_process.cc sets
# the process up and ends it; one cycle (process_cycle.cc: inputs in, Step,
# commands and status out, accounting) runs on either clock's loop
# (wall_clock_loop.cc: the deadline grid, wake-up on detections;
# sim_clock_loop.cc: the SIM_CLOCK lockstep). The inputs, the publishing (the
# sender thread) and the cycle accounting are files of their own.
vsgrasp_library(vsgrasp_controller_process
  controller_process.cc
  cycle_accounting.cc
  process_cycle.cc
  process_inputs.cc
  process_publisher.cc
  sim_clock_loop.cc
  wall_clock_loop.cc
)
target_link_libraries(vsgrasp_controller_process PUBLIC vsgrasp_controller_lcm vsgrasp_runtime vsgrasp_base)

add_executable(vsgrasp-controller controller_main.cc)
target_link_libraries(vsgrasp-controller PRIVATE vsgrasp_controller_process vsgrasp_io)
