# vsgrasp-latency: the pipeline's latency harness (README.md here). The joining
# and percentile arithmetic is a library with no I/O, unit-tested.
vsgrasp_library(vsgrasp_latency latency_stats.cc)

add_executable(vsgrasp-latency latency_main.cc)
target_link_libraries(vsgrasp-latency PRIVATE vsgrasp_latency vsgrasp_runtime vsgrasp_io
  nlohmann_json::nlohmann_json)
target_compile_definitions(vsgrasp-latency PRIVATE VSGRASP_PYTHON="${Python3_EXECUTABLE}")
