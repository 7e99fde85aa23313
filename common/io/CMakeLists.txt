# vsgrasp_io: files and text from outside: strict number and JSON parsing, pose
# JSON and the option loop (cli.h), the --camera file (camera_file.h), image_t
# conversion with validation (image_message.h), settings files (settings.h).
vsgrasp_library(vsgrasp_io cli.cc camera_file.cc image_message.cc settings.cc install_layout.cc)
target_link_libraries(vsgrasp_io PUBLIC
  vsgrasp_math vsgrasp_lcmtypes nlohmann_json::nlohmann_json opencv_core opencv_imgproc
  PRIVATE yaml-cpp)
vsgrasp_export(vsgrasp_io io HEADERS
  cli.h camera_file.h image_message.h settings.h install_layout.h)
# A program of the build tree reads its data (settings, models, scenarios) from
# the source tree; an installed one from <prefix>/share/vsgrasp (install_layout.h).
target_compile_definitions(vsgrasp_io PRIVATE VSGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
