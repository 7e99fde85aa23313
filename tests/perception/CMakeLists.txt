# Perception tests (issue 3).
vsgrasp_test(payload_test payload_test.cc vsgrasp_perception)
vsgrasp_test(mark_test mark_test.cc vsgrasp_perception)
vsgrasp_test(mark_cli_test mark_cli_test.cc vsgrasp_perception)
add_dependencies(mark_cli_test vsgrasp-mark)
vsgrasp_test(ellipse_test ellipse_test.cc vsgrasp_perception)
