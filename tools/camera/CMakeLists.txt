# vsgrasp-camera publishes frames from a device, a video file or an image folder
# on CAMERA_IMAGE (frame_source.h); the camera file and image_t conversion it
# shares with the processes are common/io.
vsgrasp_library(vsgrasp_camera frame_source.cc)
target_link_libraries(vsgrasp_camera PUBLIC vsgrasp_io ${OpenCV_LIBS})

add_executable(vsgrasp-camera camera_main.cc)
target_link_libraries(vsgrasp-camera PRIVATE vsgrasp_camera vsgrasp_runtime vsgrasp_io)
