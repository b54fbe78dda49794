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
//   L(s) = (w_c / (s + w_c))^3,  w_c = 2 pi cutoff_hz,
// third order because 1/G_sv makes both inverses improper by up to three degrees. The
// free_table inverse keeps its integrator (the 1/s of eq. 13) exactly.

#include <complex>
#include <string>

#include "shakearray/compensators/lti.hpp"
#include "shakearray/compensators/registry.hpp"

namespace shakearray {

struct FfcParams {
  std::string inverse = "given_motion";  // "given_motion" | "free_table"
  double acceleration_error = 0.0;       // alpha, dimensionless (0.15 = 15 %)
  double force_error = 0.0;              // gamma
  std::string force_signal = "delta_p";  // "delta_p" (A_p p_m) | "force" (load cell)
  double cutoff_hz = 300.0;              // of L(s)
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

/// -C(s) L(s) for one table as a state space: input the force to compensate [N], output
/// the drive correction [1]. Shared with the reaction force compensation (rfc.hpp).
[[nodiscard]] StateSpace inverse_chain(const TableParams& table, const std::string& inverse, double cutoff_hz);

/// The realization for all tables: inputs per table a_m and p_m (or F_m), outputs the
/// drive corrections.
[[nodiscard]] StateSpace ffc_realization(const ModelParams& model, const FfcParams& p);

class ForceFeedbackCompensator final : public LtiCompensator {
 public:
  ForceFeedbackCompensator(const ModelParams& model, const FfcParams& p, double sample_rate_hz);
  [[nodiscard]] std::string_view name() const noexcept override { return "ffc"; }
  [[nodiscard]] const FfcParams& params() const noexcept { return p_; }

 private:
  FfcParams p_;
};

void register_ffc(CompensatorRegistry& r);

}  // namespace shakearray
