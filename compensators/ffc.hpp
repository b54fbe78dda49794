#pragma once
// Force feedback compensation (FFC), paper Section 3, eqs. (12)-(15).
//
// The interaction force on table i, from its measured acceleration and its measured
// delta-P (or actuator force), with the error coefficients alpha and gamma (eq. 15):
//   F_T = (1 - alpha) M_T a_m - (1 - gamma) A_p p_m          (eq. 12 when alpha = gamma = 0)
// a_m and p_m come through the sensor model (plant.hpp). The compensation (eq. 14) is fed
// back negatively to the drive:  u_v = G_3 u - G_4 a - C(s) F_T,  C = G_Fu^-1.
//
// Two inverses C(s), both improper:
//   free_table    eq. (13) as printed, the rigid table moving freely under the actuator force:
//                 C = (M_T V s^2 + 4 beta M_T K_ce s + 4 beta A_p^2) / (4 beta A_p M_T G_sv k_q s)
//   given_motion  the valve opening that adds a force at the measured (given) table motion:
//                 C = (V s / 4 beta + K_ce) / (A_p k_q G_sv)
// With ideal sensors and no errors, given_motion cancels the specimen's force exactly
// (k_q G_sv C / A_p = G_2, the term through which the specimen enters eq. 8), while
// free_table adds 1/(M_T s) F_T beyond it: see README, "Which inverse".
//
// Causal realization (time view, and the "realized" frequency view): C(s) L(s) with
//   L(s) = (w_c / (s + w_c))^n,  w_c = 2 pi cutoff_hz,
// n = 3 because 1/G_sv makes both inverses improper by up to three degrees. The
// free_table inverse keeps its integrator (the 1/s of eq. 13) exactly.
//
// The sensor-aware realization adds, each by a flag:
//   sensor_inverse     G_sen^-1(s) of the model's [sensor]: a_m and p_m reach FFC through
//                      the sensors (plant.hpp), whose lag leaves part of the specimen's
//                      force uncompensated (4.8 degrees at 9 Hz for Table 1's 150 Hz
//                      sensors); n grows by 2.
//   lag_compensation   a first-order lead (1 + tau s) with tau = n / w_c + (d + 1/2) / fs:
//                      L lags like a delay n / w_c at low frequencies, and the digital loop's
//                      hold and d computational delay samples (CompensatorContext) like
//                      (d + 1/2) / fs; the lead cancels both to first order in w, leaving a
//                      phase error of order (w / w_c)^3; n grows by 1. The hold term is the
//                      digital loop's: in the continuous frequency view it is a lead of
//                      (d + 1/2) / fs too many.
// Built from an identified model (`model` = a fit.toml of `shakearray identify`, overlaid on
// the configuration by the experiments layer, make_compensator), this is the fit-built FFC.

#include <complex>
#include <string>

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct FfcParams {
  std::string inverse = "given_motion";  // "given_motion" | "free_table"
  double acceleration_error = 0.0;       // alpha, dimensionless (0.15 = 15 %)
  double force_error = 0.0;              // gamma
  std::string force_signal = "delta_p";  // "delta_p" (A_p p_m) | "force" (load cell)
  double cutoff_hz = 300.0;              // of L(s)
  bool sensor_inverse = false;           // include G_sen^-1 (above)
  bool lag_compensation = false;         // the lead cancelling L's and the hold's lag (above)
  /// A model file (fit.toml) overlaid on the configuration for this compensator's model;
  /// "" = the configured model. Applied by make_compensator (experiments/runs/config_run.hpp).
  std::string model;
  /// Name, member, unit, limits and help of every field.
  [[nodiscard]] static const ParamTable<FfcParams>& table();
  /// The table's limits, and cutoff_hz below the Nyquist frequency.
  void validate(double sample_rate_hz) const;
};

/// C(s), the ideal inverse, for one table [1/N].
[[nodiscard]] std::complex<double> ffc_inverse(const TableParams& table, const std::string& inverse,
                                               std::complex<double> s);
/// L(s).
[[nodiscard]] std::complex<double> ffc_filter(double cutoff_hz, std::complex<double> s);

/// How C(s) is realized (the header's causal realization and its two flags).
struct InverseRealization {
  std::string inverse = "given_motion";
  double cutoff_hz = 300.0;
  bool sensor_inverse = false, lag_compensation = false;
  double hold_delay_s = 0.0;  // (d + 1/2) / fs, the lag the lead cancels besides L's
  /// The order n of L(s).
  [[nodiscard]] int filter_order() const noexcept { return 3 + (sensor_inverse ? 2 : 0) + (lag_compensation ? 1 : 0); }
};
/// The hold's and the computational delay's lag, (d + 1/2) / fs [s].
[[nodiscard]] double hold_delay_s(int delay_samples, double sample_rate_hz) noexcept;
/// The realization of an inverse, in a loop of `delay_samples` at `sample_rate_hz`.
[[nodiscard]] InverseRealization inverse_realization(const std::string& inverse, double cutoff_hz, bool sensor_inverse,
                                                     bool lag_compensation, int delay_samples, double sample_rate_hz);
/// FFC's.
[[nodiscard]] InverseRealization inverse_realization(const FfcParams& p, int delay_samples, double sample_rate_hz);

/// The realized C(s) L(s) (times G_sen^-1 and the lead, as flagged) [1/N].
[[nodiscard]] std::complex<double> realized_inverse(const TableParams& table, const InverseRealization& r,
                                                    std::complex<double> s);

/// -C(s) L(s) (times G_sen^-1 and the lead, as flagged) for one table as a state space:
/// input the force to compensate [N], output the drive correction [1]. Shared with the
/// reaction force compensation (rfc.hpp).
[[nodiscard]] StateSpace inverse_chain(const TableParams& table, const InverseRealization& r);

/// The given_motion inverse C = (a s + b) / (A_p G_sv), a = V / (4 beta k_q), b = K_ce / k_q,
/// split as (a s + b) H(s): H = L / (A_p G_sv) (times G_sen^-1 and the lead, as flagged) as
/// a state space of input the force [N] and two outputs, s H and H, so that the realized
/// inverse is a y_1 + b y_2 for any a and b (the adaptive FFC's, ffc_adaptive.hpp).
[[nodiscard]] StateSpace inverse_basis(const TableParams& table, const InverseRealization& r);
/// a and b of a table.
[[nodiscard]] double inverse_a(const TableParams& t) noexcept;
[[nodiscard]] double inverse_b(const TableParams& t) noexcept;

/// F_T of table `i` (0-based) from its [a_m, p_m] (or [a_m, F_m]): a gain-only state space,
/// inputs named table{i+1}.measured_acceleration and .measured_delta_p (or .measured_force).
[[nodiscard]] StateSpace force_estimate(const TableParams& table, int i, const FfcParams& p);

/// The realization for all tables: inputs per table a_m and p_m (or F_m), outputs the
/// drive corrections.
[[nodiscard]] StateSpace ffc_realization(const ModelParams& model, const FfcParams& p, int delay_samples = 0,
                                         double sample_rate_hz = 4096.0);

class ForceFeedbackCompensator final : public LtiCompensator {
 public:
  ForceFeedbackCompensator(const ModelParams& model, const FfcParams& p, double sample_rate_hz, int delay_samples = 0);
  [[nodiscard]] std::string_view name() const noexcept override { return "ffc"; }
  [[nodiscard]] const FfcParams& params() const noexcept { return p_; }

 private:
  FfcParams p_;
};

void register_ffc(CompensatorRegistry& r);

}  // namespace shakearray
