# A program of somebody else's that uses an installed vsgrasp: tests/install
# configures it with CMAKE_PREFIX_PATH=<the installed tree>, builds and runs it.
cmake_minimum_required(VERSION 3.25)
project(vsgrasp_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(vsgrasp 0.1 REQUIRED)

add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE
  vsgrasp::perception vsgrasp::math vsgrasp::handeye_opencv vsgrasp::lcmtypes
  vsgrasp::runtime vsgrasp::io vsgrasp::m5 vsgrasp::can vsgrasp::arcos)
