add_library(shakearray_compensators STATIC
  builtin.cpp
  dob.cpp
  ffc.cpp
  lti.cpp
  notch.cpp
  registry.cpp
  rfc.cpp)
shakearray_library(shakearray_compensators compensators)
target_link_libraries(shakearray_compensators PUBLIC shakearray_core)
