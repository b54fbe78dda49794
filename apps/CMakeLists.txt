# The command-line tool: it parses, calls the libraries and writes.
add_executable(shakearray
  shakearray/main.cpp
  shakearray/bench_command.cpp
  shakearray/freq_command.cpp
  shakearray/identify_command.cpp
  shakearray/iterate_command.cpp
  shakearray/tune_command.cpp
  shakearray/paper_command.cpp
  shakearray/simulate_command.cpp
  shakearray/validate_command.cpp)
target_link_libraries(shakearray PRIVATE shakearray_experiments shakearray_warnings)
