add_subdirectory(math)
add_subdirectory(runtime)
add_subdirectory(mark)
