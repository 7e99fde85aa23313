# Command-line tools, one folder each. Shared helpers (strict number parsing,
# pose JSON) live in common/.
add_library(vsgrasp_cli common/cli.cc)
target_link_libraries(vsgrasp_cli PUBLIC vsgrasp_math nlohmann_json::nlohmann_json)

add_subdirectory(kin)
add_subdirectory(handeye)
add_subdirectory(mark)
add_subdirectory(launch)
add_subdirectory(plot)
add_subdirectory(camera)
add_subdirectory(episode)
add_subdirectory(campaign)  # campaign
add_subdirectory(detect)
add_subdirectory(calibrate_camera)
add_subdirectory(video)
add_subdirectory(latency)
add_subdirectory(calibrate_handeye)  # calibrate_handeye
