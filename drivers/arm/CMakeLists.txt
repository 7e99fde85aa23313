# vsgrasp_arm_driver: the PowerCube arm and PG70 gripper driver's logic, on the M5
# codec and a CanBus (docs/hardware.md, "The arm driver"): module models, the bus
# scheduler, the start-up machine and ArmDriver (pure but for the CanBus it is
# handed), the start-up and probe conversations (bus_io.h), and the process loop
# (arm_driver_process.h) the tests run in process. vsgrasp-arm-driver parses flags.
vsgrasp_library(vsgrasp_arm_driver arm_driver_settings.cc module_model.cc bus_scheduler.cc
  startup.cc arm_driver.cc bus_io.cc)
target_link_libraries(vsgrasp_arm_driver PUBLIC vsgrasp_m5 vsgrasp_can vsgrasp_io
  vsgrasp_lcmtypes vsgrasp_base)
vsgrasp_library(vsgrasp_arm_driver_process arm_driver_process.cc)
target_link_libraries(vsgrasp_arm_driver_process PUBLIC vsgrasp_arm_driver vsgrasp_runtime)
add_executable(vsgrasp-arm-driver arm_driver_main.cc)
target_link_libraries(vsgrasp-arm-driver PRIVATE vsgrasp_arm_driver_process)
