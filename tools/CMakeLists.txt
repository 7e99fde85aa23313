# Command-line tools, one folder each, on top of every layer: a tool may use any
# library of the project; nothing below tools/ uses a tool's code. Their shared
# strict parsing and pose JSON is common/io.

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
add_subdirectory(calibrate_handeye)
add_subdirectory(spy)
add_subdirectory(task)
add_subdirectory(estop)
