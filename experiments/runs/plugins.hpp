#pragma once
// Loading compensator plugins (compensators/framework/plugin.hpp) into the process's
// registry (config_run.hpp: registry()), from the files the user names: `--plugin FILE`,
// [plugins] load = [...] (each relative to the configuration file that names it) and
// SHAKEARRAY_PLUGIN_PATH (files or folders, ':'-separated; a folder gives its *.so files in
// name order; an empty entry is skipped, never taken as the current folder). Nothing is
// loaded from anywhere else.
//
// A plugin is refused, in one line naming its file, when it cannot be loaded (not a shared
// library, a missing file, an unresolved symbol), has no entry point (not a ShakeArray
// plugin), was built for another plugin interface, ShakeArray version or ABI (the line
// names both), registers a name already taken, or throws while it registers. A refused
// plugin registers nothing. The same file loaded twice (by its canonical path) is loaded
// once. Each loaded plugin is recorded with its path, version and SHA-256, which
// config.json lists (resolved_config_json), so that a result says what code made it.
//
// Plugins stay loaded until the process ends (their code backs the registry's entries).

#include <filesystem>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"

namespace shakearray {

struct PluginRecord {
  std::filesystem::path path;  // canonical
  std::string shakearray_version;
  std::string sha256;          // of the file, hex
  std::vector<std::string> compensators;  // the names it registered
};

/// Loads one plugin; returns its record (the earlier one if it was loaded before). Throws
/// std::invalid_argument naming the file and what is wrong.
const PluginRecord& load_plugin(const std::filesystem::path& file);
/// Every [plugins] load file of `config`.
void load_configured_plugins(const Config& config);
/// Every plugin SHAKEARRAY_PLUGIN_PATH names (none if it is unset or empty).
void load_environment_plugins();
/// The plugins loaded so far, in load order.
[[nodiscard]] std::vector<PluginRecord> loaded_plugins();
/// The SHA-256 of a file, hex (OpenSSL). Throws std::invalid_argument if it cannot be read.
[[nodiscard]] std::string file_sha256(const std::filesystem::path& file);

}  // namespace shakearray
