vsgrasp_library(vsgrasp_launch launch_file.cc launcher.cc)
target_link_libraries(vsgrasp_launch PUBLIC vsgrasp_runtime)

add_executable(vsgrasp-launch launch_main.cc)
target_link_libraries(vsgrasp-launch PRIVATE vsgrasp_launch vsgrasp_io)
