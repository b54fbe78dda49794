// Compiled into every program that links ShakeArray::core from an installed package
// (ShakeArrayConfig.cmake adds it as an interface source): registers the package's
// share/shakearray as a resource root (core/resources.hpp), so that a program of one's own
// finds the shipped datasets/ and tools/ wherever the package was installed, with no
// SHAKEARRAY_DATA_DIR. SHAKEARRAY_PACKAGE_DATA_DIR is set by ShakeArrayConfig.cmake from
// where it found itself.
#include "shakearray/core/resources.hpp"

namespace {
const bool shakearray_package_data_root_registered =
    (shakearray::add_resource_root(SHAKEARRAY_PACKAGE_DATA_DIR), true);
}  // namespace
