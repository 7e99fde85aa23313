# vsgrasp-video: kinematic replay of an episode log in the simulator's world,
# rendered (eye-in-hand camera + outside view) into a video with OpenCV.
vsgrasp_library(vsgrasp_video replay.cc episode_renderer.cc)
target_link_libraries(vsgrasp_video PUBLIC vsgrasp_sim vsgrasp_lcmtypes ${OpenCV_LIBS})

add_executable(vsgrasp-video video_main.cc)
target_link_libraries(vsgrasp-video PRIVATE vsgrasp_video vsgrasp_io)
