# vsgrasp-estop: publishes ESTOP (engaged or released) a few times over 100 ms.
# The logic is vsgrasp_estop_tool (estop_sender.h); estop_main.cc parses flags.
vsgrasp_library(vsgrasp_estop_tool estop_sender.cc)
target_link_libraries(vsgrasp_estop_tool PUBLIC vsgrasp_runtime vsgrasp_lcmtypes
  nlohmann_json::nlohmann_json)

add_executable(vsgrasp-estop estop_main.cc)
target_link_libraries(vsgrasp-estop PRIVATE vsgrasp_estop_tool vsgrasp_io)
