# vsgrasp_math: the pure math core (METHOD §2-§4). No I/O, fixed-size Eigen types,
# no heap allocation in the per-cycle functions. Controller, perception,
# simulator tests and the command-line tools all link it.
add_library(vsgrasp_math
  rotation.cc
  kinematics.cc
  handeye.cc
  homography.cc
  approach_law.cc
)
target_link_libraries(vsgrasp_math PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
target_include_directories(vsgrasp_math PUBLIC ${CMAKE_SOURCE_DIR})
