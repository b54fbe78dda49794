#pragma once
// Identification kinds built by name, as compensators are (compensators/framework/registry.hpp).
// A kind is an entry: its name, a summary, its own options, fit() and what it writes into
// fit.toml. The built-ins (hydraulic, specimen_modal, transfer; identify.hpp) are
// registered by an explicit call, not by static initializers, which a static library
// would drop.
//
// Adding a kind: one file that defines its fit and its fit.toml fragment, and one
// registration before anything runs:
//
//   identify::IdentifyKind k;
//   k.name = "static_gain";
//   k.summary = "the least-squares gain from the input to each output";
//   k.options = param_specs(MyOptions::table());  // its [identify.static_gain] keys
//   k.fit = [](const identify::LabRecord& r, const identify::FitContext& ctx) { ... };
//   k.model_fragment = [](const identify::FitResult& f) { return std::string("[table]\n..."); };
//   identify::kinds().add(std::move(k));
//
// then `identify.kind = "static_gain"` in a configuration.
//
// What the built-ins write into fit.toml (a fragment every subcommand takes with --config):
//   hydraulic       [table], [valve] and [sensor] keys of the fitted parameters (every table
//                   of the array takes them); beta = (beta/V) V with the configured V; a
//                   parameter the data could not pin down is written as a comment, with why.
//   specimen_modal  [specimen] model = "modal" with every identifiable mode: frequencies,
//                   damping ratios, residues at the measured points, and effective masses as
//                   fractions of the configured specimen's mass (exact when the points carry
//                   the whole mass in equal parts; the file says so).
//   transfer        [table] model = "transfer" with the fitted gain, poles and delay, when the
//                   input and output are the same quantity (displacement or acceleration)
//                   and there are at least two poles; else comments that say why (and a
//                   warning).
//   A kind's own options are the
// sub-table [identify.KIND], handed to fit() as ctx.own (read them with read_params and the
// kind's table); the built-ins' options are flat keys of [identify] (options.hpp).

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "shakearray/core/model.hpp"
#include "shakearray/core/param_table.hpp"
#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/options.hpp"

namespace shakearray::identify {

/// What a kind's fit() may use besides the record.
struct FitContext {
  const IdentifyOptions* options = nullptr;  // the whole [identify] section
  FitCommon common;                          // input, outputs, domain, hold, band, segment, solver
  const ModelParams* model = nullptr;        // the configured plant (starting values)
  ParamMap own;                              // the keys of [identify.KIND]
};

struct IdentifyKind {
  std::string name;
  std::string summary;
  std::vector<ParamSpec> options;  // the keys of [identify.KIND] (listing; fit() reads ctx.own)
  /// The fit; throws LabDataError or std::invalid_argument naming what is wrong.
  std::function<FitResult(const LabRecord&, const FitContext&)> fit;
  /// The body of fit.toml (a configuration fragment: [table], [valve], [sensor] or
  /// [specimen] keys, or comments only when no key holds what the kind fits).
  std::function<std::string(const FitResult&)> model_fragment;
};

class KindRegistry {
 public:
  /// Throws std::invalid_argument on an empty or duplicate name, or a missing fit().
  void add(IdentifyKind kind);
  /// Throws std::invalid_argument listing the known kinds (with a did-you-mean).
  [[nodiscard]] const IdentifyKind& at(const std::string& name) const;
  [[nodiscard]] std::vector<std::string> names() const;

 private:
  mutable std::mutex mutex_;
  std::vector<IdentifyKind> kinds_;
};

/// hydraulic, specimen_modal, transfer.
void register_builtin_kinds(KindRegistry& registry);

/// The registry every identification uses: the built-ins, and whatever a program of a
/// user's own adds before it runs anything.
[[nodiscard]] KindRegistry& kinds();

/// A TOML number that reads back the same double (10 significant digits, always a point).
[[nodiscard]] std::string toml_number(double v);

}  // namespace shakearray::identify
