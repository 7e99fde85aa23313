# vsgrasp-task: sends a task (FETCH, CANCEL) to the controller and follows it on
# SERVO_STATUS. The logic is the library vsgrasp_task_tool (task_follower.h,
# task_cancel.h), which the tests run in process; task_main.cc parses flags.
vsgrasp_library(vsgrasp_task_tool task_follower.cc task_cancel.cc)
target_link_libraries(vsgrasp_task_tool PUBLIC vsgrasp_task_progress vsgrasp_runtime vsgrasp_io
  vsgrasp_lcmtypes nlohmann_json::nlohmann_json)

add_executable(vsgrasp-task task_main.cc)
target_link_libraries(vsgrasp-task PRIVATE vsgrasp_task_tool)
