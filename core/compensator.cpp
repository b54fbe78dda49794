#include "shakearray/core/compensator.hpp"

#include <charconv>

namespace shakearray {

TableSignal split_table_signal(const std::string& name) {
  const auto dot = name.find('.');
  int t = 0;
  if (name.rfind("table", 0) == 0 && dot != std::string::npos) {
    const auto [p, ec] = std::from_chars(name.data() + 5, name.data() + dot, t);
    if (ec == std::errc() && p == name.data() + dot && t >= 1) return {t - 1, name.substr(dot + 1)};
  }
  throw std::invalid_argument("compensator signal '" + name + "' is not of the form table<N>.<signal>");
}

}  // namespace shakearray
