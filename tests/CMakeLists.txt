# Tests (run by ctest) and benchmarks (built, never run by ctest), mirroring the
# source tree: tests/common/math/kinematics_test.cc tests common/math/kinematics.h.
#
# <build>/bin holds only the programs a user runs. Test executables (and the
# helper programs tests spawn) go to <build>/tests/bin, benchmarks to
# <build>/benchmarks; ctest finds the tests where they are.
set(VSGRASP_TEST_BIN_DIR ${CMAKE_BINARY_DIR}/tests/bin)
set(VSGRASP_BENCHMARK_BIN_DIR ${CMAKE_BINARY_DIR}/benchmarks)

include(GoogleTest)

# vsgrasp_test_program(<name> <source>): an executable of the test suite (a test
# or a program a test spawns), in VSGRASP_TEST_BIN_DIR. Tests include their own
# helpers from the repository root ("tests/tools/run_command.h"); the programs
# a user runs are found in VSGRASP_BIN_DIR, the test programs in
# VSGRASP_TEST_BIN_DIR.
function(vsgrasp_test_program name source)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${VSGRASP_TEST_BIN_DIR})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    VSGRASP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    VSGRASP_TEST_BIN_DIR="${VSGRASP_TEST_BIN_DIR}"
    VSGRASP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

# vsgrasp_test(<name> <source> [libraries...]): one GoogleTest executable.
function(vsgrasp_test name source)
  vsgrasp_test_program(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# vsgrasp_benchmark(<name> <source> [libraries...]): a Google Benchmark or
# table-printing harness; built with the project, run by hand (see README).
function(vsgrasp_benchmark name source)
  add_executable(${name} ${source})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${VSGRASP_BENCHMARK_BIN_DIR})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    VSGRASP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
endfunction()

add_subdirectory(lcmtypes)
add_subdirectory(common)
add_subdirectory(controller)
add_subdirectory(tools)
add_subdirectory(perception)
add_subdirectory(simulator)
add_subdirectory(drivers)
add_subdirectory(layering)
add_subdirectory(scripts)
add_subdirectory(format)
