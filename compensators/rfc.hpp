#pragma once
// Reaction force compensation (RFC), after Tang et al. (the seed paper's ref. [15]):
// the force the specimen puts on each table is computed in real time from the
// theoretical specimen model driven by the measured table motion, and compensated
// through the same valve-to-force inverse as FFC (given_motion by default):
//
//   M q'' + C_ii q' + K_ii q = -(K_ib x_m + C_ib v_m)               (the model specimen)
//   f_b = -(K_bi q + C_bi q' + K_bb x_m + C_bb v_m)                 (its force on attachment b)
//   correction_i = -C(s) L(s) sum_{b on table i} f_b
//
// x_m, v_m are the measured displacement and velocity of the attached tables. The model is
// the configured specimen scaled by (1 + mass_error) and (1 + stiffness_error), damping
// unchanged, to study model error. Works for any N and any specimen (matrix form too).
// sensor_inverse and lag_compensation realize the inverse as ffc.hpp says (x_m and v_m
// come through the sensors as a_m and p_m do); `model` is a model file (fit.toml: the
// hydraulic fit's [table] and [valve], the modal fit's [specimen]) for the model specimen
// and the inverse, overlaid on the configuration by make_compensator.

#include "shakearray/compensators/ffc.hpp"

namespace shakearray {

struct RfcParams {
  std::string inverse = "given_motion";
  double cutoff_hz = 300.0;
  double mass_error = 0.0;       // relative error of the model's mass matrix
  double stiffness_error = 0.0;  // relative error of the model's stiffness matrix
  bool sensor_inverse = false, lag_compensation = false;
  std::string model;  // a model file overlaid on the configuration; "" = the configured model
  [[nodiscard]] static const ParamTable<RfcParams>& table();
  /// The table's limits, and cutoff_hz below the Nyquist frequency.
  void validate(double sample_rate_hz) const;
};

/// RFC's realization of its inverse (ffc.hpp).
[[nodiscard]] InverseRealization inverse_realization(const RfcParams& p, int delay_samples, double sample_rate_hz);

[[nodiscard]] StateSpace rfc_realization(const ModelParams& model, const RfcParams& p, int delay_samples = 0,
                                         double sample_rate_hz = 4096.0);

class ReactionForceCompensator final : public LtiCompensator {
 public:
  ReactionForceCompensator(const ModelParams& model, const RfcParams& p, double sample_rate_hz, int delay_samples = 0)
      : LtiCompensator(rfc_realization(model, p, delay_samples, sample_rate_hz), sample_rate_hz) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "rfc"; }
};

void register_rfc(CompensatorRegistry& r);

}  // namespace shakearray
