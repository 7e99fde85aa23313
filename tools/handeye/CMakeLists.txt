add_executable(vsgrasp-handeye handeye_main.cc)
target_link_libraries(vsgrasp-handeye PRIVATE vsgrasp_cli)
