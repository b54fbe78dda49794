# Identification: lab-data readers (CSV, MTS text, .mat through libmatio) and the Ceres
# fits of hydraulic, specimen and transfer models. Links core only.
find_package(Ceres 2 REQUIRED)
# PkgConfig::MATIO: found by core (core/CMakeLists.txt).
add_library(shakearray_identify STATIC
  fit.cpp
  hydraulic.cpp
  kinds.cpp
  lab_data.cpp
  modal.cpp
  options.cpp
  fit_shared.cpp
  synthetic.cpp
  transfer.cpp)
shakearray_library(shakearray_identify identify)
target_link_libraries(shakearray_identify PUBLIC shakearray_core Ceres::ceres PRIVATE PkgConfig::MATIO)
shakearray_precompile(shakearray_identify <ceres/ceres.h> <Eigen/Dense>)
