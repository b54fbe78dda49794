#pragma once
// Compensator plugins: a shared library, built out of the project against the installed
// package, whose compensators every subcommand then takes as built-ins (docs/plugins.md).
//
// A plugin's source registers its compensators in a block the macro below opens; a plugin
// may have any number of such blocks, one per file:
//
//   #include "shakearray/compensators/framework/plugin.hpp"
//   SHAKEARRAY_PLUGIN_COMPENSATORS(registry) {
//     registry.add(shakearray::compensator_entry<LeadParams>("lead", "a phase lead", LeadParams::table(),
//         [](const LeadParams& p, const shakearray::CompensatorContext& ctx) { ... }));
//   }
//
// and CMake builds it (find_package(ShakeArray), then):
//
//   shakearray_add_compensator_plugin(lead_plugin lead.cpp)
//
// which makes a MODULE library holding the sources and the package's entry point
// (plugin_entry.cpp): the one exported symbol, shakearray_plugin_info(), returns the
// PluginInfo below. The host (experiments/runs/plugins.hpp) compares its interface,
// ShakeArray version and ABI tag with its own, refusing a plugin that differs in any, and
// only then runs the blocks, into a registry of the plugin's own: a block that throws, or
// a name already registered, refuses the whole plugin and registers nothing of it.
//
// The blocks run when the host asks, not when the library is loaded: a static
// initializer only records each block (an exception there would end the process).

#include <Eigen/Core>
#include <vector>

#include "shakearray/compensators/framework/registry.hpp"
#include "shakearray/version.hpp"

namespace shakearray {

/// The plugin interface's version: PluginInfo's layout and meaning. Bumped when either
/// changes.
inline constexpr int kPluginInterface = 1;

/// What a plugin's entry point, extern "C" shakearray_plugin_info(), returns.
struct PluginInfo {
  int interface_version = 0;               // kPluginInterface of the plugin's build
  const char* shakearray_version = nullptr;  // SHAKEARRAY_VERSION_STRING of the plugin's build
  const char* abi = nullptr;               // SHAKEARRAY_ABI_TAG of the plugin's build
  /// Runs every SHAKEARRAY_PLUGIN_COMPENSATORS block of the plugin into `registry`.
  void (*register_compensators)(CompensatorRegistry& registry) = nullptr;
};

/// The entry point's name, for dlsym.
inline constexpr const char* kPluginEntryPoint = "shakearray_plugin_info";

}  // namespace shakearray

#define SHAKEARRAY_PLUGIN_STR_(x) #x
#define SHAKEARRAY_PLUGIN_STR(x) SHAKEARRAY_PLUGIN_STR_(x)
/// What must agree between the host and a plugin for the types they pass (std::string,
/// std::function, Eigen's matrices, ShakeArray's structs) to have one layout: the C++ ABI,
/// libstdc++'s string ABI, Eigen's version and its static alignment (which -march changes).
#define SHAKEARRAY_ABI_TAG                                                                   \
  "C++ ABI " SHAKEARRAY_PLUGIN_STR(__GXX_ABI_VERSION) ", libstdc++ cxx11 ABI " SHAKEARRAY_PLUGIN_STR( \
      _GLIBCXX_USE_CXX11_ABI) ", Eigen " SHAKEARRAY_PLUGIN_STR(EIGEN_WORLD_VERSION) "." SHAKEARRAY_PLUGIN_STR( \
      EIGEN_MAJOR_VERSION) "." SHAKEARRAY_PLUGIN_STR(EIGEN_MINOR_VERSION) " aligned " SHAKEARRAY_PLUGIN_STR(EIGEN_MAX_STATIC_ALIGN_BYTES)

namespace shakearray::plugin_detail {
using RegisterBlock = void (*)(CompensatorRegistry&);
/// Records one block (plugin_entry.cpp keeps the list).
struct Recorder {
  explicit Recorder(RegisterBlock block) noexcept;
};
}  // namespace shakearray::plugin_detail

#define SHAKEARRAY_PLUGIN_CAT_(a, b) a##b
#define SHAKEARRAY_PLUGIN_CAT(a, b) SHAKEARRAY_PLUGIN_CAT_(a, b)
/// Opens a block of registrations: SHAKEARRAY_PLUGIN_COMPENSATORS(r) { r.add(...); }
#define SHAKEARRAY_PLUGIN_COMPENSATORS(registry)                                                                \
  static void SHAKEARRAY_PLUGIN_CAT(shakearray_plugin_block_, __LINE__)(::shakearray::CompensatorRegistry&); \
  static const ::shakearray::plugin_detail::Recorder SHAKEARRAY_PLUGIN_CAT(shakearray_plugin_recorder_, __LINE__){ \
      &SHAKEARRAY_PLUGIN_CAT(shakearray_plugin_block_, __LINE__)};                                             \
  static void SHAKEARRAY_PLUGIN_CAT(shakearray_plugin_block_, __LINE__)(::shakearray::CompensatorRegistry & registry)
