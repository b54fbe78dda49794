// A test plugin whose compensator takes a built-in's name (tests/test_plugins.cpp).
#include "shakearray/compensators/framework/plugin.hpp"

namespace {
struct NoParams {
  static const shakearray::ParamTable<NoParams>& table() {
    static const shakearray::ParamTable<NoParams> t{};
    return t;
  }
};
}  // namespace

SHAKEARRAY_PLUGIN_COMPENSATORS(registry) {
  registry.add(shakearray::compensator_entry<NoParams>(
      "ffc", "a second ffc", NoParams::table(),
      [](const NoParams&, const shakearray::CompensatorContext&) -> std::unique_ptr<shakearray::Compensator> {
        return nullptr;
      }));
}
