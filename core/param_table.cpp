#include "shakearray/core/param_table.hpp"

#include <cmath>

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

void wrong_type(const std::string& where, const std::string& name, const ParamValue& given, const std::string& wanted) {
  throw std::invalid_argument(check::qualified(where, name) + " = " + to_string(given) + " must be " + wanted);
}

long long integral(const std::string& where, const std::string& name, const ParamValue& v, long long lo,
                   long long hi) {
  const auto* d = std::get_if<double>(&v);
  if (!d || !std::isfinite(*d) || *d != std::floor(*d) || std::abs(*d) > 9.0e15)
    wrong_type(where, name, v, "a whole number");
  if (*d < static_cast<double>(lo) || *d > static_cast<double>(hi))
    throw std::invalid_argument(check::qualified(where, name) + " = " + to_string(v) + " must be " +
                                (hi >= (1LL << 53) ? ">= " + std::to_string(lo)
                                                   : "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"));
  return static_cast<long long>(*d);
}

std::vector<double> number_list(const std::string& where, const std::string& name, const ParamValue& v) {
  if (const auto* w = std::get_if<std::vector<std::string>>(&v); w && w->empty()) return {};
  const auto* n = std::get_if<std::vector<double>>(&v);
  bool ok = n != nullptr;
  if (ok)
    for (double x : *n) ok = ok && std::isfinite(x);
  if (!ok) wrong_type(where, name, v, "a list of finite numbers");
  return *n;
}

void check_number(const std::string& where, const std::string& name, double v, const Range& r) {
  check::finite(where, name, v);
  if (r.plausibility) {
    if (r.lo_inclusive ? v < r.lo : !(v > r.lo))
      check::fail(where, name, v, std::string(r.lo_inclusive ? "must be >= " : "must be > ") + check::format_value(r.lo));
    if (v > r.hi)
      check::fail(where, name, v,
                  "must be <= " + check::format_value(r.hi) + " (a bound far beyond any shaking table)");
    return;
  }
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
