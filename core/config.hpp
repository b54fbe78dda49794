#pragma once
// Configuration: the built-in default (configs/default.toml, compiled in), overlaid by
// a user's TOML file, overlaid by `key=value` assignments from the command line.
// Every key a user sets must exist in the default or be one of the optional specimen
// matrix keys, with a value of the same type; otherwise ConfigError names the key.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "shakearray/core/model.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/param_table.hpp"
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
  /// Sets one key to a typed value, checked as set() checks it, without going through text
  /// (`tune` writes its candidates so).
  void set_value(std::string_view key, const ParamValue& value);

  /// The generic section view: the keys [name] holds directly (not its sub-tables'), as
  /// parameter values, for the parameter table of the layer that owns the section
  /// (read_section). Whole numbers arrive as numbers.
  [[nodiscard]] ParamMap section(std::string_view name) const;
  /// The sub-tables [prefix.NAME] of an open section, NAME -> FIELD -> value, e.g.
  /// subsections("identify.channels"). Throws ConfigError for a key of another shape
  /// (`shape` says what a sub-table holds).
  [[nodiscard]] std::map<std::string, ParamMap> subsections(std::string_view prefix, std::string_view shape) const;
  /// The names NAME of the sub-tables [section.NAME] that hold a key (identify.channels,
  /// identify.KIND), so that their owner can refuse one it does not know.
  [[nodiscard]] std::vector<std::string> subsection_names(std::string_view section) const;
  /// Where a key's value came from: "FILE:LINE", "--set", "built-in default:LINE"
  /// ("" for a key without a value).
  [[nodiscard]] std::string origin(std::string_view key) const;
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
  /// [table] model and its sub-tables (lti_table.hpp) for `n_tables` tables: none for the
  /// hydraulic model. Throws ConfigError naming the key; a hydraulic, valve, sensor or TVC key
  /// set for a linear model, or a sub-table the chosen model does not read, is refused.
  [[nodiscard]] std::optional<LtiTables> table_model(int n_tables) const;
  /// specimen.model = "modal": its modes, masses and response points (specimen.hpp).
  [[nodiscard]] ModalSpecimen modal_specimen(int n_tables) const;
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
  /// [[compensators]]: a chain, its members in order (empty: none; docs/compensators.md).
  /// Throws ConfigError for a member without a name, named "none", a gap in the members'
  /// numbers (compensators.K.FIELD from --set), or a chain beside [compensator] name.
  [[nodiscard]] std::vector<CompensatorSpec> compensator_chain() const;
  /// [sensors] measured, checked: known names, and TVC's three present.
  [[nodiscard]] std::vector<std::string> measured_signals() const;

  /// A list of file names (e.g. plugins.load), each relative one taken beside the
  /// configuration file that named it (from --set: as given, from the current folder).
  /// Throws ConfigError for a value that is not a list of non-empty strings.
  [[nodiscard]] std::vector<std::filesystem::path> paths(std::string_view key) const;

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

/// The section `name` of `c` read into P through P::table(): P{} overwritten by the
/// section's keys (types checked), then the table's limits, then P::validate() for what
/// ties fields together. Throws ConfigError naming the key, the value and the limit.
template <class P>
[[nodiscard]] P read_section(const Config& c, const std::string& name) {
  try {
    P p{};
    overlay_params(P::table(), c.section(name), p, "[" + name + "]", name);
    check_params(P::table(), p, name);
    p.validate();
    return p;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

/// The values of P's table as JSON (config.json), each under its key.
template <class P>
[[nodiscard]] nlohmann::json params_json(const P& p) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& kv : param_values(P::table(), p)) std::visit([&](const auto& x) { j[kv.first] = x; }, kv.second);
  return j;
}

/// JSON of a model (SI units; the lumped specimen's derived k and c included).
[[nodiscard]] nlohmann::json to_json(const ModelParams& params);

}  // namespace shakearray
