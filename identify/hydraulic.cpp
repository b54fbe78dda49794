#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <type_traits>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/support.hpp"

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
LinearModelT<T> state_space(const std::array<T, kAll>& q, double Ap, const std::vector<Role>& outputs) {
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

struct Problem {
  const Signals* sig;
  const MeasuredFrf* frf;  // frequency domain; else time
  double Ap, ts;
  Hold hold;
  std::vector<int> index;
  std::array<double, kAll> fixed;
  std::vector<Role> roles;
  std::vector<double> rms;  // per output, time-domain normalization
  // Buffers kept across evaluations (one residual block: Ceres evaluates it on one thread).
  mutable std::vector<double> y_value;
  mutable std::vector<ceres::Jet<double, 8>> y_jet;
  template <class T>
  std::vector<T>& buffer() const {
    if constexpr (std::is_same_v<T, double>)
      return y_value;
    else
      return y_jet;
  }

  [[nodiscard]] std::size_t count() const {
    return frf ? 2 * frf->f_hz.size() * roles.size() : sig->input->si.size() * roles.size();
  }
  template <class T>
  bool operator()(const T* fitted, T* r) const {
    const std::array<T, kAll> q = full(fitted, index, fixed);
    if (frf) {
      std::size_t i = 0;
      for (std::size_t j = 0; j < roles.size(); ++j)
        for (std::size_t k = 0; k < frf->f_hz.size(); ++k) {
          const std::complex<double> h = frf->h[j][k];
          const std::complex<double> hm = h / hold_response(kTwoPi * frf->f_hz[k], ts, hold);
          const Cx<T> ratio = frequency_response(q, Ap, roles[j], kTwoPi * frf->f_hz[k]) / Cx<T>(T(hm.real()), T(hm.imag()));
          const double w = 1.0 / frf->sigma[j][k];
          r[i++] = (ratio.re - T(1.0)) * T(w);
          r[i++] = ratio.im * T(w);
        }
      return true;
    }
    const DiscreteModelT<T> d = discretize(state_space(q, Ap, roles), ts, hold);
    std::vector<T>& y = buffer<T>();
    if (index[kDelay] >= 0 || fixed[kDelay] != 0.0)
      simulate(d, delayed_input(sig->input->si, ts, q[kDelay]), &y);
    else
      simulate(d, sig->input->si, &y);
    const std::size_t N = sig->input->si.size();
    for (std::size_t j = 0; j < roles.size(); ++j) {
      const std::vector<double>& meas = sig->outputs[j]->si;
      const T w = T(1.0 / rms[j]);
      for (std::size_t k = 0; k < N; ++k) r[j * N + k] = (y[j * N + k] - T(meas[k])) * w;
    }
    return true;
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
  Problem prob;
  prob.sig = &sig;
  prob.Ap = spec.start.piston_area_m2;
  prob.ts = 1.0 / rec.fs_hz;
  prob.hold = c.hold;
  prob.fixed = values_of(spec.start, spec.delay_start_s);
  prob.index.assign(kAll, -1);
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
    if (prob.index[i] >= 0) throw LabDataError("identify.fit names '" + name + "' twice");
    prob.index[i] = static_cast<int>(specs.size());
    specs.push_back(spec_of(i, prob.fixed[i]));
  }
  if (specs.empty()) throw LabDataError("identify.fit: no parameter to fit");
  for (const LabChannel* o : sig.outputs) {
    prob.roles.push_back(o->role);
    const double ss = std::inner_product(o->si.begin(), o->si.end(), o->si.begin(), 0.0);
    prob.rms.push_back(std::sqrt(ss / static_cast<double>(o->si.size())));
  }
  if (c.domain == Domain::kTime &&
      std::find(prob.roles.begin(), prob.roles.end(), Role::kDisplacement) != prob.roles.end())
    result.warnings.push_back(
        "displacement in a time-domain output-error fit: the model integrates the drive, so a small error drifts; "
        "the frequency domain is safer for it");

  MeasuredFrf frf;
  const bool freq = c.domain == Domain::kFrequency;
  frf = measured_frf(rec, c);  // for the comparison in both domains
  prob.frf = freq ? &frf : nullptr;
  const SolveOutcome outcome = solve(prob, specs, {}, c.solver);

  // The comparison: the fitted model simulated on the record and its FRF.
  std::array<double, kAll> q = prob.fixed;
  for (std::size_t i = 0; i < kAll; ++i)
    if (prob.index[i] >= 0) q[i] = outcome.values[static_cast<std::size_t>(prob.index[i])];
  const DiscreteModelT<double> d = discretize(state_space(q, prob.Ap, prob.roles), prob.ts, c.hold);
  std::vector<double> y;
  simulate(d, q[kDelay] != 0.0 ? delayed_input(sig.input->si, prob.ts, q[kDelay]) : sig.input->si, &y);
  std::vector<std::vector<double>> yhat(prob.roles.size());
  for (std::size_t j = 0; j < prob.roles.size(); ++j)
    yhat[j].assign(y.begin() + static_cast<long>(j * rec.samples), y.begin() + static_cast<long>((j + 1) * rec.samples));
  compare(sig, &frf, yhat,
          [&](std::size_t j, double f) {
            return frequency_response(q, prob.Ap, prob.roles[j], kTwoPi * f).value() * hold_response(kTwoPi * f, prob.ts, c.hold);
          }, &result);
  finish(outcome, &result);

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
