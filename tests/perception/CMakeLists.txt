# Perception tests (issue 3).
vsgrasp_test(payload_test payload_test.cc vsgrasp_perception)
vsgrasp_test(mark_test mark_test.cc vsgrasp_perception)
vsgrasp_test(mark_cli_test mark_cli_test.cc vsgrasp_perception)
add_dependencies(mark_cli_test vsgrasp-mark)
vsgrasp_test(ellipse_test ellipse_test.cc vsgrasp_perception)

# Synthetic scenes with ground truth, shared by the detector tests and benchmark.
add_library(vsgrasp_scene_generator STATIC scene_generator.cc)
target_link_libraries(vsgrasp_scene_generator PUBLIC vsgrasp_perception)
vsgrasp_test(scene_generator_test scene_generator_test.cc vsgrasp_scene_generator)
vsgrasp_benchmark(detector_benchmark detector_benchmark.cc vsgrasp_scene_generator)
vsgrasp_test(ring_detector_test ring_detector_test.cc vsgrasp_scene_generator)
