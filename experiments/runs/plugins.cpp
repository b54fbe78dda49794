#include "shakearray/experiments/runs/plugins.hpp"

#include <dlfcn.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "shakearray/compensators/framework/plugin.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace fs = std::filesystem;

namespace shakearray {

namespace {

std::mutex& plugins_mutex() {
  static std::mutex m;
  return m;
}
std::vector<PluginRecord>& records() {
  static std::vector<PluginRecord> r;
  return r;
}

[[noreturn]] void refuse(const fs::path& file, const std::string& what) {
  throw std::invalid_argument("plugin '" + file.string() + "' " + what);
}

// dlerror()'s text on one line.
std::string one_line(const char* text) {
  std::string s = text ? text : "unknown error";
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

}  // namespace

std::string file_sha256(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot read '" + file.string() + "' to hash it");
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("OpenSSL could not start a SHA-256");
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    if (in.gcount() > 0) EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw std::invalid_argument("cannot read '" + file.string() + "' to hash it");
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(ctx.get(), md, &n);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

const PluginRecord& load_plugin(const fs::path& file) {
  const std::lock_guard<std::mutex> lock(plugins_mutex());
  std::error_code ec;
  if (file.extension() == ".py")
    refuse(file, "is a Python file: Python compensators load under the Python module's entry point, "
                 "`python3 -m shakearray SUBCOMMAND --plugin FILE.py ...` (docs/plugins.md)");
  const fs::file_status st = fs::status(file, ec);
  if (ec || !fs::exists(st)) refuse(file, "does not exist");
  if (!fs::is_regular_file(st)) refuse(file, "is not a regular file (a plugin is a shared library, NAME.so)");
  const fs::path canonical = fs::canonical(file, ec);
  if (ec) refuse(file, "cannot be resolved: " + ec.message());
  for (const PluginRecord& r : records())
    if (r.path == canonical) return r;
  const std::string sha = file_sha256(canonical);

  // RTLD_LOCAL: a plugin's symbols stay its own (two plugins may both hold a copy of the
  // package's static libraries); RTLD_NOW: an unresolved symbol refuses it here.
  void* handle = dlopen(canonical.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) refuse(file, "cannot be loaded as a shared library: " + one_line(dlerror()));
  // Unloaded again on refusal only: a registered entry's code lives in the library.
  struct Closer {
    void* h;
    bool keep = false;
    ~Closer() {
      if (!keep) dlclose(h);
    }
  } closer{handle};
  using Entry = const PluginInfo* (*)();
  auto* entry = reinterpret_cast<Entry>(dlsym(handle, kPluginEntryPoint));
  if (!entry)
    refuse(file, std::string("is not a ShakeArray plugin (it has no ") + kPluginEntryPoint +
                     "; build plugins with shakearray_add_compensator_plugin)");
  const PluginInfo* info = entry();
  if (!info) refuse(file, "returned no plugin information");
  if (info->interface_version != kPluginInterface)
    refuse(file, "has plugin interface " + std::to_string(info->interface_version) + ", but this ShakeArray has " +
                     std::to_string(kPluginInterface) + "; rebuild it against this ShakeArray");
  const std::string version = info->shakearray_version ? info->shakearray_version : "(none)";
  if (version != SHAKEARRAY_VERSION_STRING)
    refuse(file, "was built against ShakeArray " + version + ", but this is ShakeArray " + SHAKEARRAY_VERSION_STRING +
                     "; rebuild it against this version");
  const std::string abi = info->abi ? info->abi : "(none)";
  if (abi != SHAKEARRAY_ABI_TAG)
    refuse(file, "was built with the ABI \"" + abi + "\", but this ShakeArray has \"" + SHAKEARRAY_ABI_TAG +
                     "\"; rebuild it with the same compiler settings");
  if (!info->register_compensators) refuse(file, "has no registration function");

  // Its registrations into a registry of its own first: a throw or a clash registers nothing.
  CompensatorRegistry own;
  try {
    info->register_compensators(own);
  } catch (const std::exception& e) {
    refuse(file, "failed while registering its compensators: " + one_line(e.what()));
  } catch (...) {
    refuse(file, "failed while registering its compensators (an exception that is not a std::exception)");
  }
  if (own.entries().empty()) refuse(file, "registers no compensator");
  CompensatorRegistry& r = registry();
  for (const CompensatorEntry& e : own.entries()) {
    for (const CompensatorEntry& k : r.entries())
      if (k.name == e.name) {
        std::string from = "a built-in";
        for (const PluginRecord& p : records())
          if (std::find(p.compensators.begin(), p.compensators.end(), e.name) != p.compensators.end())
            from = "plugin '" + p.path.string() + "'";
        refuse(file, "registers compensator '" + e.name + "', a name " + from + " already has");
      }
  }
  PluginRecord rec;
  rec.path = canonical;
  rec.shakearray_version = version;
  rec.sha256 = sha;
  for (const CompensatorEntry& e : own.entries()) {
    rec.compensators.push_back(e.name);
    r.add(e);
  }
  closer.keep = true;
  records().push_back(std::move(rec));
  return records().back();
}

void load_configured_plugins(const Config& config) {
  for (const fs::path& p : config.paths("plugins.load")) (void)load_plugin(p);
}

void load_environment_plugins() {
  const char* env = std::getenv("SHAKEARRAY_PLUGIN_PATH");
  if (!env) return;
  const std::string all = env;
  std::size_t from = 0;
  while (from <= all.size()) {
    const std::size_t colon = std::min(all.find(':', from), all.size());
    const std::string entry = all.substr(from, colon - from);
    from = colon + 1;
    if (entry.empty()) continue;  // never the current folder
    std::error_code ec;
    if (fs::is_directory(entry, ec)) {
      std::vector<fs::path> files;
      for (const auto& d : fs::directory_iterator(entry, ec))
        if (d.path().extension() == ".so" && d.is_regular_file(ec)) files.push_back(d.path());
      if (ec)
        throw std::invalid_argument("SHAKEARRAY_PLUGIN_PATH: the folder '" + entry + "' cannot be read: " + ec.message());
      std::sort(files.begin(), files.end());
      for (const fs::path& f : files) (void)load_plugin(f);
    } else if (fs::exists(entry, ec)) {
      (void)load_plugin(entry);
    } else {
      throw std::invalid_argument("SHAKEARRAY_PLUGIN_PATH names '" + entry + "', which does not exist");
    }
  }
}

std::vector<PluginRecord> loaded_plugins() {
  const std::lock_guard<std::mutex> lock(plugins_mutex());
  return records();
}

}  // namespace shakearray
