#pragma once
// Compensators built by name. The built-ins are registered by an explicit call
// (register_builtin_compensators), not by static initializers, which a static library
// would drop. Adding a compensator: one file, one `registry.add(compensator_entry<P>(...))`,
// one config line (`[compensator] name = "..."`).
//
// A compensator's parameters are described once, by the ParamTable of its parameter
// struct P (core/param_table.hpp); compensator_entry<P> makes from it everything else:
// reading the [compensator] keys into P, checking their types and limits (and P's own
// validate(sample_rate_hz) for limits the table cannot say, if P has one), the complete
// values for config.json, and the listing of `shakearray compensators`.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/model.hpp"
#include "shakearray/core/param_table.hpp"

namespace shakearray {

/// What a factory may use: the model (nominal parameters), the controller rate, the
/// signals the loop measures.
/// A compensator's string parameter named `model` is a model file (fit.toml) that
/// make_compensator (experiments/runs/config_run.hpp) overlays on the configuration to give `model`.
struct CompensatorContext {
  const ModelParams* model = nullptr;
  double sample_rate_hz = 4096.0;
  std::vector<std::string> measured{"displacement", "velocity", "acceleration", "delta_p"};
  int delay_samples = 0;  // the loop's computational delay (simulate.delay_samples)
};

struct CompensatorEntry {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> params;
  /// The given parameters completed by the defaults, checked (std::invalid_argument).
  std::function<ParamMap(const ParamMap& given, double sample_rate_hz)> resolve;
  /// Builds the compensator from the given parameters (checked as by resolve).
  std::function<std::unique_ptr<Compensator>(const ParamMap& given, const CompensatorContext&)> make;
  /// The model knowledge it uses: empty for none (it runs on any plant, a black-box table
  /// model of core/lti_table.hpp too); else why it needs the hydraulic table model, and
  /// create() refuses it on a black-box table saying so.
  std::string needs_hydraulic_model;
  /// It steps a Python object (python/): it takes the interpreter's lock every tick, so
  /// runs of it in parallel threads only contend for that lock. A suite runs them one at a
  /// time, beside its other runs.
  bool needs_interpreter = false;
};

/// `entry` marked as needing the hydraulic table model, `why` in the refusal.
[[nodiscard]] inline CompensatorEntry needs_hydraulic_model(std::string why, CompensatorEntry entry) {
  entry.needs_hydraulic_model = std::move(why);
  return entry;
}

/// The entry of a compensator whose parameters are the struct P described by `table`;
/// `factory(const P&, const CompensatorContext&)` returns std::unique_ptr<Compensator>.
template <class P, class Factory>
[[nodiscard]] CompensatorEntry compensator_entry(std::string name, std::string summary, const ParamTable<P>& table,
                                                 Factory factory) {
  auto parse = [table, name](const ParamMap& given, double fs) {
    const P p = read_params(table, given, "compensator '" + name + "'", "compensator");
    if constexpr (requires(const P& q) { q.validate(fs); })
      p.validate(fs);  // the table's limits and P's own
    else
      check_params(table, p, "compensator");
    return p;
  };
  CompensatorEntry e;
  e.name = std::move(name);
  e.summary = std::move(summary);
  e.params = param_specs(table);
  e.resolve = [parse, table](const ParamMap& given, double fs) { return param_values(table, parse(given, fs)); };
  e.make = [parse, factory](const ParamMap& given, const CompensatorContext& ctx) -> std::unique_ptr<Compensator> {
    return factory(parse(given, ctx.sample_rate_hz), ctx);
  };
  return e;
}

class CompensatorRegistry {
 public:
  /// Throws std::invalid_argument on a duplicate name.
  void add(CompensatorEntry entry);
  /// Builds `name` with `params`. Throws std::invalid_argument for an unknown name (listing
  /// the known ones), an unknown parameter (listing the compensator's), a parameter of the
  /// wrong type or out of range, or a signal the loop does not measure.
  [[nodiscard]] std::unique_ptr<Compensator> create(const std::string& name, const ParamMap& params,
                                                    const CompensatorContext& context) const;
  /// The entry of `name`; throws std::invalid_argument as create() does for an unknown name.
  [[nodiscard]] const CompensatorEntry& entry(const std::string& name) const;
  [[nodiscard]] const std::vector<CompensatorEntry>& entries() const noexcept { return entries_; }
  [[nodiscard]] std::string known_names() const;

 private:
  std::vector<CompensatorEntry> entries_;
};

/// Throws std::invalid_argument, as create() does, if `c` needs a measured signal the
/// context's loop does not measure (for a compensator built outside the registry).
void require_measured(const Compensator& c, const std::string& name, const CompensatorContext& context);

/// Every built-in: ffc, notch, dob, rfc, ffc_adaptive, rfc_adaptive, aic (builtin.cpp).
void register_builtin_compensators(CompensatorRegistry& registry);

/// A registry holding the built-ins.
[[nodiscard]] CompensatorRegistry builtin_registry();

}  // namespace shakearray
