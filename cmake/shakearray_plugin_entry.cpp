// A compensator plugin's entry point, compiled into every plugin that
// shakearray_add_compensator_plugin() builds (compensators/framework/plugin.hpp). The
// plugin is built with hidden visibility: this function is its one exported symbol.
#include <cstddef>
#include <stdexcept>
#include <vector>

#include "shakearray/compensators/framework/plugin.hpp"

namespace shakearray::plugin_detail {
namespace {
std::vector<RegisterBlock>& blocks() {
  static std::vector<RegisterBlock> b;
  return b;
}
bool lost = false;  // a block that could not be recorded (out of memory at load time)
void register_all(CompensatorRegistry& registry) {
  if (lost) throw std::runtime_error("it could not record its registrations when it was loaded (out of memory)");
  for (RegisterBlock b : blocks()) b(registry);
}
}  // namespace

Recorder::Recorder(RegisterBlock block) noexcept {
  try {
    blocks().push_back(block);
  } catch (...) {
    lost = true;  // register_all refuses the plugin
  }
}
}  // namespace shakearray::plugin_detail

extern "C" __attribute__((visibility("default"))) const shakearray::PluginInfo* shakearray_plugin_info() {
  static const shakearray::PluginInfo info{shakearray::kPluginInterface, SHAKEARRAY_VERSION_STRING, SHAKEARRAY_ABI_TAG,
                                           &shakearray::plugin_detail::register_all};
  return &info;
}
