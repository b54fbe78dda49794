#pragma once
// The whole parameter set of an N-table array: one source for the frequency view and
// the time view.

#include <optional>
#include <string>
#include <stdexcept>
#include <vector>

#include "shakearray/core/lti_table.hpp"
#include "shakearray/core/specimen.hpp"
#include "shakearray/core/table_params.hpp"

namespace shakearray {

struct ModelParams {
  std::vector<TableParams> tables{TableParams{}, TableParams{}};  // N >= 1
  Specimen specimen = LumpedSpecimen{}.to_specimen();
  /// Set when the specimen was given in the paper's lumped form (it then equals
  /// `lumped->to_specimen()`); the analytic transfer matrices need it.
  std::optional<LumpedSpecimen> lumped = LumpedSpecimen{};
  TvcGains tvc;
  /// Set when the tables are given as a linear model ([table] model = "transfer",
  /// "controlled", "transfer_matrix", "state_space"; lti_table.hpp): then `tables` keeps only the stroke, TVC
  /// does not act, and each table's command is its displacement (or acceleration) reference.
  std::optional<LtiTables> lti;
  /// Gain errors of the signals every compensator reads (not TVC's feedback, which reads
  /// its sensors exact, as in the paper's eq. 15): a compensator sees (1 - alpha) a_m for
  /// the measured acceleration and (1 - gamma) times the measured delta-P and force, the
  /// convention of FFC's own acceleration_error and force_error. 0 by default.
  CompensatorSensorErrors compensator_sensor_errors;

  [[nodiscard]] int n_tables() const noexcept { return static_cast<int>(tables.size()); }
  [[nodiscard]] bool hydraulic() const noexcept { return !lti.has_value(); }
  /// How the loop is named in figures: "TVC", or "transfer table" and so on.
  [[nodiscard]] std::string loop_name() const { return lti ? lti->model + " table" : "TVC"; }
  /// The reference and feedback gains of the loop's static law (loop_signals.hpp): TVC's on
  /// the hydraulic table; on a linear table model, the command is the displacement (or
  /// acceleration) reference itself, unit gain and no feedback.
  [[nodiscard]] TvcGains control_gains() const noexcept {
    if (!lti) return tvc;
    TvcGains g;
    (lti->command == TableCommand::kDisplacement ? g.kd_ref_per_m : g.ka_ref_s2_per_m) = 1.0;
    return g;
  }
  /// Throws std::invalid_argument naming the first bad parameter.
  void validate() const {
    if (tables.empty()) throw std::invalid_argument("array.tables = 0 must be >= 1");
    for (const auto& t : tables) t.validate("table");
    if (lti) lti->validate(n_tables());
    if (lumped) lumped->validate(n_tables());
    specimen.validate(n_tables());
    tvc.validate("tvc");
    compensator_sensor_errors.validate("sensors");
  }
};

}  // namespace shakearray
