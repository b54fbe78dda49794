# Tuning: bounded, constrained minimization by NLopt (algorithms by name), and what a
# tuning measures on the loop in the frequency view. Links core only; the problems it
# solves are built by the caller (experiments/runs/tune_run.hpp).
find_package(NLopt 2.7 REQUIRED)
add_library(shakearray_tune STATIC
  loop_measures.cpp
  optimizer.cpp
  options.cpp)
shakearray_library(shakearray_tune tune)
target_link_libraries(shakearray_tune PUBLIC shakearray_core PRIVATE NLopt::nlopt)
