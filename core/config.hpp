#pragma once
// Configuration: the built-in default (configs/default.toml, compiled in), overlaid by
// a user's TOML file, overlaid by `key=value` assignments from the command line.
// Every key a user sets must exist in the default or be one of the optional specimen
// matrix keys, with a value of the same type; otherwise ConfigError names the key.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "shakearray/core/model.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/parameters.hpp"
#include "shakearray/core/record.hpp"
#include "shakearray/core/simulation_options.hpp"

namespace shakearray {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The text of configs/default.toml.
[[nodiscard]] std::string_view builtin_default_toml() noexcept;

struct FrequencyGrid {
  double f_min_hz = 0.1;
  double f_max_hz = 200.0;
  int points = 1001;
  void validate() const;
};

class Config {
 public:
  /// The built-in default.
  Config();
  ~Config();
  Config(const Config&);
  Config& operator=(const Config&);

  /// Overlays a TOML file. Throws ConfigError: missing file, syntax error (with line), unknown key, wrong type.
  void merge_file(const std::filesystem::path& path);
  /// Overlays TOML text; `source` names it in error messages.
  void merge_text(std::string_view toml, const std::string& source);
  /// Applies "key=value"; the value is TOML (3, 2.5e-3, "text", [1, 2]) or a bare word.
  void set(std::string_view assignment);
  /// Overlays a model fragment, such as the fit.toml that `shakearray identify` writes:
  /// keys of [table], [valve], [sensor] and [specimen] only. Throws ConfigError as
  /// merge_file does, and for a key of another section or a fragment that sets no key.
  void merge_model_file(const std::filesystem::path& path);
  void merge_model_text(std::string_view toml, const std::string& source);

  /// This configuration with bare tables: specimen.model = "none", every specimen key
  /// back to its default (so that none is refused as set for a model that ignores it).
  [[nodiscard]] Config without_specimen() const;

  /// The model; throws ConfigError naming the key on a wrong or out-of-range value, or a
  /// specimen key the user set for a specimen model that does not use it.
  [[nodiscard]] ModelParams model() const;
  [[nodiscard]] FrequencyGrid frequency_grid() const;

  /// The [simulate] section. The record path is resolved: as given if it exists, else
  /// inside the shipped datasets/ folder.
  [[nodiscard]] RecordSpec record_spec() const;
  [[nodiscard]] MotionProcessing motion_processing() const;
  [[nodiscard]] SimulationOptions simulation_options() const;
  /// [safety], [interlock.NAME] and [fault.NAME] (safety.hpp), as simulation_options().safety
  /// holds them: names checked, ranges checked by SafetyOptions::validate.
  [[nodiscard]] SafetyOptions safety_options() const;
  /// simulate.change_at_s and simulate.change: from that time on, the plant is this
  /// configuration with the change's assignments applied (model keys only). None when
  /// change_at_s < 0. Throws ConfigError for a change without a time (or the reverse), a
  /// key outside [table], [valve], [sensor], [specimen], or a bad value.
  struct PlantChange {
    double at_s = 0.0;
    std::vector<std::string> assignments;
    ModelParams after;
  };
  [[nodiscard]] std::optional<PlantChange> plant_change() const;
  /// The change at `at_s` (>= 0) to this configuration with `assignments` applied, checked
  /// as plant_change() checks simulate.change (which it serves).
  [[nodiscard]] PlantChange plant_change(double at_s, const std::vector<std::string>& assignments) const;
  /// [compensator]: the name ("none" = no compensator) and every other key as a parameter.
  struct CompensatorSpec {
    std::string name = "none";
    ParamMap params;
  };
  [[nodiscard]] CompensatorSpec compensator_spec() const;
  /// [sensors] measured, checked: known names, and TVC's three present.
  [[nodiscard]] std::vector<std::string> measured_signals() const;

  /// [identify], checked for types and ranges here; names (kinds, roles, units,
  /// parameters) are checked by the identify layer.
  struct IdentifySection {
    std::filesystem::path data;
    std::string format, time_column, kind, domain, hold, input;
    double sample_rate_hz = 0.0;
    std::vector<std::string> outputs, fit;
    double band_lo_hz = 0.5, band_hi_hz = 300.0, segment_s = 2.0, delay_s = 0.0, max_delay_s = 0.05;
    int max_iterations = 100, modes = 1, poles = 2;
    struct Channel {
      std::string name, column, role, unit;
      double scale = 1.0;
    };
    std::vector<Channel> channels;  // by name
  };
  [[nodiscard]] IdentifySection identify_section() const;

  /// [iterate], checked for types and ranges here (the iterate layer checks the rest).
  struct IterateSection {
    double identification_level = 1.0, identification_s = 120.0, identification_lo_hz = 0.1,
           identification_hi_hz = 100.0, segment_s = 8.0, discard_s = 4.0;
    std::uint64_t seed = 20261215;
    bool sensor_noise = true, sensor_correction = true, diagonal = false;
    double beta = 0.8, target_nrms_pct = 1.0, divergence_growth = 0.1, band_lo_hz = 0.2, band_hi_hz = 40.0,
           regularization = 1e-3, coherence_min = 0.5, max_condition = 1000.0;
    int max_iterations = 5, online_passes = 3;
    std::string online;
  };
  [[nodiscard]] IterateSection iterate_section() const;
  /// [tune], checked for types, sizes and ranges here; parameter names, algorithms and
  /// the assignments of the cases are checked by the tune run (experiments/tune_run.hpp).
  struct TuneSection {
    std::vector<std::string> parameters;
    std::vector<double> lower, upper, initial;  // initial empty: the configuration's values
    std::vector<std::string> objectives;
    std::vector<double> weights;
    double band_lo_hz = 0.4, band_hi_hz = 50.0;
    int band_points = 200;
    std::vector<double> tracking_weights;                                        // J1 [ms], J2 [%], J3 [%]
    std::vector<std::string> records, validation_records, validation_specimens;  // assignment lists
    std::vector<std::string> match_features;                                     // the match objective's features
    std::vector<double> match_targets;                                           // one per feature [dB]
    double match_frequency_hz = 0.0;  // f_p of the features (0: the lumped specimen's)
    double min_damping_ratio = 0.05, min_gain_margin_db = 6.0, min_phase_margin_deg = 30.0, max_peak_drive = 0.9,
           max_stroke_fraction = 0.9, max_bare_deviation_db = 0.0;
    std::string algorithm, local_algorithm;
    int max_evaluations = 300;
    double max_time_s = 0.0, rel_tol = 1e-4, penalty_weight = 10.0;
    bool random_start = false;
    std::uint64_t seed = 1;
  };
  [[nodiscard]] TuneSection tune_section() const;
  /// simulate.drive, resolved as simulate.record is (empty: none).
  [[nodiscard]] std::filesystem::path drive_file() const;

  struct OutputOptions {
    double band_lo_hz = 0.4, band_hi_hz = 50.0;
    int log_decimation = 1;
  };
  [[nodiscard]] OutputOptions simulation_output() const;

  /// Every resolved parameter in SI units, derived specimen k and c included.
  [[nodiscard]] nlohmann::json resolved_json() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// JSON of a model (SI units; the lumped specimen's derived k and c included).
[[nodiscard]] nlohmann::json to_json(const ModelParams& params);

}  // namespace shakearray
