#include "shakearray/core/parameters.hpp"

namespace shakearray {

std::string ParamSpec::limits_text() const {
  if (!choices.empty()) {
    std::string s;
    for (const auto& c : choices) s += (s.empty() ? "" : " | ") + c;
    return s;
  }
  const std::string t = range.text();
  return t.rfind("must be ", 0) == 0 ? t.substr(8) : t;
}

namespace detail {

void unknown_parameter(const std::string& owner, const std::string& name, const std::vector<std::string>& known) {
  std::string list;
  for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
  throw std::invalid_argument(owner + " has no parameter '" + name +
                              "' (its parameters: " + (list.empty() ? "none" : list) + ")");
}

void wrong_type(const std::string& where, const std::string& name, const ParamValue& given, const ParamValue& wanted) {
  throw std::invalid_argument(check::qualified(where, name) + " = " + to_string(given) + " must be " +
                              (std::holds_alternative<double>(wanted) ? "a number"
                               : std::holds_alternative<bool>(wanted) ? "true or false"
                                                                      : "a string"));
}

void check_number(const std::string& where, const std::string& name, double v, const Range& r) {
  check::finite(where, name, v);
  if (!r.contains(v)) check::fail(where, name, v, r.text());
}

void check_choice(const std::string& where, const std::string& name, const std::string& v,
                  const std::vector<std::string>& choices) {
  if (choices.empty()) return;
  for (const auto& c : choices)
    if (c == v) return;
  std::string list;
  for (std::size_t i = 0; i < choices.size(); ++i)
    list += (i == 0 ? "" : (i + 1 == choices.size() ? " or " : ", ")) + ("\"" + choices[i] + "\"");
  throw std::invalid_argument(check::qualified(where, name) + " = \"" + v + "\" must be " + list);
}

}  // namespace detail
}  // namespace shakearray
