# vsgrasp-detect: the mark detector (perception/mark_detector.h) on image files,
# one JSON line per image.
add_executable(vsgrasp-detect detect_main.cc)
target_link_libraries(vsgrasp-detect PRIVATE vsgrasp_perception vsgrasp_camera vsgrasp_io)
