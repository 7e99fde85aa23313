# Perception tests: the detector's parts, the detector, the process.
vsgrasp_test(ellipse_test ellipse_test.cc vsgrasp_perception)
vsgrasp_test(qr_decode_test qr_decode_test.cc vsgrasp_perception)

# Synthetic scenes with ground truth, shared by the detector tests and benchmark.
add_library(vsgrasp_scene_generator STATIC scene_generator.cc)
target_link_libraries(vsgrasp_scene_generator PUBLIC vsgrasp_perception)
vsgrasp_test(scene_generator_test scene_generator_test.cc vsgrasp_scene_generator)
vsgrasp_benchmark(detector_benchmark detector_benchmark.cc vsgrasp_scene_generator)
vsgrasp_test(ring_detector_test ring_detector_test.cc vsgrasp_scene_generator)
vsgrasp_benchmark(decoder_benchmark decoder_benchmark.cc vsgrasp_scene_generator)
vsgrasp_test(code_reader_test code_reader_test.cc vsgrasp_scene_generator)
vsgrasp_test(mark_detector_test mark_detector_test.cc vsgrasp_scene_generator)
vsgrasp_test(perception_process_test perception_process_test.cc vsgrasp_perception_lcm vsgrasp_io vsgrasp_runtime)
add_dependencies(perception_process_test vsgrasp-perception)
# The process loop in process on memq:// (both clocks); the test above runs the
# binary on udpm.
vsgrasp_test(perception_process_loop_test perception_process_loop_test.cc vsgrasp_perception_process)
vsgrasp_benchmark(decoder_failures decoder_failures.cc vsgrasp_scene_generator)
vsgrasp_benchmark(pipeline_benchmark pipeline_benchmark.cc vsgrasp_scene_generator)
vsgrasp_test(perception_settings_test perception_settings_test.cc vsgrasp_perception_lcm)
