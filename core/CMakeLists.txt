# The built-in default configuration is compiled in from configs/default.toml, so
# `shakearray freq` with no --config computes the paper's loop.
set(default_toml "${PROJECT_SOURCE_DIR}/configs/default.toml")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${default_toml}")
file(READ "${default_toml}" SHAKEARRAY_DEFAULT_TOML)
configure_file(default_config.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp" @ONLY)

# libmatio: a state space from a .mat file (lti_table.hpp); identify's lab records too.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET GLOBAL matio)
# KISS FFT's C++ class (header only, Debian's libkissfft-dev): every FFT of the project (fft.hpp).
find_path(KISSFFT_INCLUDE_DIR kissfft/kissfft.hh REQUIRED)
add_library(shakearray_core STATIC
  analytic.cpp
  compensator.cpp
  config.cpp
  dense_kernel.cpp
  fft.cpp
  frf_features.cpp
  loop.cpp
  loop_signals.cpp
  lti_table.cpp
  metrics.cpp
  motion.cpp
  param_table.cpp
  table_model_config.cpp
  table_params.cpp
  plant.cpp
  record.cpp
  resources.cpp
  safety.cpp
  safety_config.cpp
  signal.cpp
  simulation_options.cpp
  simulator.cpp
  specimen.cpp
  state_space.cpp
  suggest.cpp
  time_history.cpp
  tvc.cpp
  zoh_step.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp")
shakearray_library(shakearray_core core)
target_link_libraries(shakearray_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus "${LAPACKE_LIBRARY}" PkgConfig::MATIO hwy::hwy)
target_include_directories(shakearray_core PRIVATE "${LAPACKE_INCLUDE_DIR}" "${KISSFFT_INCLUDE_DIR}")
# The installed location of the shipped datasets/ and tools/ (resources.hpp): the last
# place searched, for programs linked against the installed package.
target_compile_definitions(shakearray_core PRIVATE
  SHAKEARRAY_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/shakearray")
shakearray_precompile(shakearray_core <Eigen/Dense> <nlohmann/json.hpp>)
# The FFT's complex products without C99 Annex G's recovery of infinite results from NaN
# (a test and a library call per product otherwise): the same values wherever the products
# are finite. GCC only: clang 14, the sanitizer build's compiler, has no such flag.
set_source_files_properties(fft.cpp metrics.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fcx-limited-range>")
