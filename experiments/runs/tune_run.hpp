#pragma once
// `shakearray tune`: the [tune] section made into an NLopt problem (tune/optimizer.hpp) on
// the configured loop, solved, and checked on held-out cases.
//
// Parameters (tune.parameters, with tune.lower, tune.upper, tune.initial):
//   tvc.GAIN                 one of the six TVC gains, set directly;
//   tvc_design.TARGET        a target of design_tvc (core/tvc.hpp), which gives all six
//                            gains, designed on table 1; the targets not tuned stay at
//                            design_tvc's defaults. Gains and targets are not tuned together;
//   compensator.NAME         a number parameter of the configured compensator, read from its
//                            registry entry (its ParamTable): its bounds must lie within the
//                            parameter's own limits. An unknown name is refused with the
//                            closest known one.
// A variable whose bounds are both > 0, upper / lower >= 10, is searched on a log scale.
//
// Objectives, weighted (tune.objectives, tune.weights), each in the continuous frequency
// view of the loop with the configured compensator if it is LTI (loop_measures.hpp), or
// in the time view:
//   flat          (RMS + worst) / 2 of the bare tables' |H_ii| in dB against 0 dB
//   interaction   worst |H_ii| deviation from the bare table + the H12 peak [dB]
//   tracking      mean over the training records of the worst table's
//                 w1 J1 [ms] + w2 J2 [%] + w3 J3 [%] (run_simulation, no log kept)
//   match         the RMS over tune.match_features of (feature - tune.match_targets) [dB], the
//                 features of the loop with the specimen (tune::specimen_features) at f_p =
//                 tune.match_frequency_hz, or the lumped specimen's natural frequency if 0:
//                 h12_peak_db, h12_at_fp_db, h11_at_fp_db, h11_peak_db, h11_notch_db,
//                 h11_distortion_db (the peak and notch fall back to the largest and smallest
//                 |H11| in [f_p/2, 2 f_p] where |H11| has no local extremum, so that the
//                 objective stays defined)
// An adaptive compensator is not in the frequency view (TVC alone there): tuning its
// parameters needs the tracking objective, and a frequency objective over them is refused.
//
// Constraints, in this order (those off are left out):
//   least_damping_ratio  >= max(tune.min_damping_ratio, 0): always, so that the loop with
//                        the specimen is stable;
//   bare_deviation_db    <= tune.max_bare_deviation_db: the bare tables' worst |H_ii| in dB
//                        on the band's grid (the flat objective's worst);
//   gain_margin_db, phase_margin_deg  >= their minimum, at the valve inputs with the specimen;
//   peak_drive, stroke_fraction       <= their maximum, on the training records: only when the
//                        objective runs them (tracking); else they are evaluated at the start and
//                        at the optimum and reported, not enforced, and the report says so.
// An unstable loop has a negative least damping ratio, continued below -1 for unstable real
// poles (tune::Damping::constraint_value): a continuous constraint; a candidate
// whose runs cannot be made (unstable, diverged, interlock) is a failed, infeasible point.

#include <complex>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/tune/loop_measures.hpp"
#include "shakearray/tune/optimizer.hpp"
#include "shakearray/tune/options.hpp"

namespace shakearray {

struct TuneParameter {
  std::string name;  // as in tune.parameters
  std::string unit;
  double lower = 0.0, upper = 0.0, initial = 0.0;
  bool log_scale = false;
};

/// Everything one candidate gives.
struct TuneMeasures {
  tune::Flatness flat;
  tune::Interaction interaction;
  tune::Damping damping;
  tune::Margins margins;
  bool has_features = false;  // tune.match_features given: the features below were computed
  tune::SpecimenFeatures features;
  std::vector<double> match_values;  // one per tune.match_features entry [dB]
  bool ran = false;                  // the training records were run
  struct RecordResult {
    std::string name;
    double j1_ms = 0.0, j2_pct = 0.0, j3_pct = 0.0, peak_drive = 0.0, stroke_fraction = 0.0;
  };
  std::vector<RecordResult> records;
  double flat_term = 0.0, interaction_term = 0.0, tracking_term = 0.0, match_term = 0.0;
  double objective = 0.0;
  /// The mean over the records of the worst table's J2 [%] (NaN if not run).
  [[nodiscard]] double mean_j2_pct() const;
  std::string failure;
};

/// The problem of a configuration's [tune] section.
class TuneProblem {
 public:
  /// Throws ConfigError or std::invalid_argument for a bad [tune] section: an unknown
  /// parameter (with a suggestion), bounds outside a parameter's limits, a frequency
  /// objective on an adaptive compensator's parameter, bad assignments in a case.
  explicit TuneProblem(const Config& config);

  [[nodiscard]] const tune::TuneOptions& section() const noexcept { return section_; }
  [[nodiscard]] const std::vector<TuneParameter>& parameters() const noexcept { return params_; }
  [[nodiscard]] std::vector<tune::Variable> variables() const;
  [[nodiscard]] bool runs_records() const noexcept { return weight("tracking") > 0.0; }
  [[nodiscard]] double weight(const std::string& objective) const noexcept;

  /// The configuration with the candidate x set (tvc gains, compensator keys).
  [[nodiscard]] Config apply(const Config& base, std::span<const double> x) const;
  /// The candidate's objective and constraints on `base` (the configuration, or a
  /// validation case of it); `with_runs` runs the training records (peak drive, stroke and
  /// the tracking objective), as the search does when the objective tracks.
  [[nodiscard]] tune::Evaluation evaluate(const Config& base, std::span<const double> x, bool with_runs,
                                          TuneMeasures* measures = nullptr) const;
  /// The training records: the configuration with each tune.records entry's assignments
  /// (one for the configured simulate.record if none).
  [[nodiscard]] std::vector<std::pair<std::string, Config>> training_cases(const Config& base) const;
  /// f_p of the match features [Hz] (0 if none are given).
  [[nodiscard]] double match_frequency_hz() const noexcept { return match_fp_hz_; }

 private:
  tune::TuneOptions section_;
  std::vector<TuneParameter> params_;
  bool design_targets_ = false;
  double match_fp_hz_ = 0.0;
};

/// The match features tune.match_features may name, and a feature's value [dB].
[[nodiscard]] const std::vector<std::string>& match_feature_names();
[[nodiscard]] double match_feature(const tune::SpecimenFeatures& f, const std::string& name);

struct TuneValidationCase {
  std::string name;  // "training", "record: simulate.record=...", "specimen: ..."
  std::string kind;  // training, record, specimen
  double objective_initial = 0.0, objective_tuned = 0.0;
  double j2_initial_pct = 0.0, j2_tuned_pct = 0.0;  // mean over its records of the worst table's J2
  std::string failure;                              // a run that could not be made
  /// Training improved but this case got worse.
  bool overfit = false;
};

/// The figures' data: H11 of the bare table and with the specimen, and H12, at the start
/// and at the optimum (0.1-100 Hz, continuous view); table 1's acceleration error on the
/// first training record (decimated to about 1000 samples a second).
struct TuneCurves {
  std::vector<double> f_hz;
  std::vector<std::complex<double>> bare_initial, bare_tuned, h11_initial, h11_tuned, h12_initial, h12_tuned;
  std::vector<double> t_s, error_initial, error_tuned;  // [m/s^2]
};

struct TuneRun {
  tune::TuneOptions section;
  std::vector<TuneParameter> parameters;
  tune::OptimizerResult result;
  TuneMeasures initial, tuned;                      // at the start and the optimum, with the runs
  tune::Evaluation initial_checked, tuned_checked;  // every constraint, the runs' included
  bool records_in_search = false;                   // peak drive and stroke enforced in the search
  /// The compensator has no realization (adaptive, or a Python one that declares none): the
  /// frequency view's constraints (damping, bare deviation, margins) hold for TVC's loop
  /// without it, and the report says so.
  bool compensator_outside_frequency_view = false;
  std::vector<TuneValidationCase> validation;
  std::string tuned_toml;  // the fragment: [tvc] gains and/or [compensator] keys
  Config initial_config, tuned_config;
  TuneCurves curves;
  double seconds = 0.0;
  [[nodiscard]] bool ok() const noexcept { return result.feasible(); }
};

/// Runs the tuning of config's [tune] section. Throws for bad input only (TuneProblem); an
/// infeasible result returns with ok() false (every constraint's value in tuned_checked).
[[nodiscard]] TuneRun run_tune(const Config& config);

/// Thrown by run_tune when its `cancel` asks it to stop (an interrupt from Python).
class TuneCancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// The same, asking `cancel` before each evaluation of the search: true ends the tuning
/// there with TuneCancelled (nothing of it is returned).
[[nodiscard]] TuneRun run_tune(const Config& config, const std::function<bool()>& cancel);

/// The optimizer options of a [tune] section.
[[nodiscard]] tune::OptimizerOptions optimizer_options(const tune::TuneOptions& s);

/// The value as TOML text that reads back exactly (shortest round trip, always a float).
[[nodiscard]] std::string toml_float(double v);

}  // namespace shakearray
