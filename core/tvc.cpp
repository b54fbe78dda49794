#include "shakearray/core/tvc.hpp"

#include <numbers>

#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
std::string table_name(int i) { return "table" + std::to_string(i + 1); }
}  // namespace

StateSpace reference_generator(int n_tables) {
  const Eigen::Index N = n_tables;
  StateSpace s;
  s.A = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  s.B = Eigen::MatrixXd::Zero(2 * N, N);
  s.C = Eigen::MatrixXd::Zero(3 * N, 2 * N);
  s.D = Eigen::MatrixXd::Zero(3 * N, N);
  for (Eigen::Index i = 0; i < N; ++i) {
    const Eigen::Index v = 2 * i, d = 2 * i + 1;
    s.B(v, i) = 1.0;      // v_r' = u
    s.A(d, v) = 1.0;      // d_r' = v_r
    s.D(3 * i, i) = 1.0;  // a_r = u
    s.C(3 * i + 1, v) = 1.0;
    s.C(3 * i + 2, d) = 1.0;
    const std::string tn = table_name(static_cast<int>(i));
    s.inputs.push_back({tn + ".reference_acceleration", "m/s^2"});
    s.states.push_back({tn + ".reference_velocity", "m/s"});
    s.states.push_back({tn + ".reference_displacement", "m"});
    s.outputs.push_back({tn + ".reference_acceleration", "m/s^2"});
    s.outputs.push_back({tn + ".reference_velocity", "m/s"});
    s.outputs.push_back({tn + ".reference_displacement", "m"});
  }
  s.check_dimensions();
  return s;
}

std::array<Eigen::MatrixXd, 3> reference_generator_coefficients(int n_tables) {
  std::array<Eigen::MatrixXd, 3> W;
  for (int k = 0; k < 3; ++k) {
    W[k] = Eigen::MatrixXd::Zero(3 * n_tables, n_tables);
    for (Eigen::Index j = 0; j < n_tables; ++j) W[k](3 * j + k, j) = 1.0;
  }
  return W;
}

Eigen::MatrixXcd reference_generator_response(int n_tables, double f_hz) {
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f_hz);
  const auto W = reference_generator_coefficients(n_tables);
  return W[0].cast<std::complex<double>>() + W[1].cast<std::complex<double>>() / s +
         W[2].cast<std::complex<double>>() / (s * s);
}

StateSpace tvc_feedback(int n_tables, const TvcGains& g) {
  const Eigen::Index N = n_tables;
  StateSpace s;
  s.A.resize(0, 0);
  s.B.resize(0, 6 * N);
  s.C.resize(N, 0);
  s.D = Eigen::MatrixXd::Zero(N, 6 * N);
  for (Eigen::Index i = 0; i < N; ++i) {
    s.D(i, 3 * i) = g.ka_ref_s2_per_m;
    s.D(i, 3 * i + 1) = g.kv_ref_s_per_m;
    s.D(i, 3 * i + 2) = g.kd_ref_per_m;
    s.D(i, 3 * N + 3 * i) = -g.kd_fb_per_m;         // x_m
    s.D(i, 3 * N + 3 * i + 1) = -g.kv_fb_s_per_m;   // v_m
    s.D(i, 3 * N + 3 * i + 2) = -g.ka_fb_s2_per_m;  // a_m
  }
  for (Eigen::Index i = 0; i < N; ++i) {
    const std::string tn = table_name(static_cast<int>(i));
    s.inputs.push_back({tn + ".reference_acceleration", "m/s^2"});
    s.inputs.push_back({tn + ".reference_velocity", "m/s"});
    s.inputs.push_back({tn + ".reference_displacement", "m"});
  }
  for (Eigen::Index i = 0; i < N; ++i) {
    const std::string tn = table_name(static_cast<int>(i));
    s.inputs.push_back({tn + ".measured_displacement", "m"});
    s.inputs.push_back({tn + ".measured_velocity", "m/s"});
    s.inputs.push_back({tn + ".measured_acceleration", "m/s^2"});
  }
  for (Eigen::Index i = 0; i < N; ++i) s.outputs.push_back({table_name(static_cast<int>(i)) + ".valve_drive", "1"});
  s.check_dimensions();
  return s;
}

const ParamTable<TvcDesignTargets>& TvcDesignTargets::table() {
  using P = TvcDesignTargets;
  static const ParamTable<P> t{
      number("displacement_pole_hz", &P::displacement_pole_hz, "Hz", Range::above(0.0), "real pole at -2 pi f_d"),
      number("pair_frequency_hz", &P::pair_frequency_hz, "Hz", Range::above(0.0), "the complex pair's w_c / 2 pi"),
      number("pair_damping_ratio", &P::pair_damping_ratio, "1", Range::half_open(1e-6, 1.0),
             "the complex pair's damping ratio"),
  };
  return t;
}

void TvcDesignTargets::validate() const { check_params(table(), *this, "tvc.design"); }

namespace {
using cd = std::complex<double>;

// chi(s) = open(s) + fb * (ka s^2 + kv s + kd)
cd open_part(const TableParams& t, cd s) {
  const double wv = kTwoPi * t.valve.natural_frequency_hz, zv = t.valve.damping_ratio;
  const double ws = kTwoPi * t.sensor.natural_frequency_hz, zs = t.sensor.damping_ratio;
  const double a2 = t.piston_area_m2 * t.piston_area_m2;
  const cd dv = s * s + 2.0 * zv * wv * s + wv * wv;
  const cd ds = s * s + 2.0 * zs * ws * s + ws * ws;
  const cd hyd = t.oil_volume_m3 * t.mass_kg / (4.0 * t.bulk_modulus_pa * a2) * s * s * s +
                 t.total_flow_pressure_coefficient() * t.mass_kg / a2 * s * s + s;
  return dv * ds * hyd;
}
double feedback_factor(const TableParams& t) {
  const double wv = kTwoPi * t.valve.natural_frequency_hz, ws = kTwoPi * t.sensor.natural_frequency_hz;
  return t.flow_gain_m3_per_s / t.piston_area_m2 * wv * wv * ws * ws;
}
}  // namespace

cd tvc_characteristic(const TableParams& t, const TvcGains& g, cd s) {
  return open_part(t, s) + feedback_factor(t) * (g.ka_fb_s2_per_m * s * s + g.kv_fb_s_per_m * s + g.kd_fb_per_m);
}

TvcGains design_tvc(const TableParams& t, const TvcDesignTargets& targets) {
  targets.validate();
  const double wc = kTwoPi * targets.pair_frequency_hz, zc = targets.pair_damping_ratio;
  const cd lam_pair(-zc * wc, wc * std::sqrt(1.0 - zc * zc));
  const double lam_real = -kTwoPi * targets.displacement_pole_hz;
  const double k = feedback_factor(t);
  // Rows: Re and Im of chi(lambda_pair) = 0, and chi(lambda_real) = 0; unknowns (ka, kv, kd).
  Eigen::Matrix3d M;
  Eigen::Vector3d rhs;
  const cd l2 = lam_pair * lam_pair;
  M << k * l2.real(), k * lam_pair.real(), k, k * l2.imag(), k * lam_pair.imag(), 0.0, k * lam_real * lam_real,
      k * lam_real, k;
  const cd o = open_part(t, lam_pair);
  rhs << -o.real(), -o.imag(), -open_part(t, lam_real).real();
  const Eigen::Vector3d x = M.fullPivLu().solve(rhs);
  TvcGains g;
  g.ka_fb_s2_per_m = x(0);
  g.kv_fb_s_per_m = x(1);
  g.kd_fb_per_m = x(2);
  g.kd_ref_per_m = g.kd_fb_per_m;
  g.kv_ref_s_per_m = g.kv_fb_s_per_m + t.piston_area_m2 / t.flow_gain_m3_per_s;
  g.ka_ref_s2_per_m =
      g.ka_fb_s2_per_m + t.total_flow_pressure_coefficient() * t.mass_kg / (t.piston_area_m2 * t.flow_gain_m3_per_s);
  return g;
}

}  // namespace shakearray
