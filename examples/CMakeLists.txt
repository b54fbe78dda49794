# One small program per feature; each checks its own result (exit code). Built two ways:
# in the main build (and run as a test), and on its own against an installed package,
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<prefix>
# which tests/install_test.sh does in the test suite.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(ShakeArrayExamples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  find_package(ShakeArray 0.2 REQUIRED)
endif()

add_executable(example_01_own_compensator 01_own_compensator.cpp)
target_link_libraries(example_01_own_compensator PRIVATE ShakeArray::experiments ShakeArray::alloc_counter)
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_01_own_compensator COMMAND example_01_own_compensator)
endif()

add_executable(example_02_drive_iteration 02_drive_iteration.cpp)
target_link_libraries(example_02_drive_iteration PRIVATE ShakeArray::experiments)
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_02_drive_iteration COMMAND example_02_drive_iteration)
endif()

add_executable(example_03_tune 03_tune.cpp)
target_link_libraries(example_03_tune PRIVATE ShakeArray::experiments)
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_03_tune COMMAND example_03_tune)
endif()

# A plugin: a MODULE library the tool loads (--plugin); the test runs it in the tool.
shakearray_add_compensator_plugin(example_04_lead_plugin 04_lead_plugin.cpp)
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_04_lead_plugin
    COMMAND shakearray simulate --no-plots --plugin $<TARGET_FILE:example_04_lead_plugin>
            --set compensator.name=lead --set simulate.time_scale=0.25 --out example_04_out)
  set_tests_properties(example_04_lead_plugin PROPERTIES WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endif()
