#include "shakearray/compensators/dob.hpp"

#include <numbers>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<DobParams>& DobParams::table() {
  static const ParamTable<DobParams> t{
      number("cutoff_hz", &DobParams::cutoff_hz, "Hz", Range::above(0.0), "corner of the fourth-order Q-filter"),
      number("mass_error", &DobParams::mass_error, "1", Range::half_open(-0.9, 10.0),
             "relative error of the nominal table mass"),
  };
  return t;
}

void DobParams::validate(double fs) const {
  check_params(table(), *this, "compensator");
  check::below_nyquist("compensator", "cutoff_hz", cutoff_hz, fs);
}

StateSpace dob_realization(const ModelParams& model, const DobParams& p) {
  const double wq = 2.0 * std::numbers::pi * p.cutoff_hz;
  std::vector<StateSpace> per_table;
  for (int i = 0; i < model.n_tables(); ++i) {
    const TableParams& t = model.tables[static_cast<std::size_t>(i)];
    const double wv = 2.0 * std::numbers::pi * t.valve.natural_frequency_hz, zv = t.valve.damping_ratio;
    const double A = t.piston_area_m2, M = (1.0 + p.mass_error) * t.mass_kg;
    const double h2 = M * t.oil_volume_m3 / (4.0 * t.bulk_modulus_pa * A * A),
                 h1 = M * t.total_flow_pressure_coefficient() / (A * A);
    const double kp = t.flow_gain_m3_per_s / A;
    // Q P_n^-1 = wq^4 (h2 s^2 + h1 s + 1)(s^2 + 2 zv wv s + wv^2) / (kp wv^2 (s + wq)^4), and Q.
    const StateSpace qp = series(series(second_order(h2, h1, 1.0, 2.0 * wq, wq * wq),
                                        second_order(1.0, 2.0 * zv * wv, wv * wv, 2.0 * wq, wq * wq)),
                                 gain(std::pow(wq, 4) / (kp * wv * wv)));
    const StateSpace q =
        series(second_order(0.0, 0.0, wq * wq, 2.0 * wq, wq * wq), second_order(0.0, 0.0, wq * wq, 2.0 * wq, wq * wq));
    // y = QP v_m - Q (u_tvc + c), c = -y  (Q strictly proper, so no algebraic loop):
    // with z = [x_qp; x_q] and y = Cqp x_qp + Dqp v_m - Cq x_q,
    //   x_qp' = Aqp x_qp + Bqp v_m
    //   x_q'  = Aq x_q + Bq (u_tvc + c) = Aq x_q + Bq u_tvc - Bq (Cqp x_qp + Dqp v_m - Cq x_q)
    const Eigen::Index n1 = qp.nx(), n2 = q.nx();
    StateSpace s;
    s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
    s.A.topLeftCorner(n1, n1) = qp.A;
    s.A.bottomLeftCorner(n2, n1) = -q.B * qp.C;
    s.A.bottomRightCorner(n2, n2) = q.A + q.B * q.C;
    s.B = Eigen::MatrixXd::Zero(n1 + n2, 2);
    s.B.block(0, 0, n1, 1) = qp.B;
    s.B.block(n1, 0, n2, 1) = -q.B * qp.D;
    s.B.block(n1, 1, n2, 1) = q.B;
    s.C.resize(1, n1 + n2);
    s.C << -qp.C, q.C;  // c = -y
    s.D.resize(1, 2);
    s.D << -qp.D(0, 0), 0.0;
    const std::string tn = "table" + std::to_string(i + 1);
    for (Eigen::Index k = 0; k < n1 + n2; ++k) s.states.push_back({tn + ".dob.x" + std::to_string(k), "1"});
    s.inputs = {{tn + ".measured_velocity", "m/s"}, {tn + ".tvc_drive", "1"}};
    s.outputs = {{tn + ".drive_correction", "1"}};
    per_table.push_back(std::move(s));
  }
  return append(per_table);
}

void register_dob(CompensatorRegistry& r) {
  r.add(needs_hydraulic_model(
      "its nominal model is the table's mass and piston area",
      compensator_entry<DobParams>(
      "dob",
      "disturbance observer (after Iwasaki et al.): the specimen's reaction as an input disturbance, from the "
      "measured velocity and the drive through a nominal bare-table model and a Q-filter",
      DobParams::table(), [](const DobParams& p, const CompensatorContext& ctx) {
        return std::make_unique<DisturbanceObserver>(*ctx.model, p, ctx.sample_rate_hz);
      })));
}

}  // namespace shakearray
