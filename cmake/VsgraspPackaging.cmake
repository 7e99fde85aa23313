# The Debian package: `cpack --config <build>/CPackConfig.cmake` (or
# `cmake --build <build> --target package`) writes vsgrasp_<version>_<arch>.deb
# with everything `cmake --install` installs (cmake/VsgraspInstall.cmake),
# stripped, under /usr. tests/install/package_test.sh unpacks it and runs it.
#
# Its dependencies are the Debian packages scripts/install-deps installs
# (scripts/deps/packages.txt), less those needed only to build and test the
# tree (VSGRASP_BUILD_ONLY_PACKAGES). The -dev packages stay: the package
# carries headers, static libraries and the CMake package, whose users link
# the same libraries.

set(VSGRASP_BUILD_ONLY_PACKAGES
  build-essential cmake git ca-certificates  # the toolchain and the source
  default-jdk-headless                       # javac, for the type jar (shipped built)
  libgtest-dev libbenchmark-dev clang-format-14 graphviz  # tests, benchmarks, docs
  systemd)                                   # systemd-analyze, for tests/install

file(STRINGS ${PROJECT_SOURCE_DIR}/scripts/deps/packages.txt package_lines)
set(VSGRASP_DEB_DEPENDS "")
set(listed "")
foreach(line ${package_lines})
  string(REGEX REPLACE "#.*" "" line "${line}")
  string(STRIP "${line}" line)
  if(line STREQUAL "")
    continue()
  endif()
  string(REGEX MATCH "^[^ \t]+" package "${line}")
  list(APPEND listed ${package})
  if(NOT package IN_LIST VSGRASP_BUILD_ONLY_PACKAGES)
    list(APPEND VSGRASP_DEB_DEPENDS ${package})
  endif()
endforeach()
foreach(package ${VSGRASP_BUILD_ONLY_PACKAGES})
  if(NOT package IN_LIST listed)
    message(FATAL_ERROR "cmake/VsgraspPackaging.cmake: build-only package '${package}' "
      "is not in scripts/deps/packages.txt")
  endif()
endforeach()
list(JOIN VSGRASP_DEB_DEPENDS ", " deb_depends)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME vsgrasp)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "vsgrasp developers")
set(CPACK_PACKAGE_CONTACT "vsgrasp developers <vsgrasp@users.noreply.github.com>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "visual-servo grasping for a mobile manipulator: perception, controller, simulator")
set(CPACK_PACKAGE_DESCRIPTION
  "Real-time processes on LCM that find a marked object with an eye-in-hand camera and grasp it by visual servoing, a MuJoCo stand-in for the hardware, the launcher, the tools, and the libraries (math core, mark codec, detector) with their CMake package.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)
# DESTDIR staging, so that the install sees CMAKE_INSTALL_PREFIX=/usr (the
# systemd unit is written for it).
set(CPACK_SET_DESTDIR ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${deb_depends}")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "build-essential, cmake")
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
include(CPack)
