#include "shakearray/core/analytic.hpp"

#include <stdexcept>

namespace shakearray::analytic {

namespace {
using cd = std::complex<double>;

cd g2(const TableParams& t, cd s) {
  return (t.oil_volume_m3 * s / (4.0 * t.bulk_modulus_pa) + t.total_flow_pressure_coefficient()) /
         (t.piston_area_m2 * t.piston_area_m2);
}
cd g3(const TvcGains& g, cd s) { return g.ka_ref_s2_per_m + g.kv_ref_s_per_m / s + g.kd_ref_per_m / (s * s); }
cd g4(const TableParams& t, const TvcGains& g, cd s) {
  return t.sensor.at(s) * (g.ka_fb_s2_per_m + g.kv_fb_s_per_m / s + g.kd_fb_per_m / (s * s));
}
cd valve_factor(const TableParams& t, cd s) {
  return t.flow_gain_m3_per_s * t.valve.at(s) / t.piston_area_m2;
}
}  // namespace

DualTableResponse paper_eq11(const TableParams& t, const LumpedSpecimen& sp, const TvcGains& g, cd s) {
  if (sp.tables.size() != 2) throw std::invalid_argument("paper eq. (11) needs a specimen tied to two tables");
  const double k = sp.stiffness_n_per_m(), c = sp.damping_n_s_per_m(), Mp = sp.mass_kg, MT = t.mass_kg;
  const cd G2 = g2(t, s);
  const cd Gp = Mp * s * s + 2.0 * c * s + 2.0 * k;
  const cd Gp1 = c * s + k;
  const cd kv = valve_factor(t, s);
  const cd GTa = G2 * (MT * s * s + c * s + k) / (s * s) + 1.0 / s + kv * g4(t, g, s);
  const cd pre = kv * g3(g, s);
  const cd den = Gp * GTa * GTa * s * s - 2.0 * G2 * Gp1 * Gp1 * GTa;
  return {pre * (Gp * GTa * s * s - G2 * Gp1 * Gp1) / den, pre * G2 * Gp1 * Gp1 / den};
}

Eigen::MatrixXcd lumped_transfer_matrix(const ModelParams& params, cd s, const ForceFeedbackAt* ffc) {
  if (!params.lumped) throw std::invalid_argument("the analytic transfer matrix needs a lumped specimen");
  const LumpedSpecimen& sp = *params.lumped;
  const int N = params.n_tables();
  const double k = sp.stiffness_n_per_m(), c = sp.damping_n_s_per_m();
  const cd Gp1 = c * s + k;
  const cd Gp = sp.mass_kg * s * s + static_cast<double>(sp.tables.size()) * Gp1;
  std::vector<bool> attached(static_cast<std::size_t>(N), false);
  for (int i : sp.tables) attached[static_cast<std::size_t>(i)] = true;

  // E = Em a: the specimen's pull on each table, (cs + k)(x_i - x_p) in acceleration terms.
  Eigen::MatrixXcd Em = Eigen::MatrixXcd::Zero(N, N);
  for (int i = 0; i < N; ++i) {
    if (!attached[static_cast<std::size_t>(i)]) continue;
    Em(i, i) += Gp1 / (s * s);
    for (int j = 0; j < N; ++j)
      if (attached[static_cast<std::size_t>(j)]) Em(i, j) -= Gp1 * Gp1 / (s * s * Gp);
  }
  Eigen::MatrixXcd Z = Eigen::MatrixXcd::Zero(N, N);
  Eigen::VectorXcd K(N);
  for (int i = 0; i < N; ++i) {
    const TableParams& t = params.tables[static_cast<std::size_t>(i)];
    const cd G2 = g2(t, s), kv = valve_factor(t, s);
    cd diag = 1.0 / s + G2 * t.mass_kg + kv * g4(t, params.tvc, s);
    cd pull = G2;
    if (ffc) {
      const cd f = kv * ffc->compensator * t.sensor.at(s);
      diag += f * (ffc->force_error - ffc->acceleration_error) * t.mass_kg;
      pull -= f * (1.0 - ffc->force_error);
    }
    Z(i, i) += diag;
    Z.row(i) += pull * Em.row(i);
    K(i) = kv * g3(params.tvc, s);
  }
  return Z.fullPivLu().solve(Eigen::MatrixXcd(K.asDiagonal()));
}

}  // namespace shakearray::analytic
