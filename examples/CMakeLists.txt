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

# example(NAME): NAME.cpp built as example_NAME, linked with the package's experiments
# library, and run as a test in the main build.
function(shakearray_example name)
  add_executable(example_${name} ${name}.cpp)
  target_link_libraries(example_${name} PRIVATE ShakeArray::experiments ${ARGN})
  if(SHAKEARRAY_BUILD_TESTS)
    add_test(NAME example_${name} COMMAND example_${name})
  endif()
endfunction()

# A plugin: a MODULE library the tool loads (--plugin); the test runs it in the tool. Built
# always: the test suite loads it.
shakearray_add_compensator_plugin(example_02_lead_plugin 02_lead_plugin.cpp)
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_02_lead_plugin
    COMMAND shakearray simulate --no-plots --plugin $<TARGET_FILE:example_02_lead_plugin>
            --set compensator.name=lead --set simulate.time_scale=0.25 --out example_02_out)
  set_tests_properties(example_02_lead_plugin PROPERTIES WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endif()
# The rest, unless SHAKEARRAY_BUILD_EXAMPLES is OFF (CI's sanitizer build: the examples'
# library code is the tests', and they run in the release build).
if(DEFINED SHAKEARRAY_BUILD_EXAMPLES AND NOT SHAKEARRAY_BUILD_EXAMPLES)
  return()
endif()
shakearray_example(01_own_compensator ShakeArray::alloc_counter)
shakearray_example(03_fit_from_csv)
shakearray_example(04_fit_from_dspace_mat)
shakearray_example(05_lab_as_plant)
shakearray_example(06_drive_iteration)
shakearray_example(07_tune)
shakearray_example(08_suite_heatmap)
shakearray_example(09_fault_study)

# The Python twins (NN_*.py) and example 10, run against this build's module; and example
# 11, the Octave script, on the files the CLI writes with --format mat (skipped, saying so,
# where Octave is absent).
if(SHAKEARRAY_BUILD_TESTS AND SHAKEARRAY_HAVE_PYTHON_MODULE)
  file(GLOB python_examples CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.py")
  foreach(py ${python_examples})
    get_filename_component(name "${py}" NAME_WE)
    add_test(NAME example_${name}_py COMMAND "${SHAKEARRAY_PYTHON}" "${py}")
    set_tests_properties(example_${name}_py PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg")
  endforeach()
endif()
if(SHAKEARRAY_BUILD_TESTS)
  add_test(NAME example_11_octave_loads_results
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/11_octave_loads_results.sh" $<TARGET_FILE:shakearray>)
  set_tests_properties(example_11_octave_loads_results PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
