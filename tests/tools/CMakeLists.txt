vsgrasp_test(kin_cli_test kin_cli_test.cc vsgrasp_math nlohmann_json::nlohmann_json)
add_dependencies(kin_cli_test vsgrasp-kin)
vsgrasp_test(handeye_cli_test handeye_cli_test.cc vsgrasp_math nlohmann_json::nlohmann_json)
add_dependencies(handeye_cli_test vsgrasp-handeye)

add_executable(fake_process fake_process.cc)
target_link_libraries(fake_process PRIVATE vsgrasp_runtime)
vsgrasp_test(launch_file_test launch_file_test.cc vsgrasp_launch)
vsgrasp_test(launch_test launch_test.cc)
add_dependencies(launch_test vsgrasp-launch fake_process)
vsgrasp_test(plot_test plot_test.cc vsgrasp_lcmtypes nlohmann_json::nlohmann_json)
add_dependencies(plot_test vsgrasp_lcmtypes_python)
vsgrasp_test(camera_test camera_test.cc vsgrasp_camera)
add_dependencies(camera_test vsgrasp-camera)
vsgrasp_test(episode_judge_test episode_judge_test.cc vsgrasp_episode)
vsgrasp_test(campaign_test campaign_test.cc vsgrasp_campaign)  # campaign
add_dependencies(campaign_test vsgrasp-campaign)  # campaign
vsgrasp_test(detect_cli_test detect_cli_test.cc vsgrasp_perception vsgrasp_camera nlohmann_json::nlohmann_json)
add_dependencies(detect_cli_test vsgrasp-detect)
# The shipped launch files name these programs.
add_dependencies(launch_test vsgrasp-sim vsgrasp-perception vsgrasp-controller)
vsgrasp_test(calibrate_camera_test calibrate_camera_test.cc vsgrasp_calibrate_camera nlohmann_json::nlohmann_json)
add_dependencies(calibrate_camera_test vsgrasp-calibrate-camera)
vsgrasp_test(latency_test latency_test.cc vsgrasp_latency nlohmann_json::nlohmann_json)
add_dependencies(latency_test vsgrasp-latency vsgrasp-sim vsgrasp-perception vsgrasp-controller fake_process)
vsgrasp_test(video_test video_test.cc vsgrasp_video nlohmann_json::nlohmann_json)
add_dependencies(video_test vsgrasp-video)
vsgrasp_test(calibrate_handeye_test calibrate_handeye_test.cc vsgrasp_calibrate_handeye vsgrasp_sim_process vsgrasp_camera)  # calibrate_handeye
add_dependencies(calibrate_handeye_test vsgrasp-calibrate-handeye vsgrasp-sim)  # calibrate_handeye
vsgrasp_test(episode_test episode_test.cc nlohmann_json::nlohmann_json)
add_dependencies(episode_test vsgrasp-episode vsgrasp-sim vsgrasp-perception vsgrasp-controller vsgrasp-launch)
