add_subdirectory(math)
add_subdirectory(runtime)
add_subdirectory(io)
add_subdirectory(mark)
