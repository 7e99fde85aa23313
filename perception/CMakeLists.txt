# vsgrasp_perception: the ring detector, the code reader and MarkDetector
# (docs/method.md §4.1's features, §1's code). A library; the tools and the perception
# process are thin shells over it. The mark itself is common/mark.
vsgrasp_library(vsgrasp_perception
  ellipse.cc
  ring_detector.cc
  qr_decode.cc
  code_reader.cc
  mark_detector.cc
)
target_link_libraries(vsgrasp_perception PUBLIC
  vsgrasp_mark vsgrasp_math ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  apriltag::apriltag apriltag::apriltag-utils PkgConfig::ZBAR)
# Installed for other programs as vsgrasp::perception (the detector alone; the
# process libraries below stay inside the tree).
vsgrasp_export(vsgrasp_perception perception HEADERS
  ellipse.h ring_detector.h qr_decode.h code_reader.h mark_detector.h)

# The perception process: a thin LCM shell over MarkDetector. Its loop is a
# class (perception_process.h) so tests run it in process on LCM memq://;
# vsgrasp-perception only parses its command line. Its tuning knobs are a
# settings file (perception_settings.h).
vsgrasp_library(vsgrasp_perception_lcm detection_message.cc perception_settings.cc)
target_link_libraries(vsgrasp_perception_lcm PUBLIC vsgrasp_perception vsgrasp_lcmtypes vsgrasp_io)
vsgrasp_library(vsgrasp_perception_process perception_process.cc)
target_link_libraries(vsgrasp_perception_process PUBLIC
  vsgrasp_perception_lcm vsgrasp_io vsgrasp_runtime vsgrasp_base)
add_executable(vsgrasp-perception perception_main.cc)
target_link_libraries(vsgrasp-perception PRIVATE vsgrasp_perception_process)
