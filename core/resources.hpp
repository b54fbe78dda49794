#pragma once
// Where ShakeArray finds what it ships beside the code: the ground-motion records
// (datasets/) and the figure scripts (tools/). No build path is compiled in; the folder
// holding datasets/ and tools/ is, in this order:
//   1. $SHAKEARRAY_DATA_DIR, if set; then any root a program added (add_resource_root:
//      the Python module adds the build tree's, found beside itself);
//   2. <folder of the running program>/../share/shakearray: the installed layout
//      (bin/shakearray, share/shakearray/), and the build tree, where CMake makes
//      <build>/share/shakearray link to the source tree's datasets/ and tools/;
//   3. the installed location of this library's package, <prefix>/share/shakearray
//      (CMAKE_INSTALL_PREFIX at configure time). A program of a user's own, linked against
//      the installed package, has the package's actual share/shakearray added as a root
//      (1.) by cmake/package_data_root.cpp, which find_package(ShakeArray) compiles in, so
//      that it finds the data wherever `cmake --install --prefix` put it.
// The first that holds the wanted subfolder wins.

#include <filesystem>
#include <string>

namespace shakearray {

/// The folder `sub` ("datasets" or "tools") by the search above. Throws
/// std::runtime_error listing where it looked if none holds it.
[[nodiscard]] std::filesystem::path resource_dir(const std::string& sub);

/// A data file's path: as given if it exists or is absolute, else inside the shipped
/// datasets/ folder if it is there; otherwise as given, so that reading it names it.
[[nodiscard]] std::filesystem::path data_path(const std::filesystem::path& given);

/// For a message about a data file that was not found: "" for an absolute path, else
/// " (looked in the current folder, DIR/datasets, ...)" with every place data_path() tried.
[[nodiscard]] std::string data_search_text(const std::filesystem::path& given);

/// Adds a folder to search after $SHAKEARRAY_DATA_DIR (thread-safe; for a program that is
/// not in <prefix>/bin, such as the Python interpreter that loads the module).
void add_resource_root(const std::filesystem::path& root);

/// Every place resource_dir() looks, in order (for messages and `--help`).
[[nodiscard]] std::string resource_search_path();

}  // namespace shakearray
