vsgrasp_test(rotation_test rotation_test.cc vsgrasp_math)
vsgrasp_test(kinematics_test kinematics_test.cc vsgrasp_math)
# Also checks every OpenCV method and the comparison (common/handeye_opencv).
vsgrasp_test(handeye_test handeye_test.cc vsgrasp_handeye_opencv)
# Compared against OpenCV's findHomography and decomposeHomographyMat.
vsgrasp_test(homography_test homography_test.cc vsgrasp_math opencv_calib3d)
vsgrasp_test(approach_law_test approach_law_test.cc vsgrasp_math)

vsgrasp_benchmark(kinematics_benchmark kinematics_benchmark.cc vsgrasp_math)
vsgrasp_benchmark(handeye_benchmark handeye_benchmark.cc vsgrasp_handeye_opencv)
vsgrasp_benchmark(homography_benchmark homography_benchmark.cc vsgrasp_math opencv_calib3d)
vsgrasp_benchmark(handeye_accuracy handeye_accuracy.cc vsgrasp_handeye_opencv)
