# vsgrasp_sim: the MuJoCo 2.2 world (simulator/models/), headless camera rendering
# with exact intrinsics, and the simulated drivers' behaviour as plain classes
# (testable without LCM). vsgrasp-sim is the thin process that wires them to LCM.
vsgrasp_library(vsgrasp_sim
  world.cc
  contact_filter.cc
  gl_context.cc
  camera_renderer.cc
  base_driver.cc
  powercube_module.cc
  gripper_model.cc
  robot_sim.cc
)
target_link_libraries(vsgrasp_sim PUBLIC
  vsgrasp_math vsgrasp_mark vsgrasp_io mujoco::mujoco OpenGL::EGL ${OpenCV_LIBS})
# The models (simulator/models/, text) are found through the data folder
# (common/io/install_layout.h): the source tree, or <prefix>/share/vsgrasp.

# vsgrasp_sim_hil: the hardware-in-the-loop mode's pure logic: the M5 modules
# behind an SLCAN adapter, the base as an ARCOS robot, the faults at the wire
# (simulator/README.md, "Hardware in the loop").
vsgrasp_library(vsgrasp_sim_hil
  hil_faults.cc
  hil_m5_bus.cc
  hil_arcos_robot.cc
)
target_link_libraries(vsgrasp_sim_hil PUBLIC vsgrasp_sim vsgrasp_m5 vsgrasp_can vsgrasp_arcos)

# vsgrasp_sim_process: scenarios (JSON, randomization), camera faults, the --view
# window and the process loop on LCM; tests run the loop in process on memq://.
find_package(glfw3 3.3 REQUIRED)
vsgrasp_library(vsgrasp_sim_process
  scenario.cc
  camera_faults.cc
  viewer.cc
  sim_process.cc
  sim_settings.cc
  hil_port.cc
)
target_link_libraries(vsgrasp_sim_process PUBLIC
  vsgrasp_sim vsgrasp_sim_hil vsgrasp_serial vsgrasp_runtime vsgrasp_lcmtypes vsgrasp_io nlohmann_json::nlohmann_json
  PRIVATE glfw)

# vsgrasp-sim: the process on the LCM protocol (lcmtypes/README.md).
add_executable(vsgrasp-sim sim_main.cc)
target_link_libraries(vsgrasp-sim PRIVATE vsgrasp_sim_process)
