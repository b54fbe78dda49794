// A test plugin that throws while it registers (tests/test_plugins.cpp).
#include <stdexcept>

#include "shakearray/compensators/framework/plugin.hpp"

SHAKEARRAY_PLUGIN_COMPENSATORS(registry) {
  (void)registry;
  throw std::runtime_error("the lab's licence file is missing");
}
