# Camera support shared by processes and tools: the --camera file, image_t
# conversion with validation, frame sources. vsgrasp-camera publishes frames
# from a device, file or folder on CAMERA_IMAGE.
add_library(vsgrasp_camera camera_file.cc image_message.cc frame_source.cc)
target_link_libraries(vsgrasp_camera PUBLIC vsgrasp_lcmtypes ${OpenCV_LIBS})

add_executable(vsgrasp-camera camera_main.cc)
target_link_libraries(vsgrasp-camera PRIVATE vsgrasp_camera vsgrasp_runtime vsgrasp_cli)
