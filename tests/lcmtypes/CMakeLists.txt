vsgrasp_test(lcmtypes_test lcmtypes_test.cc vsgrasp_lcmtypes)
add_dependencies(lcmtypes_test vsgrasp_lcmtypes_python)
target_compile_definitions(lcmtypes_test PRIVATE
  VSGRASP_PYTHON_DIR="${CMAKE_BINARY_DIR}/python"
  VSGRASP_PYTHON3="${Python3_EXECUTABLE}")

# The jar lcm-spy loads must hold every type.
add_test(NAME lcmtypes_jar_holds_every_type
  COMMAND ${Java_JAR_EXECUTABLE} tf ${CMAKE_BINARY_DIR}/share/java/vsgrasp_lcmtypes.jar)
set_tests_properties(lcmtypes_jar_holds_every_type PROPERTIES
  PASS_REGULAR_EXPRESSION "vsgrasp_lcm/mark_detections_t.class.*vsgrasp_lcm/servo_status_t.class"
  TIMEOUT 60)
