add_executable(vsgrasp-mark mark_main.cc)
target_link_libraries(vsgrasp-mark PRIVATE vsgrasp_mark vsgrasp_io)
# PDF output is optional: cairo is not one of vsgrasp's required dependencies
# (SVG and PNG need nothing extra). Where libcairo2-dev is installed, use it.
pkg_check_modules(CAIRO QUIET IMPORTED_TARGET cairo)
if(CAIRO_FOUND)
  target_link_libraries(vsgrasp-mark PRIVATE PkgConfig::CAIRO)
  target_compile_definitions(vsgrasp-mark PRIVATE VSGRASP_HAVE_CAIRO=1)
else()
  message(STATUS "vsgrasp-mark: cairo not found, PDF output disabled (install libcairo2-dev)")
endif()
