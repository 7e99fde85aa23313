# vsgrasp_mark: the object mark (docs/method.md §1): payload codec (payload.h), geometry,
# rendering and print files (mark.h), the AprilTag variant's registry
# (registry.h). Perception reads marks with it; the simulator prints them.
find_package(ZLIB REQUIRED)  # CRC-32 of the PNG pHYs chunk; OpenCV already needs zlib
vsgrasp_library(vsgrasp_mark payload.cc mark.cc registry.cc)
target_link_libraries(vsgrasp_mark PUBLIC
  vsgrasp_base opencv_core opencv_imgproc opencv_imgcodecs opencv_objdetect
  nlohmann_json::nlohmann_json apriltag::apriltag apriltag::apriltag-utils ZLIB::ZLIB)
vsgrasp_export(vsgrasp_mark mark HEADERS payload.h mark.h registry.h)
