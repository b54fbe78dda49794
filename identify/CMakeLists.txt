# Identification: lab-data readers (CSV, text exports, LVM, .mat through libmatio, HDF5) and the Ceres
# fits of hydraulic, specimen and transfer models. Links core only.
find_package(Ceres 2 REQUIRED)
# libhdf5 (Debian's libhdf5-dev, serial): .h5 lab records (lab_h5.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBHDF5 REQUIRED IMPORTED_TARGET GLOBAL hdf5)
# PkgConfig::MATIO: found by core (core/CMakeLists.txt).
add_library(shakearray_identify STATIC
  fit.cpp
  hydraulic.cpp
  kinds.cpp
  closed_loop.cpp
  lab_data.cpp
  lab_h5.cpp
  lab_text.cpp
  modal.cpp
  order.cpp
  options.cpp
  fit_shared.cpp
  synthetic.cpp
  transfer.cpp)
shakearray_library(shakearray_identify identify)
target_link_libraries(shakearray_identify PUBLIC shakearray_core Ceres::ceres PRIVATE PkgConfig::MATIO PkgConfig::LIBHDF5)
shakearray_precompile(shakearray_identify <ceres/ceres.h> <Eigen/Dense>)
