# Simulator tests: world model and kinematics, camera intrinsics, driver
# behaviour; the render and step benchmarks are built, not run by ctest.
vsgrasp_test(sim_world_test world_test.cc vsgrasp_sim)
vsgrasp_test(sim_contact_filter_test contact_filter_test.cc vsgrasp_sim)
# Renders marks and reads them back with the detector.
vsgrasp_test(sim_camera_renderer_test camera_renderer_test.cc vsgrasp_sim vsgrasp_perception)
vsgrasp_benchmark(sim_render_benchmark render_benchmark.cc vsgrasp_sim_process)
vsgrasp_benchmark(sim_step_benchmark step_benchmark.cc vsgrasp_sim)
vsgrasp_test(sim_base_driver_test base_driver_test.cc vsgrasp_sim)
vsgrasp_test(sim_powercube_module_test powercube_module_test.cc vsgrasp_sim)
vsgrasp_test(sim_robot_sim_test robot_sim_test.cc vsgrasp_sim)
vsgrasp_test(sim_cli_test sim_cli_test.cc nlohmann_json::nlohmann_json vsgrasp_runtime)
add_dependencies(sim_cli_test vsgrasp-sim)
# Scenarios, camera faults and the process loop (in process on memq://).
vsgrasp_test(sim_scenario_test scenario_test.cc vsgrasp_sim_process)
target_compile_definitions(sim_scenario_test PRIVATE
  VSGRASP_SIM_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/simulator/scenarios")
vsgrasp_test(sim_camera_faults_test camera_faults_test.cc vsgrasp_sim_process)
vsgrasp_test(sim_process_test sim_process_test.cc vsgrasp_sim_process)
target_compile_definitions(sim_cli_test PRIVATE
  VSGRASP_SIM_SCENARIOS_DIR="${CMAKE_SOURCE_DIR}/simulator/scenarios")
vsgrasp_test(sim_settings_test sim_settings_test.cc vsgrasp_sim_process)
# The hardware-in-the-loop mode: the M5 bus and the ARCOS robot as pure logic, and
# the pseudo-terminals in process (SlcanBus and SerialPort on the symlinks).
vsgrasp_test(sim_hil_m5_bus_test hil_m5_bus_test.cc vsgrasp_sim_hil)
vsgrasp_test(sim_hil_arcos_robot_test hil_arcos_robot_test.cc vsgrasp_sim_hil)
vsgrasp_test(sim_hil_process_test hil_process_test.cc vsgrasp_sim_process vsgrasp_can)
