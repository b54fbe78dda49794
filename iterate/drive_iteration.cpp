#include "shakearray/iterate/drive_iteration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "shakearray/core/fft.hpp"
#include "shakearray/core/signal.hpp"

namespace shakearray::iterate {

const char* to_string(StopReason s) noexcept {
  switch (s) {
    case StopReason::kTarget:
      return "target";
    case StopReason::kMaxIterations:
      return "max_iterations";
    case StopReason::kDiverged:
      return "diverged";
    case StopReason::kRunFailed:
      return "run_failed";
  }
  return "?";
}

void IterationOptions::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("iterate." + what); };
  if (!(beta > 0.0) || !(beta < 2.0)) bad("beta: must be in (0, 2), got " + std::to_string(beta));
  if (max_iterations < 1 || max_iterations > 100)
    bad("max_iterations: must be 1 to 100, got " + std::to_string(max_iterations));
  if (!(target_nrms_pct >= 0.0) || !std::isfinite(target_nrms_pct))
    bad("target_nrms_pct: must be >= 0, got " + std::to_string(target_nrms_pct));
  if (!(divergence_growth >= 0.0) || !std::isfinite(divergence_growth))
    bad("divergence_growth: must be >= 0, got " + std::to_string(divergence_growth));
}

double band_nrms_percent(const std::vector<double>& r, const std::vector<double>& y, double fs, double f_lo,
                         double f_hi) {
  if (r.size() != y.size() || r.empty()) throw std::invalid_argument("band_nrms_percent: signals differ in length");
  const std::size_t L = fft_length_for(r.size());
  std::vector<double> e(L, 0.0);
  double rr = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    e[k] = r[k] - y[k];
    rr += r[k] * r[k];
  }
  Fft fft;
  std::vector<std::complex<double>> E;
  fft.forward_real(e, E);
  double ee = 0.0;
  for (std::size_t k = 1; k <= L / 2; ++k) {
    const double f = static_cast<double>(k) * fs / static_cast<double>(L);
    if (f >= f_lo && f <= f_hi) ee += (2 * k == L ? 1.0 : 2.0) * std::norm(E[k]);
  }
  ee /= static_cast<double>(L);  // Parseval: sum x^2 = (1/L) sum |X|^2
  return rr > 0.0 ? 100.0 * std::sqrt(ee / rr) : 0.0;
}

IterationResult iterate_drive(const Drive& target, const RegularizedInverse& inverse, double fs,
                              const IterationOptions& opt, const RunLoop& run) {
  opt.validate();
  const auto N = static_cast<std::size_t>(inverse.n());
  if (target.a.size() != N || target.v.size() != N || target.d.size() != N)
    throw std::invalid_argument("iterate: the target has " + std::to_string(target.a.size()) + " tables, the matrix " +
                                std::to_string(N));
  const InverseOptions& band = inverse.options();
  IterationResult out;
  double best = INFINITY;
  Drive drive = target;
  char msg[400];
  for (int k = 0;; ++k) {
    LoopRun r = run(k, drive);
    IterationStep step;
    step.iteration = k;
    step.metrics = std::move(r.metrics);
    if (!r.problem.empty() || r.measured.size() != N) {
      step.problem = r.problem.empty() ? "the run returned no measurement" : r.problem;
      out.steps.push_back(std::move(step));
      out.stop = StopReason::kRunFailed;
      if (k == 0)
        std::snprintf(msg, sizeof msg, "run 0 (the loop as it is) failed (%s); no drive to keep",
                      out.steps.back().problem.c_str());
      else
        std::snprintf(msg, sizeof msg, "run %d failed (%s); kept run %d", k, out.steps.back().problem.c_str(),
                      out.best_iteration);
      out.message = msg;
      return out;
    }
    step.worst_measured_nrms_pct = 0.0;
    for (std::size_t i = 0; i < N; ++i) {
      step.measured_nrms_pct.push_back(band_nrms_percent(target.a[i], r.measured[i], fs, band.f_lo_hz, band.f_hi_hz));
      step.worst_measured_nrms_pct = std::max(step.worst_measured_nrms_pct, step.measured_nrms_pct.back());
    }
    const double e = step.worst_measured_nrms_pct;
    out.steps.push_back(std::move(step));
    if (e < best) {
      best = e;
      out.best_iteration = k;
      out.best_drive = drive;
    }
    if (k > 0 && e <= opt.target_nrms_pct) {
      out.stop = StopReason::kTarget;
      std::snprintf(msg, sizeof msg, "run %d reached the target: worst in-band error %.3g %% <= %.3g %%", k, e,
                    opt.target_nrms_pct);
      out.message = msg;
      return out;
    }
    if (k > 0 && e > (1.0 + opt.divergence_growth) * best) {
      out.stop = StopReason::kDiverged;
      std::snprintf(
          msg, sizeof msg,
          "diverged at run %d: worst in-band error %.3g %%, up from %.3g %% at run %d (beta = %g); kept run %d", k, e,
          best, out.best_iteration, opt.beta, out.best_iteration);
      out.message = msg;
      return out;
    }
    if (k == opt.max_iterations) {
      out.stop = StopReason::kMaxIterations;
      std::snprintf(msg, sizeof msg, "%d corrected runs: worst in-band error %.3g %% (best %.3g %% at run %d)", k, e,
                    best, out.best_iteration);
      out.message = msg;
      return out;
    }
    // The next drive.
    Drive step_drive;
    if (k == 0) {
      step_drive = inverse.apply(target.a, fs, true, true);
    } else {
      std::vector<std::vector<double>> err(N);
      for (std::size_t i = 0; i < N; ++i) {
        err[i].resize(target.a[i].size());
        for (std::size_t n = 0; n < err[i].size(); ++n) err[i][n] = opt.beta * (target.a[i][n] - r.measured[i][n]);
      }
      step_drive = inverse.apply(err, fs, true);
    }
    for (std::size_t i = 0; i < N; ++i)
      for (std::size_t n = 0; n < drive.a[i].size(); ++n) {
        drive.a[i][n] += step_drive.a[i][n];
        drive.v[i][n] += step_drive.v[i][n];
        drive.d[i][n] += step_drive.d[i][n];
      }
  }
}

}  // namespace shakearray::iterate
