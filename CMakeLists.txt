cmake_minimum_required(VERSION 3.25)
project(vsgrasp VERSION 0.1.0 LANGUAGES C CXX)

# vsgrasp: visual-servo grasping for a mobile manipulator.
# Layout (see README.md, "Code map"); each layer uses only the layers below it
# (tests/layering keeps it so):
#   lcmtypes/    the LCM protocol; C++, Java and Python generated at build time
#   common/      the ground floor: math core, process runtime, parsing and files,
#                the mark's codec, serial devices, CAN transports, the M5 codec
#   perception/  ring and code detector, the perception process
#   controller/  the switching servo and the controller process
#   simulator/   the MuJoCo 2.2 stand-in for base, arm, gripper and camera
#   tools/       command-line tools and the launcher (may use every layer)
#   tests/       GoogleTest tests and benchmarks, mirroring the source folders

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Benchmarks and real-time loops are meaningless in Debug; default to optimized
  # code with asserts (VSGRASP_DEMAND stays on in every build type).
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Every program a user runs goes to <build>/bin, libraries to <build>/lib; tests
# and benchmarks to folders of their own (tests/CMakeLists.txt).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(VsgraspDependencies)
include(VsgraspTargets)

enable_testing()

add_subdirectory(lcmtypes)
add_subdirectory(common)
add_subdirectory(controller)
add_subdirectory(perception)
add_subdirectory(simulator)
add_subdirectory(drivers)
add_subdirectory(tools)
add_subdirectory(tests)
