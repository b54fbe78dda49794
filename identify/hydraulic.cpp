#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <type_traits>

#include "shakearray/core/validate.hpp"
#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/fit_shared.hpp"

namespace shakearray::identify {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr std::size_t kAll = std::size(kHydraulicParameters);

enum P : std::size_t { kMass, kStiffness, kKce, kKq, kValveHz, kValveZeta, kSensorHz, kSensorZeta, kDelay };

// The fitted values in place among the fixed ones.
template <class T>
std::array<T, kAll> full(const T* fitted, const std::vector<int>& index, const std::array<double, kAll>& fixed) {
  std::array<T, kAll> v;
  for (std::size_t i = 0; i < kAll; ++i) v[i] = index[i] >= 0 ? fitted[index[i]] : T(fixed[i]);
  return v;
}

// States: v, p, x_v, x_v', a_s, a_s', p_s, p_s', x, x_s, x_s' (the last three only with a
// displacement output).
template <class T>
LinearModelT<T> hydraulic_state_space(const std::array<T, kAll>& q, double Ap, const std::vector<Role>& outputs) {
  const bool disp = std::find(outputs.begin(), outputs.end(), Role::kDisplacement) != outputs.end();
  const Eigen::Index n = disp ? 11 : 8;
  LinearModelT<T> m;
  m.A = MatrixT<T>::Zero(n, n);
  m.B = MatrixT<T>::Zero(n, 1);
  const T wv = T(kTwoPi) * q[kValveHz], ws = T(kTwoPi) * q[kSensorHz];
  const T apm = T(Ap) / q[kMass], k4 = T(4.0) * q[kStiffness];
  m.A(0, 1) = apm;
  m.A(1, 0) = -k4 * T(Ap);
  m.A(1, 1) = -k4 * q[kKce];
  m.A(1, 2) = k4 * q[kKq];
  m.A(2, 3) = T(1.0);
  m.A(3, 2) = -wv * wv;
  m.A(3, 3) = -T(2.0) * q[kValveZeta] * wv;
  m.B(3, 0) = wv * wv;
  auto sensor = [&](Eigen::Index s, Eigen::Index from, const T& gain) {
    m.A(s, s + 1) = T(1.0);
    m.A(s + 1, from) = ws * ws * gain;
    m.A(s + 1, s) = -ws * ws;
    m.A(s + 1, s + 1) = -T(2.0) * q[kSensorZeta] * ws;
  };
  sensor(4, 1, apm);     // a = (A_p / M) p
  sensor(6, 1, T(1.0));  // p
  if (disp) {
    m.A(8, 0) = T(1.0);
    sensor(9, 8, T(1.0));
  }
  m.C = MatrixT<T>::Zero(static_cast<Eigen::Index>(outputs.size()), n);
  m.D = MatrixT<T>::Zero(static_cast<Eigen::Index>(outputs.size()), 1);
  for (std::size_t j = 0; j < outputs.size(); ++j) {
    const auto r = static_cast<Eigen::Index>(j);
    switch (outputs[j]) {
      case Role::kAcceleration: m.C(r, 4) = T(1.0); break;
      case Role::kDeltaP: m.C(r, 6) = T(1.0); break;
      case Role::kForce: m.C(r, 6) = T(Ap); break;
      case Role::kDisplacement: m.C(r, 9) = T(1.0); break;
      default: break;
    }
  }
  return m;
}

// The measured output per unit drive at omega [rad/s].
template <class T>
Cx<T> frequency_response(const std::array<T, kAll>& q, double Ap, Role out, double omega) {
  const Cx<T> s(T(0.0), T(omega));
  const T c = T(1.0) / (T(4.0) * q[kStiffness]);
  const Cx<T> den = Cx<T>(c * q[kMass]) * s * s + Cx<T>(q[kKce] * q[kMass]) * s + Cx<T>(T(Ap * Ap));
  const Cx<T> p = Cx<T>(q[kKq] * q[kMass]) * s / den;  // delta p per spool opening
  Cx<T> y;
  switch (out) {
    case Role::kAcceleration: y = Cx<T>(T(Ap) / q[kMass]) * p; break;
    case Role::kDeltaP: y = p; break;
    case Role::kForce: y = Cx<T>(T(Ap)) * p; break;
    case Role::kDisplacement: y = Cx<T>(T(Ap) / q[kMass]) * p / (s * s); break;
    default: break;
  }
  const T wv = T(kTwoPi) * q[kValveHz], ws = T(kTwoPi) * q[kSensorHz];
  return y * second_order_lowpass(omega, wv, q[kValveZeta]) * second_order_lowpass(omega, ws, q[kSensorZeta]) *
         delay_factor(omega, q[kDelay]);
}

struct HydraulicModel {
  double Ap;
  std::vector<int> index;
  std::array<double, kAll> fixed;
  std::vector<Role> roles;
  template <class T>
  LinearModelT<T> state_space(const T* v) const {
    return hydraulic_state_space(full(v, index, fixed), Ap, roles);
  }
  template <class T>
  T delay(const T* v) const {
    return full(v, index, fixed)[kDelay];
  }
  template <class T>
  Cx<T> frf(const T* v, std::size_t j, double omega) const {
    return frequency_response(full(v, index, fixed), Ap, roles[j], omega);
  }
};

std::array<double, kAll> values_of(const TableParams& t, double delay) {
  return {t.mass_kg,
          t.bulk_modulus_pa / t.oil_volume_m3,
          t.total_flow_pressure_coefficient(),
          t.flow_gain_m3_per_s,
          t.valve.natural_frequency_hz,
          t.valve.damping_ratio,
          t.sensor.natural_frequency_hz,
          t.sensor.damping_ratio,
          delay};
}

}  // namespace

double hydraulic_parameter_value(const TableParams& t, const std::string& name, double delay_s) {
  const std::array<double, kAll> v = values_of(t, delay_s);
  for (std::size_t i = 0; i < kAll; ++i)
    if (name == kHydraulicParameters[i]) return v[i];
  return std::nan("");
}

namespace {

ParameterSpec spec_of(std::size_t i, double start) {
  static const char* units[kAll] = {"kg", "Pa/m^3", "m^5/(N s)", "m^3/s", "Hz", "1", "Hz", "1", "s"};
  ParameterSpec s;
  s.name = kHydraulicParameters[i];
  s.unit = units[i];
  if (i == kDelay) {
    s.log_scale = false;
    s.start = start;
    s.scale = 1e-3;
    s.lower = 0.0;
    s.upper = 0.05;
  } else if (i == kValveZeta || i == kSensorZeta) {
    s.start = start;
    s.lower = 0.02;
    s.upper = 5.0;
  } else {
    s.start = start;
    s.lower = start / 10.0;
    s.upper = start * 10.0;
  }
  return s;
}

}  // namespace

FitResult fit_hydraulic(const LabRecord& rec, const HydraulicSpec& spec) {
  const FitCommon& c = spec.common;
  spec.start.validate("identify: the starting table");
  FitResult result = begin_result("hydraulic", rec, c);
  const Signals sig = select_signals(rec, c, {Role::kDrive},
                                     {Role::kAcceleration, Role::kDeltaP, Role::kForce, Role::kDisplacement},
                                     "the hydraulic fit");
  HydraulicModel model;
  model.Ap = spec.start.piston_area_m2;
  model.fixed = values_of(spec.start, spec.delay_start_s);
  model.index.assign(kAll, -1);
  std::vector<ParameterSpec> specs;
  for (const std::string& name : spec.fit) {
    const auto* it = std::find_if(std::begin(kHydraulicParameters), std::end(kHydraulicParameters),
                                  [&](const char* p) { return name == p; });
    if (it == std::end(kHydraulicParameters)) {
      std::string known;
      for (const char* p : kHydraulicParameters) known += (known.empty() ? "" : ", ") + std::string(p);
      throw LabDataError("identify.fit: '" + name + "' is not a hydraulic parameter (known: " + known + ")");
    }
    const auto i = static_cast<std::size_t>(it - std::begin(kHydraulicParameters));
    if (model.index[i] >= 0) throw LabDataError("identify.fit names '" + name + "' twice");
    model.index[i] = static_cast<int>(specs.size());
    specs.push_back(spec_of(i, model.fixed[i]));
  }
  if (specs.empty()) throw LabDataError("identify.fit: no parameter to fit");
  // The band each requested parameter needs (at its starting value): the valve's and the
  // sensors' corners inside it, and the oil column's frequency for M_T, beta/V, K_ce.
  auto need = [&](std::size_t i, double f_hz, const std::string& what) {
    if (model.index[i] < 0) return;
    if (f_hz < c.band_lo_hz || f_hz > c.band_hi_hz)
      throw LabDataError("identify.band_hz [" + check::format_value(c.band_lo_hz) + ", " + check::format_value(c.band_hi_hz) +
                         "] Hz does not reach " + what + " (" + check::format_value(f_hz) + " Hz at the starting values), which " +
                         kHydraulicParameters[i] + " needs: widen the band (and its excitation) or drop it from identify.fit");
  };
  const double f_oil = spec.start.oil_column_frequency_rad_s() / kTwoPi;
  need(kValveHz, model.fixed[kValveHz], "the valve's corner");
  need(kValveZeta, model.fixed[kValveHz], "the valve's corner");
  need(kSensorHz, model.fixed[kSensorHz], "the sensors' corner");
  need(kSensorZeta, model.fixed[kSensorHz], "the sensors' corner");
  need(kMass, f_oil, "the oil column's frequency");
  need(kStiffness, f_oil, "the oil column's frequency");
  need(kKce, f_oil, "the oil column's frequency");
  for (const LabChannel* o : sig.outputs) model.roles.push_back(o->role);
  if (c.domain == Domain::kTime &&
      std::find(model.roles.begin(), model.roles.end(), Role::kDisplacement) != model.roles.end())
    result.warnings.push_back(
        "displacement in a time-domain output-error fit: the model integrates the drive, so a small error drifts; "
        "the frequency domain is safer for it");
  const MeasuredFrf frf = measured_frf(rec, c, sig);  // fitted in the frequency domain, compared in both
  const bool delayed = model.index[kDelay] >= 0 || model.fixed[kDelay] != 0.0;
  const ModelResiduals<HydraulicModel> in_frequency(&model, &sig, &frf, 1.0 / rec.fs_hz, c.hold, delayed);
  const ModelResiduals<HydraulicModel> in_time(&model, &sig, nullptr, 1.0 / rec.fs_hz, c.hold, delayed);
  SolveOutcome outcome = solve_in_domain(in_frequency, in_time, c.domain, specs, {}, c.solver,
                                         "the configured values ([table], [valve], [sensor])", &result);
  // The valve's and the sensors' poles multiply in every channel: a solution and its swap
  // fit equally. Keep the order of the starting values.
  const int iv = model.index[kValveHz], is = model.index[kSensorHz];
  if (iv >= 0 && is >= 0) {
    const bool started_below = model.fixed[kValveHz] < model.fixed[kSensorHz];
    auto& P = outcome.parameters;
    auto& V = outcome.values;
    const int zv = model.index[kValveZeta], zs = model.index[kSensorZeta];
    // A swap is the same model only if the damping ratios go with it (both fitted, or both
    // fixed at one value).
    const bool swappable = (zv >= 0 && zs >= 0) || (zv < 0 && zs < 0 && model.fixed[kValveZeta] == model.fixed[kSensorZeta]);
    if (swappable && (V[static_cast<std::size_t>(iv)] < V[static_cast<std::size_t>(is)]) != started_below) {
      auto swap_values = [&](int a, int b) {
        std::swap(V[static_cast<std::size_t>(a)], V[static_cast<std::size_t>(b)]);
        std::swap(P[static_cast<std::size_t>(a)].value, P[static_cast<std::size_t>(b)].value);
        std::swap(P[static_cast<std::size_t>(a)].std, P[static_cast<std::size_t>(b)].std);
      };
      swap_values(iv, is);
      if (zv >= 0 && zs >= 0) swap_values(zv, zs);
    }
    result.warnings.push_back(std::string("the valve's and the sensors' dynamics are interchangeable in these data; they are "
                                          "reported in the order of their starting values (valve ") +
                              (started_below ? "below" : "above") + " sensor)");
  }
  in_time.compare_fitted(outcome.values, frf, &result);
  finish(outcome, &result);

  std::array<double, kAll> q = full(outcome.values.data(), model.index, model.fixed);
  TableParams t = spec.start;
  t.mass_kg = q[kMass];
  t.bulk_modulus_pa = q[kStiffness] * t.oil_volume_m3;
  t.flow_pressure_coefficient_m5_per_n_s = q[kKce] - t.leakage_coefficient_m5_per_n_s;
  if (t.flow_pressure_coefficient_m5_per_n_s <= 0.0) {
    t.flow_pressure_coefficient_m5_per_n_s = q[kKce];
    t.leakage_coefficient_m5_per_n_s = 0.0;
    result.warnings.push_back("the fitted K_ce is below the configured leakage C_c: fit.toml sets C_c = 0 and K_c = K_ce");
  }
  t.flow_gain_m3_per_s = q[kKq];
  t.valve = {q[kValveHz], q[kValveZeta]};
  t.sensor = {q[kSensorHz], q[kSensorZeta]};
  result.table = t;
  return result;
}

}  // namespace shakearray::identify
