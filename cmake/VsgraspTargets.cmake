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

# vsgrasp_export(<target> <export-name> HEADERS <header>...): makes a library
# part of what `cmake --install` installs for other projects: the library as
# vsgrasp::<export-name> (also an alias in this tree, so that code reads the
# same inside and outside), its public headers under include/vsgrasp/ at their
# paths from the repository root. cmake/VsgraspInstall.cmake installs every
# target registered here; a header of an exported library may include only
# headers of exported libraries (tests/install builds a program that includes
# them all).
function(vsgrasp_export target export_name)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "HEADERS")
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    set(scope INTERFACE)
  else()
    set(scope PUBLIC)
  endif()
  target_sources(${target} ${scope} FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR}
    FILES ${arg_HEADERS})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  add_library(vsgrasp::${export_name} ALIAS ${target})
  set_property(GLOBAL APPEND PROPERTY VSGRASP_EXPORTED_TARGETS ${target})
endfunction()

# vsgrasp_script(<name> <template>): a program that is a shell script, made
# from <template> twice with configure_file(@ONLY): <build>/bin/<name>, which
# reads the source tree (@VSGRASP_SCRIPT_DATA@ is the source root,
# @VSGRASP_SCRIPT_TYPES@ <build>/python), and the copy `cmake --install`
# installs, which reads <prefix>/share/vsgrasp and the installed Python types,
# relative to where it is ($here: the script's own folder), so that nothing
# installed names the build or source tree.
function(vsgrasp_script name template)
  set(VSGRASP_SCRIPT_DATA "${PROJECT_SOURCE_DIR}")
  set(VSGRASP_SCRIPT_TYPES "${CMAKE_BINARY_DIR}/python")
  configure_file(${template} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${name}
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                     WORLD_READ WORLD_EXECUTE
    @ONLY)
  set(VSGRASP_SCRIPT_DATA "$here/../share/vsgrasp")
  set(VSGRASP_SCRIPT_TYPES "$here/../lib/python3/dist-packages")
  configure_file(${template} ${CMAKE_BINARY_DIR}/install-scripts/${name}
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                     WORLD_READ WORLD_EXECUTE
    @ONLY)
  set_property(GLOBAL APPEND PROPERTY VSGRASP_INSTALLED_SCRIPTS
    ${CMAKE_BINARY_DIR}/install-scripts/${name})
endfunction()
