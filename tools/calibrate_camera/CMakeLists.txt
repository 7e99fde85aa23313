# Camera calibration from checkerboard or AprilTag grid images (Zhang's method through OpenCV);
# the library is tested on synthesized images, the tool is a thin shell.
vsgrasp_library(vsgrasp_calibrate_camera calibrate_camera.cc)
target_link_libraries(vsgrasp_calibrate_camera PUBLIC vsgrasp_camera vsgrasp_math ${OpenCV_LIBS} apriltag::apriltag apriltag::apriltag-utils)

add_executable(vsgrasp-calibrate-camera calibrate_camera_main.cc)
target_link_libraries(vsgrasp-calibrate-camera PRIVATE vsgrasp_calibrate_camera vsgrasp_io)
