// A test plugin built, so it says, against another ShakeArray (tests/test_plugins.cpp): its
// own entry point in place of the package's.
#include "shakearray/compensators/framework/plugin.hpp"

namespace {
void register_nothing(shakearray::CompensatorRegistry&) {}
}  // namespace

extern "C" __attribute__((visibility("default"))) const shakearray::PluginInfo* shakearray_plugin_info() {
  static const shakearray::PluginInfo info{shakearray::kPluginInterface, "0.0.1", SHAKEARRAY_ABI_TAG, &register_nothing};
  return &info;
}
