# Drive iteration: the measured N x N transfer matrix of the loop, its regularized
# inverse, and the offline inverse-FRF iteration of the drive. Links core only; the runs
# it iterates on are the caller's (experiments/runs/iterate_run.hpp).
add_library(shakearray_iterate STATIC
  drive_file.cpp
  drive_iteration.cpp
  options.cpp
  transfer_matrix.cpp)
shakearray_library(shakearray_iterate iterate)
target_link_libraries(shakearray_iterate PUBLIC shakearray_core)
