# One small program per feature; each checks its own result (exit code), and runs as a test.
add_executable(example_01_own_compensator 01_own_compensator.cpp)
target_link_libraries(example_01_own_compensator PRIVATE shakearray_experiments)
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_01_own_compensator COMMAND example_01_own_compensator)
endif()
