# What `cmake --install <build> [--prefix P] [--strip]` installs, in the FHS
# places (docs/install.md lists the tree):
#
#   bin/                          every program of <build>/bin
#   lib/<arch>/libvsgrasp_*.a     the exported libraries (vsgrasp_export())
#   lib/<arch>/cmake/vsgrasp/     the CMake package: find_package(vsgrasp)
#   include/vsgrasp/              their headers at their paths from the repository
#                                 root, and the generated LCM headers
#   lib/python3/dist-packages/    the generated Python types (vsgrasp_lcm)
#   lib/systemd/system/           vsgrasp-robot.service (installed, not enabled)
#   share/java/                   the type jar for lcm-spy (vsgrasp-spy)
#   share/vsgrasp/                the data the programs read, at their source
#                                 paths (common/io/install_layout.h): config/
#                                 (settings and launch files), simulator/models/,
#                                 simulator/scenarios/, the plot scripts,
#                                 lcmtypes/*.lcm
#   share/doc/vsgrasp/            README.md and docs/
#
# Nothing installed refers to the build or source tree, and nothing depends
# on the prefix except the systemd unit (systemd needs absolute paths; it is
# written at install time for the prefix installed to).

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(VSGRASP_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/vsgrasp)
set(VSGRASP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/vsgrasp)
set(VSGRASP_INSTALL_PYTHONDIR lib/python3/dist-packages)  # Debian's, for any Python 3

# --- programs: every executable target that lands in <build>/bin (tests and
# benchmarks set their own output folders), found by walking the tree so that a
# new tool is installed without a line here; tests/install checks that bin/ of
# the installed tree equals <build>/bin.
function(vsgrasp_collect_programs dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  set(programs "")
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    get_target_property(out_dir ${t} RUNTIME_OUTPUT_DIRECTORY)
    if(type STREQUAL "EXECUTABLE" AND out_dir STREQUAL "${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
      list(APPEND programs ${t})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    vsgrasp_collect_programs(${sub} sub_programs)
    list(APPEND programs ${sub_programs})
  endforeach()
  set(${out} ${programs} PARENT_SCOPE)
endfunction()
vsgrasp_collect_programs(${PROJECT_SOURCE_DIR} VSGRASP_PROGRAMS)
install(TARGETS ${VSGRASP_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The programs that are scripts, in their installed form (vsgrasp_script()).
get_property(VSGRASP_INSTALLED_SCRIPTS GLOBAL PROPERTY VSGRASP_INSTALLED_SCRIPTS)
install(PROGRAMS ${VSGRASP_INSTALLED_SCRIPTS} DESTINATION ${CMAKE_INSTALL_BINDIR})

# --- libraries, headers and the CMake package.
get_property(VSGRASP_EXPORTED_TARGETS GLOBAL PROPERTY VSGRASP_EXPORTED_TARGETS)
install(TARGETS ${VSGRASP_EXPORTED_TARGETS} EXPORT vsgraspTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  FILE_SET HEADERS DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vsgrasp)
install(TARGETS vsgrasp_lcmtypes EXPORT vsgraspTargets
  FILE_SET HEADERS DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vsgrasp
  FILE_SET generated DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vsgrasp)
install(EXPORT vsgraspTargets NAMESPACE vsgrasp:: DESTINATION ${VSGRASP_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vsgraspConfig.cmake.in
  ${CMAKE_BINARY_DIR}/cmake/vsgraspConfig.cmake
  INSTALL_DESTINATION ${VSGRASP_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so only the same minor is compatible.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/vsgraspConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_BINARY_DIR}/cmake/vsgraspConfig.cmake
  ${CMAKE_BINARY_DIR}/cmake/vsgraspConfigVersion.cmake
  DESTINATION ${VSGRASP_INSTALL_CMAKEDIR})
# `--strip` (and the .deb) strips programs; static libraries lose their debug
# information too (their symbols stay: they must still link). Without it they
# keep everything, for a developer's install.
set(archives "")
foreach(t ${VSGRASP_EXPORTED_TARGETS})
  get_target_property(type ${t} TYPE)
  if(type STREQUAL "STATIC_LIBRARY")
    list(APPEND archives "$<TARGET_FILE_NAME:${t}>")
  endif()
endforeach()
install(CODE "
  if(CMAKE_INSTALL_DO_STRIP)
    foreach(a ${archives})
      execute_process(COMMAND \"${CMAKE_STRIP}\" --strip-debug
        \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/\${a}\"
        RESULT_VARIABLE rc)
      if(NOT rc EQUAL 0)
        message(FATAL_ERROR \"strip --strip-debug \${a} failed\")
      endif()
    endforeach()
  endif()")

# --- the protocol for other languages.
get_target_property(jar vsgrasp_lcmtypes_jar JAR_FILE)
install(FILES ${jar} DESTINATION ${CMAKE_INSTALL_DATADIR}/java)
install(DIRECTORY ${CMAKE_BINARY_DIR}/python/vsgrasp_lcm DESTINATION ${VSGRASP_INSTALL_PYTHONDIR}
  PATTERN __pycache__ EXCLUDE)

# --- data, at their source paths (common/io/install_layout.h).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${VSGRASP_INSTALL_DATADIR}/config
  PATTERN systemd EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/simulator/models ${PROJECT_SOURCE_DIR}/simulator/scenarios
  DESTINATION ${VSGRASP_INSTALL_DATADIR}/simulator)
install(FILES ${PROJECT_SOURCE_DIR}/tools/plot/vsgrasp_plot.py ${PROJECT_SOURCE_DIR}/tools/plot/lcmlog.py
  DESTINATION ${VSGRASP_INSTALL_DATADIR}/tools/plot)
install(FILES ${PROJECT_SOURCE_DIR}/tools/campaign/campaign_plot.py
  DESTINATION ${VSGRASP_INSTALL_DATADIR}/tools/campaign)
install(FILES ${PROJECT_SOURCE_DIR}/tools/latency/latency_plot.py
  DESTINATION ${VSGRASP_INSTALL_DATADIR}/tools/latency)
file(GLOB lcm_files ${PROJECT_SOURCE_DIR}/lcmtypes/*.lcm)
install(FILES ${lcm_files} ${PROJECT_SOURCE_DIR}/lcmtypes/README.md
  DESTINATION ${VSGRASP_INSTALL_DATADIR}/lcmtypes)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

# --- the robot at boot: written for the prefix being installed to (also when
# it differs from the configured one: --prefix, the .deb's /usr).
install(CODE "
  set(VSGRASP_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
  configure_file(\"${PROJECT_SOURCE_DIR}/config/systemd/vsgrasp-robot.service.in\"
    \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/vsgrasp-robot.service\" @ONLY)
  list(APPEND CMAKE_INSTALL_MANIFEST_FILES
    \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/vsgrasp-robot.service\")
  message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/vsgrasp-robot.service\")")
