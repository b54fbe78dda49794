#include "shakearray/compensators/rfc.hpp"

#include <stdexcept>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<RfcParams>& RfcParams::table() {
  static const ParamTable<RfcParams> t{
      choice("inverse", &RfcParams::inverse, {"given_motion", "free_table"}, "given_motion or free_table, as for ffc"),
      number("cutoff_hz", &RfcParams::cutoff_hz, "Hz", Range::above(0.0),
             "corner of the low pass that makes the inverse causal"),
      number("mass_error", &RfcParams::mass_error, "1", Range::half_open(-0.9, 10.0),
             "relative error of the model specimen's mass"),
      number("stiffness_error", &RfcParams::stiffness_error, "1", Range::half_open(-0.9, 10.0),
             "relative error of the model specimen's stiffness"),
      flag("sensor_inverse", &RfcParams::sensor_inverse, "include the inverse of the model's sensor dynamics (as ffc)"),
      flag("lag_compensation", &RfcParams::lag_compensation,
           "a first-order lead cancelling the low pass's and the digital loop's hold and delay lag (as ffc)"),
      text("model", &RfcParams::model,
           "a model file (fit.toml of shakearray identify) overlaid on the configuration for the model specimen and "
           "the inverse; \"\" = the configured model"),
  };
  return t;
}

void RfcParams::validate(double fs) const {
  check_params(table(), *this, "compensator");
  check::below_nyquist("compensator", "cutoff_hz", cutoff_hz, fs);
}

InverseRealization inverse_realization(const RfcParams& p, int delay_samples, double fs) {
  return inverse_realization(p.inverse, p.cutoff_hz, p.sensor_inverse, p.lag_compensation, delay_samples, fs);
}

StateSpace rfc_realization(const ModelParams& model, const RfcParams& p, int delay_samples, double fs) {
  const Specimen& sp = model.specimen;
  const int N = model.n_tables();
  const Eigen::Index n = sp.interior_dofs(), nb = sp.boundary_dofs();
  if (nb == 0)
    throw std::invalid_argument("compensator 'rfc' needs a specimen attached to the tables (specimen.model)");
  const Eigen::MatrixXd K = (1.0 + p.stiffness_error) * sp.stiffness_n_per_m, C = sp.damping_n_s_per_m;
  const Eigen::MatrixXd M = (1.0 + p.mass_error) * sp.mass_kg;
  // The model specimen: states [q; q'], inputs [x_b (nb); v_b (nb)], outputs the force on
  // each table (N).
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  s.B = Eigen::MatrixXd::Zero(2 * n, 2 * nb);
  Eigen::MatrixXd Cb = Eigen::MatrixXd::Zero(nb, 2 * n), Db = Eigen::MatrixXd::Zero(nb, 2 * nb);
  if (n > 0) {
    const Eigen::MatrixXd Minv = M.llt().solve(Eigen::MatrixXd::Identity(n, n));
    s.A.topRightCorner(n, n).setIdentity();
    s.A.bottomLeftCorner(n, n) = -Minv * K.topLeftCorner(n, n);
    s.A.bottomRightCorner(n, n) = -Minv * C.topLeftCorner(n, n);
    s.B.bottomLeftCorner(n, nb) = -Minv * K.topRightCorner(n, nb);
    s.B.bottomRightCorner(n, nb) = -Minv * C.topRightCorner(n, nb);
    Cb.leftCols(n) = -K.bottomLeftCorner(nb, n);
    Cb.rightCols(n) = -C.bottomLeftCorner(nb, n);
  }
  Db.leftCols(nb) = -K.bottomRightCorner(nb, nb);
  Db.rightCols(nb) = -C.bottomRightCorner(nb, nb);
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(N, nb);
  for (Eigen::Index b = 0; b < nb; ++b) sum(sp.attachment_tables[static_cast<std::size_t>(b)], b) = 1.0;
  s.C = sum * Cb;
  s.D = sum * Db;
  for (Eigen::Index j = 0; j < n; ++j)
    s.states.push_back({"rfc.model." + sp.dof_names[static_cast<std::size_t>(j)] + ".q", "m"});
  for (Eigen::Index j = 0; j < n; ++j)
    s.states.push_back({"rfc.model." + sp.dof_names[static_cast<std::size_t>(j)] + ".qdot", "m/s"});
  for (const char* kind : {"measured_displacement", "measured_velocity"})
    for (Eigen::Index b = 0; b < nb; ++b)
      s.inputs.push_back(
          {"table" + std::to_string(sp.attachment_tables[static_cast<std::size_t>(b)] + 1) + "." + kind, ""});
  for (int i = 0; i < N; ++i) s.outputs.push_back({"table" + std::to_string(i + 1) + ".specimen_force", "N"});
  std::vector<StateSpace> chains;
  const InverseRealization how = inverse_realization(p, delay_samples, fs);
  for (int i = 0; i < N; ++i) chains.push_back(inverse_chain(model.tables[static_cast<std::size_t>(i)], how));
  StateSpace out = series(s, append(chains));
  out.inputs = s.inputs;
  out.outputs.clear();
  for (int i = 0; i < N; ++i) out.outputs.push_back({"table" + std::to_string(i + 1) + ".drive_correction", "1"});
  return out;
}

void register_rfc(CompensatorRegistry& r) {
  r.add(needs_hydraulic_model(
      "its inverse chain uses the table's hydraulics",
      compensator_entry<RfcParams>(
      "rfc",
      "reaction force compensation (after Tang et al.): the specimen's force on each table from the theoretical "
      "specimen model and the measured table motion, through the FFC inverse",
      RfcParams::table(), [](const RfcParams& p, const CompensatorContext& ctx) {
        return std::make_unique<ReactionForceCompensator>(*ctx.model, p, ctx.sample_rate_hz, ctx.delay_samples);
      })));
}

}  // namespace shakearray
