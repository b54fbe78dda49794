#pragma once
// Disturbance observer (DOB), after Iwasaki et al. (the seed paper's ref. [17]): the
// specimen's reaction is estimated as an equivalent input disturbance, from the measured
// table velocity and the drive through the inverse of a nominal model of the bare table,
// low-passed by a Q-filter, and cancelled in the drive:
//
//   P_n(s) = v / u_v = (k_q/A_p) G_sv / (s^2 M V / (4 beta A_p^2) + s M K_ce / A_p^2 + 1)
//            (the bare table, valve included, nominal = configured parameters)
//   d_hat = Q(s) [ P_n^-1(s) v_m - u_v ],    u_v = u_tvc - d_hat,
//   Q(s)  = (w_q / (s + w_q))^4,  w_q = 2 pi cutoff_hz   (order 4: P_n^-1 is improper by 4)
// Solving the loop inside, the correction -d_hat = -Q/(1-Q) (P_n^-1 v_m - u_tvc), realized
// from its inputs v_m and the TVC drive u_tvc. The sensor dynamics are left out of P_n
// (they are above the Q-filter's band); mass_error scales the nominal table mass.

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct DobParams {
  double cutoff_hz = 5.0;   // of Q
  double mass_error = 0.0;  // relative error of the nominal table mass
  [[nodiscard]] static const ParamTable<DobParams>& table();
  /// The table's limits, and cutoff_hz below the Nyquist frequency.
  void validate(double sample_rate_hz) const;
};

[[nodiscard]] StateSpace dob_realization(const ModelParams& model, const DobParams& p);

class DisturbanceObserver final : public LtiCompensator {
 public:
  DisturbanceObserver(const ModelParams& model, const DobParams& p, double sample_rate_hz)
      : LtiCompensator(dob_realization(model, p), sample_rate_hz) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "dob"; }
};

void register_dob(CompensatorRegistry& r);

}  // namespace shakearray
