#pragma once
// A user's own identification kind (static_gain_kind.cpp), for test_identify_kind.cpp.
#include "shakearray/identify/kinds.hpp"

namespace shakearray {
void register_static_gain_kind(identify::KindRegistry& registry);
}
