vsgrasp_library(vsgrasp_episode episode_judge.cc)
target_link_libraries(vsgrasp_episode PUBLIC vsgrasp_lcmtypes vsgrasp_math vsgrasp_task_progress
  nlohmann_json::nlohmann_json)

add_executable(vsgrasp-episode episode_main.cc)
target_link_libraries(vsgrasp-episode PRIVATE vsgrasp_episode vsgrasp_runtime vsgrasp_io)
