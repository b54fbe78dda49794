#include "shakearray/compensators/ffc.hpp"

#include <numbers>
#include <stdexcept>

#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {
using cd = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace

const ParamTable<FfcParams>& FfcParams::table() {
  static const ParamTable<FfcParams> t{
      choice("inverse", &FfcParams::inverse, {"given_motion", "free_table"},
             "given_motion (valve opening for a force at the measured motion) or free_table (eq. 13)"),
      number("acceleration_error", &FfcParams::acceleration_error, "1", Range::half_open(-0.99, 0.99),
             "alpha of eq. 15: relative error of the acceleration sensor"),
      number("force_error", &FfcParams::force_error, "1", Range::half_open(-0.99, 0.99),
             "gamma of eq. 15: relative error of the force or delta-P sensor"),
      choice("force_signal", &FfcParams::force_signal, {"delta_p", "force"},
             "delta_p (A_p times the measured delta-P) or force (the actuator load cell)"),
      number("cutoff_hz", &FfcParams::cutoff_hz, "Hz", Range::above(0.0),
             "corner of the low pass that makes the inverse causal"),
      flag("sensor_inverse", &FfcParams::sensor_inverse,
           "include the inverse of the model's sensor dynamics, whose lag leaves part of the force uncompensated"),
      flag("lag_compensation", &FfcParams::lag_compensation,
           "a first-order lead cancelling the low pass's and the digital loop's hold and delay lag"),
      text("model", &FfcParams::model,
           "a model file (the fit.toml of shakearray identify) overlaid on the configuration for the inverse; "
           "\"\" = the configured model"),
  };
  return t;
}

void FfcParams::validate(double fs) const {
  check_params(table(), *this, "compensator");
  check::below_nyquist("compensator", "cutoff_hz", cutoff_hz, fs);
}

cd ffc_inverse(const TableParams& t, const std::string& inverse, cd s) {
  const double wv = kTwoPi * t.valve.natural_frequency_hz, zv = t.valve.damping_ratio;
  const cd inv_gsv = (s * s + 2.0 * zv * wv * s + wv * wv) / (wv * wv);
  const double b = t.bulk_modulus_pa, V = t.oil_volume_m3, A = t.piston_area_m2, M = t.mass_kg,
               kce = t.total_flow_pressure_coefficient(), kq = t.flow_gain_m3_per_s;
  if (inverse == "free_table")
    return (M * V * s * s + 4.0 * b * M * kce * s + 4.0 * b * A * A) / (4.0 * b * A * M * kq * s) * inv_gsv;
  return (V * s / (4.0 * b) + kce) / (A * kq) * inv_gsv;
}

cd ffc_filter(double cutoff_hz, cd s) {
  const double wc = kTwoPi * cutoff_hz;
  return std::pow(wc / (s + wc), 3);
}

double hold_delay_s(int delay_samples, double fs) noexcept { return (delay_samples + 0.5) / fs; }

InverseRealization inverse_realization(const std::string& inverse, double cutoff_hz, bool sensor_inverse,
                                       bool lag_compensation, int delay_samples, double fs) {
  return {inverse, cutoff_hz, sensor_inverse, lag_compensation, hold_delay_s(delay_samples, fs)};
}

InverseRealization inverse_realization(const FfcParams& p, int delay_samples, double fs) {
  return inverse_realization(p.inverse, p.cutoff_hz, p.sensor_inverse, p.lag_compensation, delay_samples, fs);
}

namespace {
// The lead's time constant: L's low-frequency lag plus the hold's.
double lead_s(const InverseRealization& r) {
  return r.filter_order() / (kTwoPi * r.cutoff_hz) + r.hold_delay_s;
}
cd sensor_inverse_at(const TableParams& t, cd s) {
  const double ws = kTwoPi * t.sensor.natural_frequency_hz, zs = t.sensor.damping_ratio;
  return (s * s + 2.0 * zs * ws * s + ws * ws) / (ws * ws);
}
}  // namespace

cd realized_inverse(const TableParams& t, const InverseRealization& r, cd s) {
  const double wc = kTwoPi * r.cutoff_hz;
  cd c = ffc_inverse(t, r.inverse, s) * std::pow(wc / (s + wc), r.filter_order());
  if (r.sensor_inverse) c *= sensor_inverse_at(t, s);
  if (r.lag_compensation) c *= 1.0 + lead_s(r) * s;
  return c;
}

namespace {
// What every realization of the inverse shares: G_sv^-1, and as flagged G_sen^-1 and the
// lead, in sections that each carry their share of L's poles at -w_c. Their product is
// that part of C(s) L(s) divided by *scale, the gain that gives the sections unit DC
// gain (w_c^2 / w^2 for each second-order section; the lead's section has unit DC gain).
StateSpace shared_sections(const TableParams& t, const InverseRealization& r, double* scale) {
  const double wv = kTwoPi * t.valve.natural_frequency_hz, zv = t.valve.damping_ratio;
  const double ws = kTwoPi * t.sensor.natural_frequency_hz, zs = t.sensor.damping_ratio;
  const double wc = kTwoPi * r.cutoff_hz;
  StateSpace chain = second_order(1.0, 2.0 * zv * wv, wv * wv, 2.0 * wc, wc * wc);
  *scale = wc * wc / (wv * wv);
  if (r.sensor_inverse) {
    chain = series(chain, second_order(1.0, 2.0 * zs * ws, ws * ws, 2.0 * wc, wc * wc));
    *scale *= wc * wc / (ws * ws);
  }
  if (r.lag_compensation) chain = series(chain, first_order(lead_s(r) * wc, wc, wc));  // w_c (1 + tau s) / (s + w_c)
  return chain;
}
}  // namespace

StateSpace inverse_chain(const TableParams& t, const InverseRealization& r) {
  const double wc = kTwoPi * r.cutoff_hz;
  const double b = t.bulk_modulus_pa, V = t.oil_volume_m3, A = t.piston_area_m2, M = t.mass_kg,
               kce = t.total_flow_pressure_coefficient(), kq = t.flow_gain_m3_per_s;
  // -C(s) L(s): the inverse's own first section (see the header for C), then the shared ones.
  const StateSpace first = r.inverse == "free_table"
                               ? second_order(1.0, 4.0 * b * kce / V, 4.0 * b * A * A / (M * V), wc, 0.0)
                               : first_order(1.0, 4.0 * b * kce / V, wc);
  double scale = 0.0;
  const StateSpace rest = shared_sections(t, r, &scale);
  return series(series(first, rest), gain(-V / (4.0 * b) / (A * kq) * wc * scale));
}

double inverse_a(const TableParams& t) noexcept {
  return t.oil_volume_m3 / (4.0 * t.bulk_modulus_pa * t.flow_gain_m3_per_s);
}
double inverse_b(const TableParams& t) noexcept { return t.total_flow_pressure_coefficient() / t.flow_gain_m3_per_s; }

StateSpace inverse_basis(const TableParams& t, const InverseRealization& r) {
  const double wc = kTwoPi * r.cutoff_hz;
  // The shared sections, then one that splits into s / (s + w_c) and 1 / (s + w_c): a
  // single state, outputs [1 - w_c / (s + w_c); 1 / (s + w_c)], with L's last pole.
  double scale = 0.0;
  const StateSpace chain = shared_sections(t, r, &scale);
  const double k = scale * wc / t.piston_area_m2;
  StateSpace split;
  split.A = Eigen::MatrixXd::Constant(1, 1, -wc);
  split.B = Eigen::MatrixXd::Constant(1, 1, k);
  split.C.resize(2, 1);
  split.C << -wc, 1.0;
  split.D.resize(2, 1);
  split.D << k, 0.0;
  split.states = {{"split", ""}};
  split.inputs = {{"u", ""}};
  split.outputs = {{"sH", ""}, {"H", ""}};
  return series(chain, split);
}

StateSpace force_estimate(const TableParams& t, int i, const FfcParams& p) {
  // F_T from [a_m, p_m]: (1 - alpha) M_T a_m - (1 - gamma) A_p p_m (or - (1 - gamma) F_m).
  StateSpace force;
  force.A.resize(0, 0);
  force.B.resize(0, 2);
  force.C.resize(1, 0);
  force.D.resize(1, 2);
  const bool load_cell = p.force_signal == "force";
  force.D << (1.0 - p.acceleration_error) * t.mass_kg, -(1.0 - p.force_error) * (load_cell ? 1.0 : t.piston_area_m2);
  const std::string tn = "table" + std::to_string(i + 1);
  force.inputs = {{tn + ".measured_acceleration", "m/s^2"},
                  {tn + (load_cell ? ".measured_force" : ".measured_delta_p"), load_cell ? "N" : "Pa"}};
  force.outputs = {{tn + ".interaction_force", "N"}};
  return force;
}

StateSpace ffc_realization(const ModelParams& model, const FfcParams& p, int delay_samples, double fs) {
  const InverseRealization how = inverse_realization(p, delay_samples, fs);
  std::vector<StateSpace> per_table;
  for (int i = 0; i < model.n_tables(); ++i) {
    const TableParams& t = model.tables[static_cast<std::size_t>(i)];
    const StateSpace force = force_estimate(t, i, p);
    const std::string tn = "table" + std::to_string(i + 1);
    StateSpace chain = series(force, inverse_chain(t, how));
    for (auto& st : chain.states) st.name = tn + ".ffc." + st.name;
    chain.inputs = force.inputs;
    chain.outputs = {{tn + ".drive_correction", "1"}};
    per_table.push_back(std::move(chain));
  }
  return append(per_table);
}

ForceFeedbackCompensator::ForceFeedbackCompensator(const ModelParams& model, const FfcParams& p, double fs,
                                                   int delay_samples)
    : LtiCompensator(ffc_realization(model, p, delay_samples, fs), fs), p_(p) {}

void register_ffc(CompensatorRegistry& r) {
  r.add(needs_hydraulic_model(
      "its inverse uses the table's mass, piston area, oil column and valve",
      compensator_entry<FfcParams>(
      "ffc",
      "force feedback compensation (paper eqs. 12-15): the interaction force from the measured acceleration and "
      "delta-P or force, through an inverse of the valve-to-force path, fed back to the drive",
      FfcParams::table(), [](const FfcParams& p, const CompensatorContext& ctx) {
        return std::make_unique<ForceFeedbackCompensator>(*ctx.model, p, ctx.sample_rate_hz, ctx.delay_samples);
      })));
}

}  // namespace shakearray
