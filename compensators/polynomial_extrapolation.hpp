#pragma once
// Polynomial extrapolation of the command ("poly_extrapolation"), after Horiuchi, Inoue,
// Konno and Namita, "Real-time hybrid experimental system with actuator delay compensation
// and its application to a piping system with energy absorber", Earthquake Eng. Struct.
// Dyn. 28 (1999): the table lags its command by about a delay tau, so it is given, in place
// of the command now, the command's value tau ahead, extrapolated by the polynomial of
// order m through the command's last m + 1 samples.
//
// With u = tau / T and the samples at t_n - j T (j = 0..m), the extrapolation is the
// Lagrange form
//   c(t_n + tau) = sum_j l_j c[n - j],   l_j = prod_{i != j} (u + i) / (i - j),
// a FIR filter (m = 1: (1 + u) c[n] - u c[n - 1]). It shapes each table's command through
// the command port (core/compensator.hpp): the same filter on the reference acceleration,
// velocity and displacement, which keeps the three consistent (a linear filter commutes with
// the derivatives). The filter is defined in discrete time; its continuous realization is
// the one whose Tustin discretization it is (continuous_from_tustin), so that both views
// are exact. It needs no model and runs on any plant.
//
// The price, as the paper notes: the extrapolation amplifies what is above the command's
// band (|sum_j l_j e^{-j w T j}| grows with w), the more the higher the order and the
// longer tau. tau is the delay to make up: measure it first (J1 of a run without it).

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/registry.hpp"

namespace shakearray {

struct PolyExtrapolationParams {
  double delay_s = 0.006;  // tau: TVC's J1 on the default El Centro run is 6.13 ms
  double order = 3.0;      // m, 1 to 5
  [[nodiscard]] static const ParamTable<PolyExtrapolationParams>& table();
  void validate(double sample_rate_hz) const;
};

/// l_0 .. l_m for extrapolating `u` samples ahead with the polynomial of order m.
[[nodiscard]] std::vector<double> extrapolation_weights(int order, double u);

/// The discrete FIR of every table's three command values (inputs the references, outputs
/// the command corrections c(t + tau) - c(t)).
[[nodiscard]] StateSpace poly_extrapolation_discrete(int n_tables, const PolyExtrapolationParams& p,
                                                     double sample_rate_hz);

class PolynomialExtrapolation final : public LtiCompensator {
 public:
  PolynomialExtrapolation(int n_tables, const PolyExtrapolationParams& p, double sample_rate_hz)
      : LtiCompensator(continuous_from_tustin(poly_extrapolation_discrete(n_tables, p, sample_rate_hz), sample_rate_hz),
                       sample_rate_hz) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "poly_extrapolation"; }
};

void register_poly_extrapolation(CompensatorRegistry& r);

}  // namespace shakearray
