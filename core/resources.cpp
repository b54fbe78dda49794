#include "shakearray/core/resources.hpp"

#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace shakearray {

namespace fs = std::filesystem;

namespace {
std::vector<fs::path> candidates() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("SHAKEARRAY_DATA_DIR"); env && *env) out.emplace_back(env);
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

std::string resource_search_path() {
  std::string s;
  for (const fs::path& c : candidates()) s += (s.empty() ? "" : ", ") + c.string();
  return s;
}

}  // namespace shakearray
