# vsgrasp_io: files and text from outside: strict number and JSON parsing, pose
# JSON and the option loop (cli.h), the --camera file (camera_file.h), image_t
# conversion with validation (image_message.h), settings files (settings.h).
vsgrasp_library(vsgrasp_io cli.cc camera_file.cc image_message.cc settings.cc)
target_link_libraries(vsgrasp_io PUBLIC
  vsgrasp_math vsgrasp_lcmtypes nlohmann_json::nlohmann_json opencv_core opencv_imgproc
  PRIVATE yaml-cpp)
# Settings names ("paper") are files of the repository's config/ folder.
target_compile_definitions(vsgrasp_io PRIVATE VSGRASP_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
