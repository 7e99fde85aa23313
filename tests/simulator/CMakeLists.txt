# Simulator tests (issue 4): world model and kinematics, camera intrinsics, driver
# behaviour; the render benchmark is built, not run by ctest.
vsgrasp_test(sim_world_test world_test.cc vsgrasp_sim)
vsgrasp_test(sim_camera_renderer_test camera_renderer_test.cc vsgrasp_sim)
vsgrasp_benchmark(sim_render_benchmark render_benchmark.cc vsgrasp_sim)
