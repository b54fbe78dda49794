#include "shakearray/tune/options.hpp"

#include "shakearray/core/suggest.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray::tune {

const std::vector<std::string>& objective_names() {
  static const std::vector<std::string> n{"flat", "interaction", "tracking", "match"};
  return n;
}

const ParamTable<TuneOptions>& TuneOptions::table() {
  using O = TuneOptions;
  const Range any = Range::any();
  static const ParamTable<O> t{
      words("parameters", &O::parameters, "what is tuned: tvc.*, tvc_design.*, compensator.NAME"),
      numbers("lower", &O::lower, "", any, "lower bounds, one per parameter"),
      numbers("upper", &O::upper, "", any, "upper bounds, one per parameter"),
      numbers("initial", &O::initial, "", any, "[] = the configuration's values; else one per parameter"),
      words("objectives", &O::objectives, "flat, interaction, tracking, match"),
      numbers("weights", &O::weights, "1", Range::at_least(0.0), "one per objective"),
      band("band_hz", &O::band_lo_hz, &O::band_hi_hz, "the frequency objectives' band"),
      integer("band_points", &O::band_points, 2, 100000, "log-spaced frequencies of the band"),
      numbers("tracking_weights", &O::tracking_weights, "", Range::at_least(0.0), "J1 [ms], J2 [%], J3 [%]"),
      words("records", &O::records, "the tracking objective's training records, as assignment lists"),
      words("validation_records", &O::validation_records, "records the tuned result is checked on"),
      words("validation_specimens", &O::validation_specimens, "specimens the tuned result is checked on"),
      words("match_features", &O::match_features, "the match objective's features"),
      numbers("match_targets", &O::match_targets, "dB", any, "one per feature"),
      number("match_frequency_hz", &O::match_frequency_hz, "Hz", Range::at_least(0.0),
             "f_p of the features (0: the lumped specimen's)"),
      number("min_damping_ratio", &O::min_damping_ratio, "1", Range{-1e300, 1.0, true, false},
             "of the least damped closed-loop pole (0: off)"),
      number("min_gain_margin_db", &O::min_gain_margin_db, "dB", any, "at each valve input (0: off)"),
      number("min_phase_margin_deg", &O::min_phase_margin_deg, "deg", Range{-1e300, 180.0, true, false},
             "at each valve input (0: off)"),
      number("max_peak_drive", &O::max_peak_drive, "1", any, "peak |valve drive| on the training records (0: off)"),
      number("max_stroke_fraction", &O::max_stroke_fraction, "1", any,
             "peak |displacement| / table.stroke_m on the training records (0: off)"),
      number("max_bare_deviation_db", &O::max_bare_deviation_db, "dB", any,
             "bare tables' worst |20 log10 |H_ii|| in band_hz (0: off)"),
      text("algorithm", &O::algorithm, "NLopt's name of the algorithm"),
      text("local_algorithm", &O::local_algorithm, "AUGLAG's subproblems"),
      integer("max_evaluations", &O::max_evaluations, 1, 10000000, "the budget (zero tunes nothing)"),
      number("max_time_s", &O::max_time_s, "s", Range::at_least(0.0), "0 = no time budget"),
      number("rel_tol", &O::rel_tol, "1", Range{0.0, 1.0, false, false}, "on the variables and the objective"),
      flag("random_start", &O::random_start, "a seeded random start in the bounds instead of `initial`"),
      rng_seed("seed", &O::seed, "the random start's generator"),
      number("penalty_weight", &O::penalty_weight, "1", Range::at_least(0.0),
             "constraints of algorithms without them, as a penalty"),
  };
  return t;
}

namespace {
void same_size(const char* key, std::size_t size, const std::string& other, std::size_t n, bool may_be_empty) {
  if (size != n && !(may_be_empty && size == 0))
    throw std::invalid_argument(std::string(key) + " has " + std::to_string(size) + " entries but " + other +
                                " has " + std::to_string(n) + (may_be_empty ? " (or give none)" : ""));
}
}  // namespace

void TuneOptions::validate() const {
  const std::size_t n = parameters.size();
  if (n == 0) throw std::invalid_argument("tune.parameters is empty: name at least one parameter to tune");
  same_size("tune.lower", lower.size(), "tune.parameters", n, false);
  same_size("tune.upper", upper.size(), "tune.parameters", n, false);
  same_size("tune.initial", initial.size(), "tune.parameters", n, true);
  for (std::size_t i = 0; i < n; ++i)
    if (!(lower[i] < upper[i]))
      throw std::invalid_argument("tune bounds of " + parameters[i] + ": lower = " + check::format_value(lower[i]) +
                                  " must be < upper = " + check::format_value(upper[i]));
  if (objectives.empty())
    throw std::invalid_argument("tune.objectives is empty: give flat, interaction, tracking or match");
  same_size("tune.weights", weights.size(), "tune.objectives", objectives.size(), false);
  for (const std::string& o : objectives)
    if (std::find(objective_names().begin(), objective_names().end(), o) == objective_names().end())
      throw std::invalid_argument("tune.objectives: unknown objective '" + o + "'" + did_you_mean(o, objective_names()) +
                                  " (known: flat, interaction, tracking, match)");
  if (tracking_weights.size() != 3)
    throw std::invalid_argument("tune.tracking_weights has " + std::to_string(tracking_weights.size()) +
                                " entries: give three weights >= 0 (J1 in ms, J2 in %, J3 in %)");
  same_size("tune.match_targets", match_targets.size(), "tune.match_features", match_features.size(), false);
}

TuneOptions read_tune_options(const Config& config) { return read_section<TuneOptions>(config, "tune"); }

}  // namespace shakearray::tune
