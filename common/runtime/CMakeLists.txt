# vsgrasp_runtime: what every process needs on the protocol (LCM URL, stop
# signals, heartbeats, wall or simulated clock; a publishing thread fed by a
# lock-free queue; real-time scheduling; pose_t conversion). See runtime.h,
# publish_queue.h, realtime.h, pose.h.
vsgrasp_library(vsgrasp_runtime runtime.cc publish_queue.cc realtime.cc udp_ports.cc)
target_link_libraries(vsgrasp_runtime PUBLIC vsgrasp_lcmtypes Eigen3::Eigen Threads::Threads)
vsgrasp_export(vsgrasp_runtime runtime HEADERS runtime.h publish_queue.h realtime.h pose.h udp_ports.h)
