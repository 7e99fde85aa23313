# vsgrasp_perception: the object mark (payload codec, geometry, rendering, AprilTag
# registry) and the ring detector (METHOD §1, §5). A library; the tools and the
# perception process are thin shells over it.
add_library(vsgrasp_perception
  payload.cc
)
target_link_libraries(vsgrasp_perception PUBLIC vsgrasp_math ${OpenCV_LIBS})
target_include_directories(vsgrasp_perception PUBLIC ${CMAKE_SOURCE_DIR})
