# The command-line tool: experiments/cli/ parses, calls the libraries and writes.
add_executable(shakearray shakearray/main.cpp)
target_link_libraries(shakearray PRIVATE shakearray_experiments shakearray_warnings)
