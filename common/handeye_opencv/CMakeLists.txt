# vsgrasp_handeye_opencv: cv::calibrateHandEye's five methods and the comparison
# of every hand-eye method (CalibrateHandEye), for the calibration tools; kept
# out of vsgrasp_math so that the math core links Eigen only.
vsgrasp_library(vsgrasp_handeye_opencv handeye_opencv.cc)
target_link_libraries(vsgrasp_handeye_opencv PUBLIC vsgrasp_math opencv_core opencv_calib3d)
vsgrasp_export(vsgrasp_handeye_opencv handeye_opencv HEADERS handeye_opencv.h)
