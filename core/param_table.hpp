#pragma once
// One description per parameter. A parameter's name (with its unit suffix), the struct
// member it lives in, its unit, its limits and its help text are written once, in a
// ParamTable, and that table drives everything else:
//   read_params()      a ParamMap (from TOML or --set) into the struct, defaults kept,
//                      unknown names and wrong types refused;
//   check_params()     the limits, with a sentence naming the field, the value and the limit;
//   param_values()     the struct back into a ParamMap (config.json);
//   param_specs()      the type-erased description (`shakearray compensators`).
//
// Example (a compensator's parameters):
//
//   struct MyParams {
//     double gain_s2_per_m = 0.001;
//     std::string mode = "fast";
//     static const ParamTable<MyParams>& table() {
//       static const ParamTable<MyParams> t{
//           number("gain_s2_per_m", &MyParams::gain_s2_per_m, "s^2/m", Range::at_least(0.0), "drive per m/s^2"),
//           choice("mode", &MyParams::mode, {"fast", "slow"}, "which variant"),
//       };
//       return t;
//     }
//   };

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "shakearray/core/validate.hpp"

namespace shakearray {

/// A parameter's value as given in a config or --set: a number (integers too), a word, a
/// flag, a list of numbers or a list of words. An empty TOML list `[]` arrives as an empty
/// list of words and is taken as an empty list of either kind.
using ParamValue = std::variant<double, std::string, bool, std::vector<double>, std::vector<std::string>>;
using ParamMap = std::map<std::string, ParamValue>;

/// "12.5", "delta_p", "true", "[1, 2]", "[\"a\", \"b\"]".
[[nodiscard]] inline std::string to_string(const ParamValue& v) {
  if (const auto* d = std::get_if<double>(&v)) return check::format_value(*d);
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  if (const auto* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  std::string out = "[";
  if (const auto* n = std::get_if<std::vector<double>>(&v))
    for (std::size_t i = 0; i < n->size(); ++i) out += (i ? ", " : "") + check::format_value((*n)[i]);
  if (const auto* w = std::get_if<std::vector<std::string>>(&v))
    for (std::size_t i = 0; i < w->size(); ++i) out += (i ? ", \"" : "\"") + (*w)[i] + "\"";
  return out + "]";
}

/// Limits of a number: lo <= v (or lo < v) and v < hi (or v <= hi); infinite ends are open.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_inclusive = false, hi_inclusive = false;
  /// hi is a plausibility bound, far beyond any shaking table but inside what the loop's
  /// arithmetic can hold: a value above it is refused saying so.
  bool plausibility = false;

  [[nodiscard]] static Range any() { return {}; }
  [[nodiscard]] static Range above(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
  [[nodiscard]] static Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
  /// lo <= v < hi
  [[nodiscard]] static Range half_open(double lo, double hi) { return {lo, hi, true, false}; }
  /// lo <= v <= hi
  [[nodiscard]] static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  /// lo < v <= hi (or lo <= v <= hi), hi a plausibility bound.
  [[nodiscard]] static Range plausible(double lo, double hi, bool lo_inclusive = false) {
    return {lo, hi, lo_inclusive, true, true};
  }

  [[nodiscard]] bool contains(double v) const noexcept {
    if (!std::isfinite(v)) return false;
    const bool lo_ok = lo_inclusive ? v >= lo : v > lo;
    const bool hi_ok = hi_inclusive ? v <= hi : v < hi;
    return lo_ok && hi_ok;
  }
  /// "must be > 0", "must be >= 0", "must be in [-0.99, 0.99)", "" for any finite number.
  [[nodiscard]] std::string text() const {
    const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
    if (has_lo && has_hi)
      return "must be in " + std::string(lo_inclusive ? "[" : "(") + check::format_value(lo) + ", " +
             check::format_value(hi) + (hi_inclusive ? "]" : ")");
    if (has_lo) return std::string("must be ") + (lo_inclusive ? ">= " : "> ") + check::format_value(lo);
    if (has_hi) return std::string("must be ") + (hi_inclusive ? "<= " : "< ") + check::format_value(hi);
    return "";
  }
};

/// The type-erased description of one parameter.
struct ParamSpec {
  std::string name;  // with its unit suffix, e.g. "cutoff_hz"
  std::string unit;  // "Hz", "1", ... ("" for words and flags)
  std::string help;
  ParamValue default_value;
  Range range;                       // numbers
  std::vector<std::string> choices;  // words; empty = any
  /// "in [-0.99, 0.99)", "> 0", "given_motion | free_table", "" (no limit).
  [[nodiscard]] std::string limits_text() const;
};

/// One parameter of the struct P: its description, and typed access to its member.
template <class P>
struct ParamField {
  std::string name;
  std::string unit;
  std::string help;
  Range range;
  std::vector<std::string> choices;
  std::function<ParamValue(const P&)> get;
  /// Stores a value; throws std::invalid_argument naming `where`.name for a value of the
  /// wrong type (or, for integers, lists and bands, of the wrong shape).
  std::function<void(P&, const ParamValue&, const std::string& where)> set;
};

template <class P>
using ParamTable = std::vector<ParamField<P>>;

namespace detail {
[[noreturn]] void wrong_type(const std::string& where, const std::string& name, const ParamValue& given,
                             const std::string& wanted);
/// v as an integer in [lo, hi]; throws naming where.name otherwise.
long long integral(const std::string& where, const std::string& name, const ParamValue& v, long long lo, long long hi);
/// v as a list of finite numbers (an empty list of words is an empty list).
std::vector<double> number_list(const std::string& where, const std::string& name, const ParamValue& v);

template <class T>
const char* type_words() {
  if constexpr (std::is_same_v<T, double>) return "a number";
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  return "a list of strings";
}

template <class P, class T>
ParamField<P> field(std::string name, T P::*member, std::string unit, Range range, std::vector<std::string> choices,
                    std::string help) {
  return {std::move(name),
          std::move(unit),
          std::move(help),
          range,
          std::move(choices),
          [member](const P& p) { return ParamValue(p.*member); },
          [member, n = name](P& p, const ParamValue& v, const std::string& where) {
            const T* x = std::get_if<T>(&v);
            if (!x) wrong_type(where, n, v, type_words<T>());
            p.*member = *x;
          }};
}
}  // namespace detail

template <class P>
[[nodiscard]] ParamField<P> number(std::string name, double P::*member, std::string unit, Range range,
                                   std::string help) {
  return detail::field(std::move(name), member, std::move(unit), range, {}, std::move(help));
}
template <class P>
[[nodiscard]] ParamField<P> choice(std::string name, std::string P::*member, std::vector<std::string> choices,
                                   std::string help) {
  return detail::field(std::move(name), member, "", Range{}, std::move(choices), std::move(help));
}
/// A free text, such as a file name.
template <class P>
[[nodiscard]] ParamField<P> text(std::string name, std::string P::*member, std::string help) {
  return detail::field(std::move(name), member, "", Range{}, {}, std::move(help));
}
template <class P>
[[nodiscard]] ParamField<P> flag(std::string name, bool P::*member, std::string help) {
  return detail::field(std::move(name), member, "", Range{}, {}, std::move(help));
}
/// A whole number in [lo, hi] (the range is checked when it is read, as it is given).
template <class P>
[[nodiscard]] ParamField<P> integer(std::string name, int P::*member, int lo, int hi, std::string help) {
  const Range range = Range::closed(lo, hi);
  return {name, "1", std::move(help), range, {}, [member](const P& p) { return ParamValue(double(p.*member)); },
          [member, name, lo, hi](P& p, const ParamValue& v, const std::string& where) {
            p.*member = static_cast<int>(detail::integral(where, name, v, lo, hi));
          }};
}
/// A random generator's seed: a whole number >= 0.
template <class P>
[[nodiscard]] ParamField<P> rng_seed(std::string name, std::uint64_t P::*member, std::string help) {
  return {name, "1", std::move(help), Range::at_least(0.0), {},
          [member](const P& p) { return ParamValue(double(p.*member)); },
          [member, name](P& p, const ParamValue& v, const std::string& where) {
            p.*member = static_cast<std::uint64_t>(detail::integral(where, name, v, 0, (1LL << 53)));
          }};
}
/// A list of finite numbers (each in `range`, checked with the struct's limits).
template <class P>
[[nodiscard]] ParamField<P> numbers(std::string name, std::vector<double> P::*member, std::string unit, Range range,
                                    std::string help) {
  return {name, std::move(unit), std::move(help), range, {}, [member](const P& p) { return ParamValue(p.*member); },
          [member, name](P& p, const ParamValue& v, const std::string& where) {
            p.*member = detail::number_list(where, name, v);
          }};
}
/// A list of words.
template <class P>
[[nodiscard]] ParamField<P> words(std::string name, std::vector<std::string> P::*member, std::string help) {
  return detail::field(std::move(name), member, "", Range{}, {}, std::move(help));
}
/// A frequency band [lo, hi] held in two members, 0 < lo < hi < infinity.
template <class P>
[[nodiscard]] ParamField<P> band(std::string name, double P::*lo, double P::*hi, std::string help) {
  return {name, "Hz", std::move(help), Range{}, {},
          [lo, hi](const P& p) { return ParamValue(std::vector<double>{p.*lo, p.*hi}); },
          [lo, hi, name](P& p, const ParamValue& v, const std::string& where) {
            const std::vector<double> b = std::holds_alternative<std::vector<double>>(v)
                                              ? std::get<std::vector<double>>(v)
                                              : std::vector<double>{};
            if (b.size() != 2 || !(b[0] > 0.0) || !(b[1] > b[0]) || !std::isfinite(b[1]))
              throw std::invalid_argument(check::qualified(where, name) + " = " + to_string(v) +
                                          " must be [lo, hi] in Hz with 0 < lo < hi");
            p.*lo = b[0];
            p.*hi = b[1];
          }};
}

/// The fields of a base struct's table, as fields of a struct D derived from it (a
/// compensator whose parameters extend another's).
template <class D, class B>
[[nodiscard]] ParamTable<D> inherited(const ParamTable<B>& base) {
  ParamTable<D> out;
  for (const ParamField<B>& f : base)
    out.push_back({f.name, f.unit, f.help, f.range, f.choices, [g = f.get](const D& d) { return g(d); },
                   [st = f.set](D& d, const ParamValue& v, const std::string& where) { st(d, v, where); }});
  return out;
}

namespace detail {
[[noreturn]] void unknown_parameter(const std::string& owner, const std::string& name,
                                    const std::vector<std::string>& known);
void check_number(const std::string& where, const std::string& name, double v, const Range& r);
void check_choice(const std::string& where, const std::string& name, const std::string& v,
                  const std::vector<std::string>& choices);
}  // namespace detail

/// Throws std::invalid_argument naming the first field outside its limits,
/// e.g. "compensator.force_error = 1.5 must be in [-0.99, 0.99)".
template <class P>
void check_params(const ParamTable<P>& table, const P& p, const std::string& where) {
  for (const ParamField<P>& f : table) {
    const ParamValue v = f.get(p);
    if (const auto* d = std::get_if<double>(&v)) detail::check_number(where, f.name, *d, f.range);
    if (const auto* t = std::get_if<std::string>(&v)) detail::check_choice(where, f.name, *t, f.choices);
    if (const auto* l = std::get_if<std::vector<double>>(&v))
      for (double x : *l) detail::check_number(where, f.name, x, f.range);
    if (const auto* w = std::get_if<std::vector<std::string>>(&v))
      for (const std::string& x : *w) detail::check_choice(where, f.name, x, f.choices);
  }
}

/// The struct's values as a map, one entry per field.
template <class P>
[[nodiscard]] ParamMap param_values(const ParamTable<P>& table, const P& p) {
  ParamMap out;
  for (const ParamField<P>& f : table) out[f.name] = f.get(p);
  return out;
}

/// The description, with the defaults of P{}.
template <class P>
[[nodiscard]] std::vector<ParamSpec> param_specs(const ParamTable<P>& table) {
  const P d{};
  std::vector<ParamSpec> out;
  for (const ParamField<P>& f : table) {
    out.push_back(ParamSpec{f.name, f.unit, f.help, f.get(d), f.range, f.choices});
  }
  return out;
}

/// P{} overwritten by the given values. Throws std::invalid_argument for a name the table
/// does not have (listing those it has; `owner` names whose parameters they are) or a
/// value of the wrong type. Limits are not checked here (check_params).
template <class P>
void overlay_params(const ParamTable<P>& table, const ParamMap& given, P& p, const std::string& owner,
                    const std::string& where);
template <class P>
[[nodiscard]] P read_params(const ParamTable<P>& table, const ParamMap& given, const std::string& owner,
                            const std::string& where) {
  P p{};
  overlay_params(table, given, p, owner, where);
  return p;
}

/// `p` with the given values written over it (types checked as read_params checks them).
template <class P>
void overlay_params(const ParamTable<P>& table, const ParamMap& given, P& p, const std::string& owner,
                    const std::string& where) {
  for (const auto& [name, value] : given) {
    const ParamField<P>* field = nullptr;
    for (const ParamField<P>& f : table)
      if (f.name == name) field = &f;
    if (!field) {
      std::vector<std::string> known;
      for (const ParamField<P>& f : table) known.push_back(f.name);
      detail::unknown_parameter(owner, name, known);
    }
    field->set(p, value, where);
  }
}

}  // namespace shakearray
