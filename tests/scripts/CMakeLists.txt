# Tests of the scripts and of what they need; nothing here is compiled.

# Every program, Python module and system file the tree uses comes from a
# package scripts/install-deps installs (or the base system), so a missing
# install step fails here on any machine, not only on a fresh one.
add_test(NAME install_deps_covers_every_invoked_program
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/install_deps_coverage.py
          ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/scripts/deps/packages.txt)
set_tests_properties(install_deps_covers_every_invoked_program PROPERTIES TIMEOUT 120)
