# vsgrasp_controller: the phase machine of the switching servo (METHOD §4) and
# its safety layer. Pure: no LCM, no I/O; stepped by the process below.
vsgrasp_library(vsgrasp_controller
  safety.cc
  breadcrumbs.cc
  desired_grasp.cc
  look_and_move.cc
  odometry_calibration.cc
  search_memory.cc
  servo_controller.cc
)
target_link_libraries(vsgrasp_controller PUBLIC vsgrasp_math)

# The process's protocol pieces (message conversion, loop statistics, the
# --camera and --handeye files), tested in-process.
vsgrasp_library(vsgrasp_controller_lcm lcm_convert.cc)
target_link_libraries(vsgrasp_controller_lcm PUBLIC vsgrasp_controller vsgrasp_lcmtypes vsgrasp_io)

# The process loop (the two clocks, wake-up on detections, the sender thread,
# the accounting), a class so tests run it in process on LCM memq://;
# vsgrasp-controller only parses its command line.
vsgrasp_library(vsgrasp_controller_process controller_process.cc)
target_link_libraries(vsgrasp_controller_process PUBLIC vsgrasp_controller_lcm vsgrasp_runtime vsgrasp_base)

add_executable(vsgrasp-controller controller_main.cc)
target_link_libraries(vsgrasp-controller PRIVATE vsgrasp_controller_process vsgrasp_io)
