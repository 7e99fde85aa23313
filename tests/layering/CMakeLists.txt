# The layers only point down (check_layers.py states the rule); the self-test
# shows that a wrong include is caught.
add_test(NAME layering COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py
  ${PROJECT_SOURCE_DIR})
add_test(NAME layering_self_test COMMAND ${Python3_EXECUTABLE}
  ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py --self-test)
set_tests_properties(layering layering_self_test PROPERTIES TIMEOUT 60)
