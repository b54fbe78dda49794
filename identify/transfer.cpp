#include <algorithm>
#include <cmath>
#include <numbers>

#include "shakearray/identify/identify.hpp"
#include "shakearray/identify/fit_shared.hpp"

namespace shakearray::identify {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Values: K, then per complex pair (f [Hz], zeta), then the real pole's f [Hz] if the
// count is odd, then tau [s].
struct TransferModel {
  int poles = 2;
  [[nodiscard]] int pairs() const { return poles / 2; }
  [[nodiscard]] bool real_pole() const { return poles % 2 == 1; }
  [[nodiscard]] std::size_t tau_index() const { return 1 + 2 * static_cast<std::size_t>(pairs()) + (real_pole() ? 1 : 0); }

  // Sections in cascade: each pair z'' = w^2 (in - z) - 2 zeta w z', a real pole
  // z' = w (in - z); the output is K times the last section's z.
  template <class T>
  LinearModelT<T> state_space(const T* v) const {
    const Eigen::Index n = 2 * pairs() + (real_pole() ? 1 : 0);
    LinearModelT<T> s;
    s.A = MatrixT<T>::Zero(n, n);
    s.B = MatrixT<T>::Zero(n, 1);
    s.C = MatrixT<T>::Zero(1, n);
    s.D = MatrixT<T>::Zero(1, 1);
    Eigen::Index in = -1;  // the state feeding the next section (-1: the input)
    for (int p = 0; p < pairs(); ++p) {
      const T w = T(kTwoPi) * v[1 + 2 * p], z = v[2 + 2 * p];
      const Eigen::Index i = 2 * p;
      s.A(i, i + 1) = T(1.0);
      s.A(i + 1, i) = -w * w;
      s.A(i + 1, i + 1) = -T(2.0) * z * w;
      if (in < 0)
        s.B(i + 1, 0) = w * w;
      else
        s.A(i + 1, in) = w * w;
      in = i;
    }
    if (real_pole()) {
      const T w = T(kTwoPi) * v[1 + 2 * pairs()];
      const Eigen::Index i = n - 1;
      s.A(i, i) = -w;
      if (in < 0)
        s.B(i, 0) = w;
      else
        s.A(i, in) = w;
      in = i;
    }
    if (in < 0)
      s.D(0, 0) = v[0];
    else
      s.C(0, in) = v[0];
    return s;
  }
  template <class T>
  T delay(const T* v) const {
    return v[tau_index()];
  }
  template <class T>
  Cx<T> frf(const T* v, std::size_t, double omega) const {
    Cx<T> h(v[0]);
    for (int p = 0; p < pairs(); ++p) h = h * second_order_lowpass(omega, T(kTwoPi) * v[1 + 2 * p], v[2 + 2 * p]);
    if (real_pole()) {
      const T w = T(kTwoPi) * v[1 + 2 * pairs()];
      h = h * (Cx<T>(w) / Cx<T>(w, T(omega)));
    }
    return h * delay_factor(omega, delay(v));
  }
};

}  // namespace

FitResult fit_transfer(const LabRecord& rec, const TransferSpec& spec) {
  const FitCommon& c = spec.common;
  if (spec.poles < 0 || spec.poles > 8) throw LabDataError("identify.poles = " + std::to_string(spec.poles) + " must be 0 to 8");
  if (c.outputs.size() != 1) throw LabDataError("identify.outputs: the transfer fit takes exactly one output");
  if (!(spec.max_delay_s > 0.0 && spec.max_delay_s <= 1.0))
    throw LabDataError("identify.max_delay_s must be in (0, 1] s");
  FitResult result = begin_result("transfer", rec, c);
  const Signals sig = select_signals(rec, c, {}, {}, "the transfer fit");
  result.input_unit = si_unit(sig.input->quantity);
  const MeasuredFrf frf = measured_frf(rec, c, sig);
  TransferModel model;
  model.poles = spec.poles;
  const double ts = 1.0 / rec.fs_hz;

  // The gain from the lowest bins; the corner from where |H1| falls 3 dB below it.
  const std::vector<std::complex<double>>& h = frf.h[0];
  std::complex<double> low = 0.0;
  const std::size_t nlow = std::min<std::size_t>(3, h.size());
  for (std::size_t k = 0; k < nlow; ++k) low += h[k] / hold_response(kTwoPi * frf.f_hz[k], ts, c.hold);
  low /= static_cast<double>(nlow);
  const double k0 = low.real() != 0.0 ? low.real() : std::abs(low);
  double f3 = std::sqrt(c.band_lo_hz * c.band_hi_hz);
  for (std::size_t k = 0; k < h.size(); ++k)
    if (std::abs(h[k]) < std::abs(k0) / std::sqrt(2.0)) {
      f3 = frf.f_hz[k];
      break;
    }
  std::vector<ParameterSpec> specs;
  specs.push_back({"gain", "", k0, -1e3 * std::abs(k0), 1e3 * std::abs(k0), false, std::max(std::abs(k0), 1e-30)});
  for (int p = 0; p < model.pairs(); ++p) {
    specs.push_back({"pole_pair" + std::to_string(p + 1) + ".frequency_hz", "Hz", f3, c.band_lo_hz / 10.0,
                     c.band_hi_hz * 10.0, true, 1.0});
    specs.push_back({"pole_pair" + std::to_string(p + 1) + ".damping_ratio", "1", 0.7, 1e-3, 5.0, true, 1.0});
  }
  if (model.real_pole())
    specs.push_back({"real_pole.frequency_hz", "Hz", f3, c.band_lo_hz / 10.0, c.band_hi_hz * 10.0, true, 1.0});
  specs.push_back({"delay_s", "s", 0.0, 0.0, spec.max_delay_s, false, std::max(ts, 1e-4)});

  // Starts: the corner at 0.5, 1 and 2 times the -3 dB point, each with delays 0, a tenth
  // and a half of the largest allowed.
  std::vector<std::vector<double>> starts;
  for (double fm : {1.0, 0.5, 2.0})
    for (double tm : {0.0, 0.1, 0.5}) {
      std::vector<double> s;
      for (const ParameterSpec& p : specs) s.push_back(p.start);
      for (std::size_t i = 1; i + 1 < s.size(); ++i)
        if (specs[i].unit == "Hz") s[i] = std::clamp(f3 * fm, specs[i].lower * 1.01, specs[i].upper / 1.01);
      s.back() = tm * spec.max_delay_s;
      starts.push_back(s);
    }
  // In the time domain, the output error from the frequency-domain fit: H1 of a record
  // whose excitation sweeps (a chirp) is biased where a segment sees few of its cycles,
  // which the output error is not.
  const ModelResiduals<TransferModel> in_frequency(&model, &sig, &frf, ts, c.hold, true);
  const ModelResiduals<TransferModel> in_time(&model, &sig, nullptr, ts, c.hold, true);
  const SolveOutcome outcome =
      solve_in_domain(in_frequency, in_time, c.domain, specs, starts, c.solver,
                      "nine starts: the corner at 0.5, 1 and 2 times the -3 dB point of |H1|, each with three delays", &result);
  in_frequency.compare_fitted(outcome.values, frf, &result);
  finish(outcome, &result);

  TransferSummary t;
  t.gain = outcome.values[0];
  t.gain_std = outcome.parameters[0].std;
  for (int p = 0; p < model.pairs(); ++p)
    t.poles.push_back({outcome.values[static_cast<std::size_t>(1 + 2 * p)], outcome.values[static_cast<std::size_t>(2 + 2 * p)]});
  if (model.real_pole()) t.poles.push_back({outcome.values[static_cast<std::size_t>(1 + 2 * model.pairs())], 1.0});
  std::sort(t.poles.begin(), t.poles.end(), [](const auto& a, const auto& b) { return a.frequency_hz < b.frequency_hz; });
  t.delay_s = outcome.values.back();
  t.delay_s_std = outcome.parameters.back().std;
  // The -3 dB bandwidth of |G| / |K|: scanned on a log grid, then bisected.
  auto mag = [&](double f) { return std::abs(model.frf(outcome.values.data(), 0, kTwoPi * f).value() / t.gain); };
  const double target = 1.0 / std::sqrt(2.0);
  double prev = c.band_lo_hz / 100.0;
  if (model.poles > 0)
    for (double f = prev; f < c.band_hi_hz * 1e4; f *= 1.01) {
      if (mag(f) < target) {
        double a = prev, b = f;
        for (int i = 0; i < 60; ++i) {
          const double m = std::sqrt(a * b);
          (mag(m) < target ? b : a) = m;
        }
        t.bandwidth_hz = std::sqrt(a * b);
        break;
      }
      prev = f;
    }
  result.transfer = t;
  return result;
}

}  // namespace shakearray::identify
