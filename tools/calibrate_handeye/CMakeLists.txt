# Active calibration: the arm visits known configurations, the camera images a
# checkerboard at each; intrinsics (Zhang) and ee_T_cam (docs/method.md §3) are fitted and
# written only when they pass their checks. The library has no I/O (tested on
# rendered views); vsgrasp-calibrate-handeye drives the arm over LCM.
vsgrasp_library(vsgrasp_calibrate_handeye calibrate_handeye.cc)
target_link_libraries(vsgrasp_calibrate_handeye PUBLIC vsgrasp_calibrate_camera vsgrasp_handeye_opencv vsgrasp_io ${OpenCV_LIBS})

add_executable(vsgrasp-calibrate-handeye calibrate_handeye_main.cc)
target_link_libraries(vsgrasp-calibrate-handeye PRIVATE vsgrasp_calibrate_handeye vsgrasp_camera vsgrasp_runtime vsgrasp_lcmtypes)
