#include <algorithm>
#include <cmath>
#include <numbers>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/fit_shared.hpp"

namespace shakearray::identify {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Values: per mode m, f_m [Hz] and zeta_m at 2m, 2m+1; then the residues r_jm at
// 2M + m * P + j.
struct ModalModel {
  int modes = 1;
  std::size_t outputs = 1;
  [[nodiscard]] std::size_t residue(int m, std::size_t j) const {
    return 2 * static_cast<std::size_t>(modes) + static_cast<std::size_t>(m) * outputs + j;
  }
  // States per mode: x_m, x_m' with x_m'' = a_b - 2 z w x_m' - w^2 x_m; then
  // a_j = a_b - sum_m r_jm x_m''.
  template <class T>
  LinearModelT<T> state_space(const T* v) const {
    const Eigen::Index n = 2 * modes;
    LinearModelT<T> s;
    s.A = MatrixT<T>::Zero(n, n);
    s.B = MatrixT<T>::Zero(n, 1);
    s.C = MatrixT<T>::Zero(static_cast<Eigen::Index>(outputs), n);
    s.D = MatrixT<T>::Ones(static_cast<Eigen::Index>(outputs), 1);
    for (int m = 0; m < modes; ++m) {
      const T w = T(kTwoPi) * v[2 * m], z = v[2 * m + 1];
      const Eigen::Index i = 2 * m;
      s.A(i, i + 1) = T(1.0);
      s.A(i + 1, i) = -w * w;
      s.A(i + 1, i + 1) = -T(2.0) * z * w;
      s.B(i + 1, 0) = T(1.0);
      for (std::size_t j = 0; j < outputs; ++j) {
        const T r = v[residue(m, j)];
        const auto row = static_cast<Eigen::Index>(j);
        s.C(row, i) += r * w * w;
        s.C(row, i + 1) += r * T(2.0) * z * w;
        s.D(row, 0) -= r;
      }
    }
    return s;
  }
  template <class T>
  T delay(const T*) const {
    return T(0.0);
  }
  template <class T>
  Cx<T> frf(const T* v, std::size_t j, double omega) const {
    Cx<T> h(T(1.0));
    const Cx<T> s2(T(-omega * omega));
    for (int m = 0; m < modes; ++m) {
      const T w = T(kTwoPi) * v[2 * m], z = v[2 * m + 1];
      const Cx<T> den(w * w - T(omega * omega), T(2.0) * z * w * T(omega));
      h = h - Cx<T>(v[residue(m, j)]) * s2 / den;
    }
    return h;
  }
};

// The highest local maxima of sum_j |H_j - 1|, at most `count`, at least a third-octave apart.
std::vector<std::size_t> pick_peaks(const MeasuredFrf& frf, int count) {
  const std::size_t K = frf.f_hz.size();
  std::vector<double> s(K, 0.0);
  for (const auto& h : frf.h)
    for (std::size_t k = 0; k < K; ++k) s[k] += std::abs(h[k] - 1.0);
  // A light smoothing (3 bins) so that noise does not make peaks.
  std::vector<double> sm(K);
  for (std::size_t k = 0; k < K; ++k) sm[k] = (s[k > 0 ? k - 1 : k] + s[k] + s[k + 1 < K ? k + 1 : k]) / 3.0;
  std::vector<std::size_t> maxima;
  for (std::size_t k = 1; k + 1 < K; ++k)
    if (sm[k] >= sm[k - 1] && sm[k] > sm[k + 1]) maxima.push_back(k);
  std::sort(maxima.begin(), maxima.end(), [&](std::size_t a, std::size_t b) { return sm[a] > sm[b]; });
  std::vector<std::size_t> chosen;
  for (std::size_t k : maxima) {
    if (static_cast<int>(chosen.size()) == count) break;
    const bool apart = std::all_of(chosen.begin(), chosen.end(), [&](std::size_t c) {
      return std::abs(std::log2(frf.f_hz[k] / frf.f_hz[c])) > 1.0 / 3.0;
    });
    if (apart) chosen.push_back(k);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace

FitResult fit_modal(const LabRecord& rec, const ModalSpec& spec) {
  const FitCommon& c = spec.common;
  if (spec.modes < 1 || spec.modes > 20) throw LabDataError("identify.modes = " + std::to_string(spec.modes) + " must be 1 to 20");
  FitResult result = begin_result("specimen_modal", rec, c);
  const Signals sig = select_signals(rec, c, {Role::kAcceleration, Role::kReference}, {Role::kAcceleration},
                                     "the specimen's modal fit");
  const MeasuredFrf frf = measured_frf(rec, c, sig);
  ModalModel model;
  model.modes = spec.modes;
  model.outputs = sig.outputs.size();

  std::vector<std::size_t> peaks = pick_peaks(frf, spec.modes);
  if (static_cast<int>(peaks.size()) < spec.modes)
    result.warnings.push_back("the FRF shows " + std::to_string(peaks.size()) + " peaks for " + std::to_string(spec.modes) +
                              " modes asked: the others start spread over the band");
  std::vector<ParameterSpec> specs(model.residue(0, 0) + static_cast<std::size_t>(spec.modes) * model.outputs);
  std::vector<double> base(specs.size());
  const double ts = 1.0 / rec.fs_hz;
  for (int m = 0; m < spec.modes; ++m) {
    double f0;
    if (m < static_cast<int>(peaks.size())) {
      f0 = frf.f_hz[peaks[static_cast<std::size_t>(m)]];
    } else {
      const double u = (m + 1.0) / (spec.modes + 1.0);
      f0 = c.band_lo_hz * std::pow(c.band_hi_hz / c.band_lo_hz, u);
    }
    const double z0 = 0.02;
    ParameterSpec& fs = specs[static_cast<std::size_t>(2 * m)];
    fs = {"mode" + std::to_string(m + 1) + ".frequency_hz", "Hz", f0, c.band_lo_hz / 2.0, c.band_hi_hz * 2.0, true, 1.0};
    specs[static_cast<std::size_t>(2 * m + 1)] = {"mode" + std::to_string(m + 1) + ".damping_ratio", "1", z0, 1e-4, 0.9, true, 1.0};
    base[static_cast<std::size_t>(2 * m)] = f0;
    base[static_cast<std::size_t>(2 * m + 1)] = z0;
    // At resonance H_j - 1 ~ -j r / (2 zeta).
    std::size_t k0 = 0;
    for (std::size_t k = 0; k < frf.f_hz.size(); ++k)
      if (std::abs(frf.f_hz[k] - f0) < std::abs(frf.f_hz[k0] - f0)) k0 = k;
    for (std::size_t j = 0; j < model.outputs; ++j) {
      const double r0 = -2.0 * z0 * (frf.h[j][k0] - 1.0).imag();
      ParameterSpec& rs = specs[model.residue(m, j)];
      rs = {"mode" + std::to_string(m + 1) + ".residue." + sig.outputs[j]->name, "1", r0, -50.0, 50.0, false,
            std::max(0.05, std::abs(r0))};
      base[model.residue(m, j)] = r0;
    }
  }
  // Starts: the peaks, and the peaks shifted by -5 % and +5 %.
  std::vector<std::vector<double>> starts;
  for (double shift : {1.0, 0.95, 1.05}) {
    std::vector<double> s = base;
    for (int m = 0; m < spec.modes; ++m) s[static_cast<std::size_t>(2 * m)] *= shift;
    starts.push_back(s);
  }
  const ModelResiduals<ModalModel> in_frequency(&model, &sig, &frf, ts, c.hold, false);
  const ModelResiduals<ModalModel> in_time(&model, &sig, nullptr, ts, c.hold, false);
  const SolveOutcome outcome = solve_in_domain(in_frequency, in_time, c.domain, specs, starts, c.solver,
                                               "peak-picked modes, as picked and shifted by -5 % and +5 %", &result);
  in_time.compare_fitted(outcome.values, frf, &result);
  finish(outcome, &result);

  for (int m = 0; m < spec.modes; ++m) {
    Mode mode;
    const FitParameter& f = outcome.parameters[static_cast<std::size_t>(2 * m)];
    const FitParameter& z = outcome.parameters[static_cast<std::size_t>(2 * m + 1)];
    mode.frequency_hz = f.value;
    mode.frequency_hz_std = f.std;
    mode.damping_ratio = z.value;
    mode.damping_ratio_std = z.std;
    mode.identifiable = f.identifiable && z.identifiable;
    for (std::size_t j = 0; j < model.outputs; ++j) mode.residues.push_back(outcome.values[model.residue(m, j)]);
    result.modes.push_back(mode);
  }
  std::sort(result.modes.begin(), result.modes.end(),
            [](const Mode& a, const Mode& b) { return a.frequency_hz < b.frequency_hz; });
  return result;
}

}  // namespace shakearray::identify
