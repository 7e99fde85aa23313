add_executable(vsgrasp-kin kin_main.cc)
target_link_libraries(vsgrasp-kin PRIVATE vsgrasp_io)
