#pragma once
// The [tune] section of a configuration, owned by this layer and described once, by
// TuneOptions::table() (name, unit, limits, help). Its keys and defaults are also in
// configs/default.toml, the commented file users copy from; a test holds the two equal.
// Parameter names, algorithms and the assignments of the cases are checked by the tune run
// (experiments/runs/tune_run.hpp), which knows the configuration they apply to.

#include <cstdint>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/core/param_table.hpp"

namespace shakearray::tune {

struct TuneOptions {
  std::vector<std::string> parameters{"tvc_design.displacement_pole_hz", "tvc_design.pair_frequency_hz",
                                      "tvc_design.pair_damping_ratio"};
  std::vector<double> lower{0.5, 10.0, 0.4}, upper{8.0, 90.0, 0.99};
  std::vector<double> initial;  // empty: the configuration's values
  std::vector<std::string> objectives{"flat"};
  std::vector<double> weights{1.0};
  double band_lo_hz = 0.4, band_hi_hz = 50.0;
  int band_points = 200;
  std::vector<double> tracking_weights{0.0, 1.0, 0.0};  // J1 [ms], J2 [%], J3 [%]
  std::vector<std::string> records;  // assignment lists, one a case
  std::vector<std::string> validation_records{
      "simulate.record=\"kobe_1995_jma_fn_fp.txt\"; simulate.record_unit=\"cm/s2\"; simulate.record_column=\"1\"",
      "simulate.record=\"northridge_1994_sylmar_fn_fp.txt\"; simulate.record_unit=\"cm/s2\"; "
      "simulate.record_column=\"1\""};
  std::vector<std::string> validation_specimens{"specimen.mass_kg=6000.0", "specimen.natural_frequency_hz=6.0"};
  std::vector<std::string> match_features;                                     // the match objective's features
  std::vector<double> match_targets;                                           // one per feature [dB]
  double match_frequency_hz = 0.0;  // f_p of the features (0: the lumped specimen's)
  double min_damping_ratio = 0.05, min_gain_margin_db = 6.0, min_phase_margin_deg = 30.0, max_peak_drive = 0.9,
         max_stroke_fraction = 0.9, max_bare_deviation_db = 0.0;  // constraints (0: off)
  std::string algorithm = "LN_COBYLA", local_algorithm = "LN_BOBYQA";
  int max_evaluations = 300;
  double max_time_s = 0.0, rel_tol = 1e-4, penalty_weight = 10.0;
  bool random_start = false;
  std::uint64_t seed = 1;

  [[nodiscard]] static const ParamTable<TuneOptions>& table();
  /// Sizes that must agree, bounds, known objectives; throws std::invalid_argument naming the key.
  void validate() const;
};

/// The objectives `tune` knows.
[[nodiscard]] const std::vector<std::string>& objective_names();

/// [tune], read and checked. Throws ConfigError naming the key.
[[nodiscard]] TuneOptions read_tune_options(const Config& config);

}  // namespace shakearray::tune
