# How vsgrasp's own targets are declared.
#
# Headers are included by their path from the repository root
# (#include "common/math/kinematics.h"), so a library exposes the root as its
# include directory and nothing else; there is no global include path. Which
# folder may include which is kept by tests/layering (the layers only point
# down: lcmtypes/ and common/ at the bottom, the processes above them, tools/ on
# top).

# vsgrasp_library(<name> [INTERFACE] <sources>...): a static (or header-only)
# library of the project.
function(vsgrasp_library name)
  if(ARGV1 STREQUAL "INTERFACE")
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  else()
    add_library(${name} ${ARGN})
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  endif()
endfunction()
