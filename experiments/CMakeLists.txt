# Runs built from a configuration, the paper's sections (computed), and their writers.
add_library(shakearray_experiments STATIC
  conformance.cpp
  figures.cpp
  identify_run.cpp
  iterate_report.cpp
  iterate_run.cpp
  online.cpp
  output.cpp
  paper.cpp
  paper_report.cpp
  run.cpp
  tune_report.cpp
  tune_run.cpp)
shakearray_library(shakearray_experiments experiments)
find_package(Threads REQUIRED)
target_link_libraries(shakearray_experiments PUBLIC shakearray_compensators shakearray_identify shakearray_iterate shakearray_tune Threads::Threads)
target_compile_definitions(shakearray_experiments PRIVATE SHAKEARRAY_DEFAULT_PYTHON="${SHAKEARRAY_PYTHON}")
