# Perception tests (issue 3).
vsgrasp_test(payload_test payload_test.cc vsgrasp_perception)
