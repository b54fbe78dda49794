#pragma once
// Internal to identify/ (not installed).
// Pieces the three fits share (support.cpp): the measured FRFs in the band, their
// weights, the comparison of measured and model, and the warnings of an outcome.

#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <type_traits>
#include <string>
#include <vector>

#include "shakearray/identify/identify.hpp"

namespace shakearray::identify {

/// H1 from the input to each output, the bins inside the band only.
struct MeasuredFrf {
  std::vector<double> f_hz;
  std::vector<std::vector<std::complex<double>>> h;  // [output][bin]
  std::vector<std::vector<double>> coherence, sigma;  // sigma: relative std of H1, per bin
  int segments = 0;
};

struct Signals;

/// H1 from the selected input (projected, for a closed loop) to each output. Throws
/// LabDataError when the record is too short for one segment, or the band holds fewer
/// than 4 bins.
[[nodiscard]] MeasuredFrf measured_frf(const LabRecord& rec, const FitCommon& c, const Signals& s);

/// The record's input and outputs, checked: present, of an allowed role, excited over the
/// band ("why" names the fit for the messages).
struct Signals {
  const LabChannel* input = nullptr;
  std::vector<const LabChannel*> outputs;
  std::shared_ptr<const LabChannel> projected;  // the input projected onto FitCommon::reference, when given
};
[[nodiscard]] Signals select_signals(const LabRecord& rec, const FitCommon& c, const std::vector<Role>& input_roles,
                                     const std::vector<Role>& output_roles, const std::string& why);

/// Fills result.outputs from the time-domain simulation `yhat` ([output][sample]) and the
/// model FRF `h_model(output, f_hz)`.
void compare(const Signals& s, const MeasuredFrf* frf, const std::vector<std::vector<double>>& yhat,
             const std::function<std::complex<double>(std::size_t, double)>& h_model, FitResult* result);

/// Copies the outcome and adds its warnings (not converged, not identifiable, a poor fit,
/// residuals that are not white).
void finish(const SolveOutcome& outcome, FitResult* result);

/// The common fields of a result.
[[nodiscard]] FitResult begin_result(const std::string& kind, const LabRecord& rec, const FitCommon& c);

}  // namespace shakearray::identify

namespace shakearray::identify {

/// Residuals of a model fitted in the time domain (output error, normalized per output by
/// its RMS) or in the frequency domain (model / H1 - 1 over the bin's relative standard
/// deviation, real and imaginary parts). `Model` has
///   template <class T> LinearModelT<T> state_space(const T* values) const;
///   template <class T> T delay(const T* values) const;            // [s], 0 if none
///   template <class T> Cx<T> frf(const T* values, std::size_t output, double omega) const;
/// The hold's response (zoh: the input is a staircase) multiplies the model's FRF.
template <class Model>
struct ModelResiduals {
  const Model* model;
  const Signals* sig;
  const MeasuredFrf* frf;  // frequency domain; null: time domain
  double ts;
  Hold hold;
  bool has_delay = false;
  std::vector<double> rms;
  // Kept across evaluations (one residual block: Ceres evaluates it on one thread).
  mutable std::vector<double> y_value;
  mutable std::vector<ceres::Jet<double, 8>> y_jet;

  ModelResiduals(const Model* m, const Signals* s, const MeasuredFrf* f, double ts_s, Hold h, bool delay)
      : model(m), sig(s), frf(f), ts(ts_s), hold(h), has_delay(delay) {
    for (const LabChannel* o : s->outputs) {
      double ss = 0.0;
      for (double v : o->si) ss += v * v;
      rms.push_back(std::sqrt(ss / static_cast<double>(o->si.size())));
    }
  }
  [[nodiscard]] std::size_t count() const {
    return frf ? 2 * frf->f_hz.size() * sig->outputs.size() : sig->input->si.size() * sig->outputs.size();
  }
  /// Residual k's sample (or frequency bin), the time index of the sandwich's blocks (fit.hpp).
  [[nodiscard]] std::size_t position(std::size_t k) const {
    return frf ? (k / 2) % frf->f_hz.size() : k % sig->input->si.size();
  }
  /// Residual k's output and sample (or frequency bin).
  [[nodiscard]] std::string describe(std::size_t k) const {
    if (frf) {
      const std::size_t bins = frf->f_hz.size(), j = k / (2 * bins), b = (k % (2 * bins)) / 2;
      return "output '" + sig->outputs[j]->name + "' at " + std::to_string(frf->f_hz[b]) + " Hz";
    }
    const std::size_t N = sig->input->si.size();
    return "output '" + sig->outputs[k / N]->name + "' at sample " + std::to_string(k % N + 1);
  }
  template <class T>
  std::vector<T>& buffer() const {
    if constexpr (std::is_same_v<T, double>)
      return y_value;
    else
      return y_jet;
  }
  /// The model's response at omega [rad/s] per output, as the record relates it to its
  /// input: under a zero-order hold the exact FRF of the discrete model `d` (zoh_frf,
  /// discretize of state_space(v)) with the delay's e^{-j omega tau}; under foh the
  /// continuous FRF (hold_response's 1).
  template <class T>
  std::vector<Cx<T>> model_frf(const T* v, const DiscreteModelT<T>& d, double omega) const {
    if (hold == Hold::kZoh) {
      std::vector<Cx<T>> h = zoh_frf(d, omega * ts);
      if (has_delay)
        for (Cx<T>& x : h) x = x * delay_factor(omega, model->delay(v));
      return h;
    }
    std::vector<Cx<T>> h(sig->outputs.size());
    for (std::size_t j = 0; j < h.size(); ++j) h[j] = model->frf(v, j, omega);
    return h;
  }
  template <class T>
  bool operator()(const T* v, T* r) const {
    const std::size_t p = sig->outputs.size();
    if (frf) {
      const std::size_t bins = frf->f_hz.size();
      const DiscreteModelT<T> d = hold == Hold::kZoh ? discretize(model->state_space(v), ts, hold) : DiscreteModelT<T>{};
      for (std::size_t k = 0; k < bins; ++k) {
        const std::vector<Cx<T>> hm = model_frf(v, d, 2.0 * M_PI * frf->f_hz[k]);
        for (std::size_t j = 0; j < p; ++j) {
          const std::complex<double> h = frf->h[j][k];
          const Cx<T> ratio = hm[j] / Cx<T>(T(h.real()), T(h.imag()));
          const double w = 1.0 / frf->sigma[j][k];
          r[2 * (j * bins + k)] = (ratio.re - T(1.0)) * T(w);
          r[2 * (j * bins + k) + 1] = ratio.im * T(w);
        }
      }
      return true;
    }
    const DiscreteModelT<T> d = discretize(model->state_space(v), ts, hold);
    std::vector<T>& y = buffer<T>();
    if (has_delay)
      simulate(d, delayed_input(sig->input->si, ts, model->delay(v)), &y);
    else
      simulate(d, sig->input->si, &y);
    const std::size_t N = sig->input->si.size();
    for (std::size_t j = 0; j < p; ++j) {
      const std::vector<double>& meas = sig->outputs[j]->si;
      const T w = T(1.0 / rms[j]);
      for (std::size_t k = 0; k < N; ++k) r[j * N + k] = (y[j * N + k] - T(meas[k])) * w;
      // The output's offset (or trend) out of the error, as it is out of the measurement.
      remove_trend(r + j * N, N, sig->outputs[j]->detrend);
    }
    return true;
  }

  /// The fitted model on the record: yhat per output, and the result's comparisons (the
  /// same whichever domain these residuals are in).
  void compare_fitted(const std::vector<double>& values, const MeasuredFrf& measured, FitResult* result) const {
    const DiscreteModelT<double> d = discretize(model->state_space(values.data()), ts, hold);
    std::vector<double> y;
    simulate(d, has_delay ? delayed_input(sig->input->si, ts, model->delay(values.data())) : sig->input->si, &y);
    const std::size_t N = sig->input->si.size();
    std::vector<std::vector<double>> yhat(sig->outputs.size());
    for (std::size_t j = 0; j < yhat.size(); ++j)
      yhat[j].assign(y.begin() + static_cast<long>(j * N), y.begin() + static_cast<long>((j + 1) * N));
    compare(*sig, &measured, yhat,
            [&](std::size_t j, double f) { return model_frf(values.data(), d, 2.0 * M_PI * f)[j].value(); }, result);
  }
};

/// The fit in the configured domain: in the frequency domain from `starts` (`starts_text`
/// says what they are), and for the time domain then the output error from that result,
/// whose landscape has narrow valleys (started far off it can settle in a wrong one).
/// result->started_from says where the reported solve started.
template <class Model>
SolveOutcome solve_in_domain(const ModelResiduals<Model>& in_frequency, const ModelResiduals<Model>& in_time,
                             Domain domain, const std::vector<ParameterSpec>& specs,
                             const std::vector<std::vector<double>>& starts, const SolveOptions& opt,
                             const std::string& starts_text, FitResult* result) {
  SolveOutcome outcome = solve(in_frequency, specs, starts, opt);
  result->started_from = starts_text;
  if (domain == Domain::kTime) {
    outcome = solve(in_time, specs, {outcome.values}, opt);
    result->started_from = "the frequency-domain fit, itself started from " + starts_text;
  }
  return outcome;
}

}  // namespace shakearray::identify
