# Tests (run by ctest) and benchmarks (built, never run by ctest), mirroring the
# source tree: tests/controller/math/kinematics_test.cc tests controller/math/kinematics.h.

include(GoogleTest)

# vsgrasp_test(<name> <source> [libraries...]): one GoogleTest executable.
function(vsgrasp_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  # Tests that run a command-line tool find it next to themselves in bin/.
  target_compile_definitions(${name} PRIVATE
    VSGRASP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    VSGRASP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# vsgrasp_benchmark(<name> <source> [libraries...]): a Google Benchmark or
# table-printing harness; built with the project, run by hand (see README).
function(vsgrasp_benchmark name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    VSGRASP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
endfunction()

add_subdirectory(lcmtypes)
add_subdirectory(controller)
add_subdirectory(tools)
add_subdirectory(perception)
add_subdirectory(simulator)
add_subdirectory(scripts)
