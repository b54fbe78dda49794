add_library(shakearray_compensators STATIC
  adaptive_ffc.cpp
  adaptive_rfc.cpp
  aic.cpp
  builtin.cpp
  dob.cpp
  ffc.cpp
  guard.cpp
  lti.cpp
  notch.cpp
  online.cpp
  registry.cpp
  rfc.cpp)
shakearray_library(shakearray_compensators compensators)
find_package(Threads REQUIRED)
target_link_libraries(shakearray_compensators PUBLIC shakearray_core Threads::Threads)
