add_subdirectory(math)

# vsgrasp_controller: the phase machine of the switching servo (METHOD §4) and
# its safety layer. Pure: no LCM, no I/O; stepped by the process below.
add_library(vsgrasp_controller
  safety.cc
  desired_grasp.cc
  look_and_move.cc
  servo_controller.cc
)
target_link_libraries(vsgrasp_controller PUBLIC vsgrasp_math)
