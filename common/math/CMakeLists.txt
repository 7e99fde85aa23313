# vsgrasp_math: the pure math core (docs/method.md §2-§4). No I/O, Eigen only, fixed-size
# types and no heap allocation in the per-cycle functions. Every process, the
# tools and the tests link it.
vsgrasp_library(vsgrasp_math
  rotation.cc
  kinematics.cc
  handeye.cc
  homography.cc
  approach_law.cc
)
target_link_libraries(vsgrasp_math PUBLIC vsgrasp_base Eigen3::Eigen)
vsgrasp_export(vsgrasp_math math HEADERS
  rotation.h kinematics.h handeye.h homography.h approach_law.h)
