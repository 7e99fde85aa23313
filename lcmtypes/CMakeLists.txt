# The LCM protocol. lcm-gen turns lcmtypes/*.lcm into C++ headers, a Java jar
# (for lcm-spy) and a Python package (for analysis scripts) at build time;
# generated code is never committed.
#
#   C++:    target vsgrasp_lcmtypes; #include "vsgrasp_lcm/image_t.hpp"
#   Java:   <build>/share/java/vsgrasp_lcmtypes.jar
#   Python: <build>/python (put it on PYTHONPATH; import vsgrasp_lcm)

file(GLOB VSGRASP_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(gen ${CMAKE_CURRENT_BINARY_DIR})

set(cpp_out "")
set(java_out "")
set(py_out ${CMAKE_BINARY_DIR}/python/vsgrasp_lcm/__init__.py)
foreach(lcm_file ${VSGRASP_LCM_FILES})
  get_filename_component(type ${lcm_file} NAME_WE)
  list(APPEND cpp_out ${gen}/cpp/vsgrasp_lcm/${type}.hpp)
  list(APPEND java_out ${gen}/java/vsgrasp_lcm/${type}.java)
  list(APPEND py_out ${CMAKE_BINARY_DIR}/python/vsgrasp_lcm/${type}.py)
endforeach()

add_custom_command(
  OUTPUT ${cpp_out}
  COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std c++11 --cpp-hpath ${gen}/cpp ${VSGRASP_LCM_FILES}
  DEPENDS ${VSGRASP_LCM_FILES}
  COMMENT "lcm-gen: C++ headers"
  VERBATIM)
add_custom_command(
  OUTPUT ${java_out}
  COMMAND ${LCM_GEN_EXECUTABLE} --java --jpath ${gen}/java ${VSGRASP_LCM_FILES}
  DEPENDS ${VSGRASP_LCM_FILES}
  COMMENT "lcm-gen: Java sources"
  VERBATIM)
add_custom_command(
  OUTPUT ${py_out}
  COMMAND ${LCM_GEN_EXECUTABLE} --python --ppath ${CMAKE_BINARY_DIR}/python ${VSGRASP_LCM_FILES}
  DEPENDS ${VSGRASP_LCM_FILES}
  COMMENT "lcm-gen: Python package"
  VERBATIM)

add_custom_target(vsgrasp_lcmtypes_cpp DEPENDS ${cpp_out})
add_library(vsgrasp_lcmtypes INTERFACE)
add_dependencies(vsgrasp_lcmtypes vsgrasp_lcmtypes_cpp)
# The generated headers ("vsgrasp_lcm/image_t.hpp") and lcmtypes/channels.h;
# installed as vsgrasp::lcmtypes (cmake/VsgraspInstall.cmake) under include/vsgrasp/.
# (Two file sets: a build folder may lie inside the source tree, and one set's
# base folders may not contain one another.)
target_sources(vsgrasp_lcmtypes INTERFACE
  FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR} FILES ${CMAKE_CURRENT_SOURCE_DIR}/channels.h
  FILE_SET generated TYPE HEADERS BASE_DIRS ${gen}/cpp FILES ${cpp_out})
target_link_libraries(vsgrasp_lcmtypes INTERFACE PkgConfig::LCM)
set_target_properties(vsgrasp_lcmtypes PROPERTIES EXPORT_NAME lcmtypes)
add_library(vsgrasp::lcmtypes ALIAS vsgrasp_lcmtypes)

# The jar lcm-spy loads (scripts/spy puts it on the class path).
set(CMAKE_JAVA_INCLUDE_PATH ${LCM_JAR})
add_jar(vsgrasp_lcmtypes_jar
  SOURCES ${java_out}
  INCLUDE_JARS ${LCM_JAR}
  OUTPUT_NAME vsgrasp_lcmtypes
  OUTPUT_DIR ${CMAKE_BINARY_DIR}/share/java)
add_custom_target(vsgrasp_lcmtypes_python ALL DEPENDS ${py_out})
# add_jar builds by default (ALL) already.
