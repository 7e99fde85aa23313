# vsgrasp-base-driver: the tracked base over its serial line (docs/hardware.md
# §4). The driver is a class with time passed in (base_driver.h) over a byte
# stream (byte_transport.h) and a BaseProtocol (common/arcos); the process loop
# is a class too (base_driver_process.h), so tests run both in process against
# a scripted robot; base_driver_main.cc parses flags and opens the port.
vsgrasp_library(vsgrasp_base_driver base_driver.cc base_driver_settings.cc)
target_link_libraries(vsgrasp_base_driver PUBLIC
  vsgrasp_arcos vsgrasp_serial vsgrasp_io vsgrasp_lcmtypes vsgrasp_base)
vsgrasp_library(vsgrasp_base_driver_process base_driver_process.cc)
target_link_libraries(vsgrasp_base_driver_process PUBLIC
  vsgrasp_base_driver vsgrasp_runtime nlohmann_json::nlohmann_json)
add_executable(vsgrasp-base-driver base_driver_main.cc)
target_link_libraries(vsgrasp-base-driver PRIVATE vsgrasp_base_driver_process vsgrasp_io)
