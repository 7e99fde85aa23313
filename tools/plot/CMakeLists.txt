# vsgrasp-plot is Python (matplotlib, Debian's python3 packages); bin/ gets a
# small wrapper that points it at the generated vsgrasp_lcm package.
set(VSGRASP_PY_PATH "${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}")
configure_file(vsgrasp-plot.in ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/vsgrasp-plot
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                   WORLD_READ WORLD_EXECUTE
  @ONLY)
