#include "shakearray/core/resources.hpp"

#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace shakearray {

namespace fs = std::filesystem;

namespace {
std::mutex roots_mutex;
std::vector<fs::path>& added_roots() {
  static std::vector<fs::path> roots;
  return roots;
}

std::vector<fs::path> candidates() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("SHAKEARRAY_DATA_DIR"); env && *env) out.emplace_back(env);
  {
    const std::lock_guard<std::mutex> lock(roots_mutex);
    out.insert(out.end(), added_roots().begin(), added_roots().end());
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back(exe.parent_path().parent_path() / "share" / "shakearray");
  out.emplace_back(SHAKEARRAY_INSTALL_DATA_DIR);
  return out;
}
}  // namespace

fs::path resource_dir(const std::string& sub) {
  std::error_code ec;
  for (const fs::path& c : candidates())
    if (fs::is_directory(c / sub, ec)) return c / sub;
  throw std::runtime_error("cannot find ShakeArray's " + sub + "/ folder (looked in " + resource_search_path() +
                           "; set SHAKEARRAY_DATA_DIR to the folder that holds it)");
}

fs::path data_path(const fs::path& given) {
  std::error_code ec;
  if (given.is_relative() && !fs::exists(given, ec)) {
    try {
      const fs::path shipped = resource_dir("datasets") / given;
      if (fs::exists(shipped, ec)) return shipped;
    } catch (const std::runtime_error&) {
      // no datasets/ folder found: the path as given, which its reader names
    }
  }
  return given;
}

std::string data_search_text(const fs::path& given) {
  if (!given.is_relative()) return "";
  std::string s = " (looked in the current folder";
  for (const fs::path& c : candidates()) s += ", " + (c / "datasets").string();
  return s + "; set SHAKEARRAY_DATA_DIR to the folder that holds datasets/)";
}

void add_resource_root(const fs::path& root) {
  const std::lock_guard<std::mutex> lock(roots_mutex);
  added_roots().push_back(root);
}

std::string resource_search_path() {
  std::string s;
  for (const fs::path& c : candidates()) s += (s.empty() ? "" : ", ") + c.string();
  return s;
}

}  // namespace shakearray
