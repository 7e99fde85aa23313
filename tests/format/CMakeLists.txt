# Every C/C++ file formatted as .clang-format says (clang-format 14, which
# scripts/install-deps installs: other versions format some constructs
# differently). format_self_test shows a misformatted file is caught.
find_program(VSGRASP_CLANG_FORMAT NAMES clang-format-14)
if(NOT VSGRASP_CLANG_FORMAT)
  set(VSGRASP_CLANG_FORMAT clang-format-14)  # the test then fails, naming the package
endif()
set(check ${CMAKE_CURRENT_SOURCE_DIR}/check_format.py)
add_test(NAME format COMMAND ${Python3_EXECUTABLE} ${check} ${VSGRASP_CLANG_FORMAT} ${PROJECT_SOURCE_DIR})
add_test(NAME format_self_test COMMAND ${Python3_EXECUTABLE} ${check} ${VSGRASP_CLANG_FORMAT} --self-test)
set_tests_properties(format format_self_test PROPERTIES TIMEOUT 120)
