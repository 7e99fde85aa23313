# The installed tree and the Debian package, as a user meets them (README.md,
# "Installing"). Each takes the whole build: run after `cmake --build`.
add_test(NAME install_tree_and_find_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
list(JOIN VSGRASP_BUILD_ONLY_PACKAGES " " build_only)
add_test(NAME debian_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          "${build_only}")
set_tests_properties(install_tree_and_find_package debian_package PROPERTIES TIMEOUT 300)
