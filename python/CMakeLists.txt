# The Python module: `import shakearray` (a package, python/shakearray/, around the pybind11
# extension shakearray._core), built against the same libraries as the CLI.
#
# Build tree: <build>/python holds the package (PYTHONPATH=<build>/python). Install:
# <prefix>/${SHAKEARRAY_PYTHON_INSTALL_DIR}/shakearray; for the default prefix /usr/local that is
# /usr/local/lib/python3.X/dist-packages, which Debian's python3 searches.
set(pkg "${PROJECT_BINARY_DIR}/python/shakearray")
file(MAKE_DIRECTORY "${pkg}")
foreach(f __init__.py __main__.py)
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/shakearray/${f}" "${pkg}/${f}" SYMBOLIC)
endforeach()

# NO_EXTRAS: no link-time optimization (GCC 12 then reports a false overflow in std::string).
pybind11_add_module(shakearray_python MODULE NO_EXTRAS module.cpp python_compensator.cpp)
set_target_properties(shakearray_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY "${pkg}")
target_link_libraries(shakearray_python PRIVATE shakearray_experiments shakearray_warnings)
# pybind11's own headers are not ours to warn about.
target_compile_options(shakearray_python PRIVATE -Wno-shadow -Wno-conversion)

set(SHAKEARRAY_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python package, relative to the prefix")
install(TARGETS shakearray_python LIBRARY DESTINATION "${SHAKEARRAY_PYTHON_INSTALL_DIR}/shakearray")
install(FILES shakearray/__init__.py shakearray/__main__.py DESTINATION "${SHAKEARRAY_PYTHON_INSTALL_DIR}/shakearray")
