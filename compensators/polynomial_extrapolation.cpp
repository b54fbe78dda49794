#include "shakearray/compensators/polynomial_extrapolation.hpp"

#include <cmath>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<PolyExtrapolationParams>& PolyExtrapolationParams::table() {
  static const ParamTable<PolyExtrapolationParams> t{
      number("delay_s", &PolyExtrapolationParams::delay_s, "s", Range::closed(0.0, 0.1),
             "the delay to make up: how far ahead the command is extrapolated"),
      number("order", &PolyExtrapolationParams::order, "1", Range::closed(1.0, 5.0),
             "order of the polynomial through the last order + 1 command samples"),
  };
  return t;
}

void PolyExtrapolationParams::validate(double) const {
  check_params(table(), *this, "compensator");
  if (order != std::floor(order))
    throw std::invalid_argument("compensator.order = " + check::format_value(order) + " must be a whole number");
}

std::vector<double> extrapolation_weights(int order, double u) {
  std::vector<double> l(static_cast<std::size_t>(order + 1), 1.0);
  for (int j = 0; j <= order; ++j)
    for (int i = 0; i <= order; ++i)
      if (i != j) l[static_cast<std::size_t>(j)] *= (u + i) / static_cast<double>(i - j);
  return l;
}

StateSpace poly_extrapolation_discrete(int N, const PolyExtrapolationParams& p, double fs) {
  const int m = static_cast<int>(p.order);
  const std::vector<double> l = extrapolation_weights(m, p.delay_s * fs);
  // One channel: states s_j = c[n - j], j = 1..m (a shift register); the correction
  // (l_0 - 1) c[n] + sum_j l_j s_j.
  const Eigen::Index channels = static_cast<Eigen::Index>(N) * kCommandPerTable, n = channels * m;
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, channels);
  s.C = Eigen::MatrixXd::Zero(channels, n);
  s.D = Eigen::MatrixXd::Zero(channels, channels);
  static const char* refs[kCommandPerTable] = {"reference_acceleration", "reference_velocity", "reference_displacement"};
  for (Eigen::Index ch = 0; ch < channels; ++ch) {
    const Eigen::Index o = ch * m;
    s.B(o, ch) = 1.0;
    for (int j = 1; j < m; ++j) s.A(o + j, o + j - 1) = 1.0;
    for (int j = 1; j <= m; ++j) s.C(ch, o + j - 1) = l[static_cast<std::size_t>(j)];
    s.D(ch, ch) = l[0] - 1.0;
    const std::string tn = "table" + std::to_string(ch / kCommandPerTable + 1) + ".";
    const auto k = static_cast<std::size_t>(ch % kCommandPerTable);
    s.inputs.push_back({tn + refs[k], ""});
    s.outputs.push_back({tn + std::string(kCommandNames[k]), ""});
    for (int j = 1; j <= m; ++j) s.states.push_back({tn + "poly." + std::string(kCommandNames[k]) + "." + std::to_string(j), ""});
  }
  return s;
}

void register_poly_extrapolation(CompensatorRegistry& r) {
  r.add(compensator_entry<PolyExtrapolationParams>(
      "poly_extrapolation",
      "polynomial extrapolation of the command over the table's delay (Horiuchi et al. 1999), on the command port",
      PolyExtrapolationParams::table(),
      [](const PolyExtrapolationParams& p, const CompensatorContext& ctx) {
        return std::make_unique<PolynomialExtrapolation>(ctx.model->n_tables(), p, ctx.sample_rate_hz);
      }));
}

}  // namespace shakearray
