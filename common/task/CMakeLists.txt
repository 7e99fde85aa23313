# vsgrasp_task_progress: the client's side of the task protocol, how far a task
# got and how it ended from SERVO_STATUS (task_progress.h); vsgrasp-episode's
# judge and vsgrasp-task share it.
vsgrasp_library(vsgrasp_task_progress task_progress.cc)
target_link_libraries(vsgrasp_task_progress PUBLIC vsgrasp_lcmtypes)
