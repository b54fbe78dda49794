#pragma once
// What every fit shares: parameters with bounds and scaling, a Ceres solve with automatic
// derivatives from several starts, standard errors, identifiability, fit percent and a
// residual whiteness test.
//
// Scaling. A positive parameter is fitted as theta = ln(value / start), any other as
// theta = (value - start) / scale, so that Ceres sees variables of order one whatever
// the unit (K_ce is 1e-11, beta/V 1e11).
//
// Standard errors. ceres::Covariance (dense SVD) gives (J^T J)^-1 for unit residual
// covariance; it is scaled by the residual variance s^2 = sum r^2 / (m - n), and taken
// through the scaling (std(value) = value std(theta) for a log parameter).
//
// Standard errors that allow for residuals that are not white (std_robust): the sandwich
// B M B, B = (J^T J)^-1 and M the covariance of the score sum_k J_k^T r_k estimated by
// overlapping blocks of b consecutive samples (or bins) of the scores (overlapping batch
// means; Meketon & Schmeiser 1984, asymptotically Bartlett's kernel of Newey & West 1987):
// M = (T / b) / (T - b + 1) sum_j G_j G_j^T, G_j the scores summed over block j. The
// residuals of several outputs at one sample (or bin) sum into one score. The block is
// b = 10 (1 + rho) / (1 - rho) for the largest lag-1 autocorrelation rho of the score's
// components (rho <= 0.99), at least T^(1/3) and at most T / 10. With white residuals it
// agrees with the classical error; with coloured ones the classical error is too small
// (tests/test_uncertainty.cpp, AR(1) input and noise at 0.9, 300 seeds: the classical 95 %
// interval covers the truth 47 % of the time, std_robust's 94 %).
//
// Identifiable. A fitted parameter is reported identifiable = false, with the reason in
// `note`, when:
//   - the Jacobian is rank deficient (J^T J's reciprocal condition number below 1e-14,
//     ceres::Covariance's test) and the
//     parameter has a share of at least 10 % in a null-space direction ("the data cannot
//     separate it from ..."); its standard error is then from the pseudo-inverse;
//   - its relative standard error exceeds 30 %;
//   - it ends within 0.1 % (of the log range, or of the scale) of a bound.
//
// Fit percent, as MATLAB's compare: 100 (1 - ||y - yhat|| / ||y - mean(y)||).
// Whiteness: the residual's normalized autocorrelation at lags 1..20 against the 99 %
// band +-2.576 / sqrt(N); white when at most one lag is outside.

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "shakearray/identify/lab_data.hpp"

namespace shakearray::identify {

/// The memory a solve may take: the Jacobian (residuals x parameters) and the Jets'
/// buffer. A time-domain fit of a very long record is refused with this in the message
/// (fit an excerpt, or in the frequency domain, whose size is the band's bins).
inline constexpr double kSolveMemoryBudgetBytes = 4.0e9;

struct ParameterSpec {
  std::string name, unit;
  double start = 1.0;
  double lower = 0.0, upper = 0.0;  // bounds on the value
  bool log_scale = true;            // positive: fitted in ln(value / start)
  double scale = 1.0;               // linear parameters: the size of a unit step
};

struct FitParameter {
  std::string name, unit;
  double value = 0.0, std = 0.0;
  bool identifiable = true;
  std::string note;  // why not identifiable, or empty
  double std_robust = 0.0;  // the block sandwich's (above): allows for residuals that are not white (last: aggregates keep their order)
};

struct Whiteness {
  int lags = 20, outside = 0;
  double band = 0.0, worst = 0.0;
  bool white = true;
};

struct SolveOutcome {
  std::vector<double> values;  // fitted values, in the order of the specs
  std::vector<FitParameter> parameters;
  bool converged = false;
  std::string termination;  // Ceres' message
  int iterations = 0, starts = 0;
  double cost = 0.0;  // sum of squared residuals / 2, as Ceres reports it
  std::size_t residuals = 0;
  double residual_variance = 0.0;
  bool rank_deficient = false;
  std::size_t robust_block = 0;  // the sandwich's block length (samples or bins)
};

[[nodiscard]] double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat);
[[nodiscard]] Whiteness whiteness(const std::vector<double>& residual, int lags = 20);

/// The variable-to-value maps of the scaling above.
template <class T>
T to_value(const ParameterSpec& s, const T& theta) {
  using std::exp;
  return s.log_scale ? T(s.start) * exp(theta) : T(s.start) + T(s.scale) * theta;
}
[[nodiscard]] double to_theta(const ParameterSpec& s, double value);

/// Residuals of a model: `Residuals` has
///   std::size_t count() const;
///   template <class T> bool operator()(const T* values, T* residuals) const;
/// taking the parameters' values (unscaled, in the order of the specs), for T = double and
/// T = ceres::Jet<double, 8>.
struct SolveOptions {
  int max_iterations = 100;
  double function_tolerance = 1e-10, parameter_tolerance = 1e-10;
  bool dense_qr = true;  // else dense normal Cholesky (faster for very tall problems)
  int threads = 1;
};

namespace detail {
/// Automatic derivatives as ceres::DynamicAutoDiffCostFunction takes them (forward mode,
/// ceres::Jet, the parameters eight at a time), with the Jet buffers kept across
/// evaluations: a time-domain fit has hundreds of thousands of residuals, and allocating
/// them anew at every evaluation cost more than the model itself.
template <class Residuals>
class ScaledCost final : public ceres::CostFunction {
 public:
  static constexpr int kStride = 8;
  using Jet = ceres::Jet<double, kStride>;
  ScaledCost(const Residuals* r, const std::vector<ParameterSpec>* specs) : r_(r), specs_(specs) {
    mutable_parameter_block_sizes()->push_back(static_cast<int>(specs->size()));
    set_num_residuals(static_cast<int>(r->count()));
  }
  bool Evaluate(double const* const* theta, double* residuals, double** jacobians) const override {
    const std::size_t n = specs_->size(), m = r_->count();
    if (!jacobians || !jacobians[0]) {
      std::vector<double> values(n);
      for (std::size_t i = 0; i < n; ++i) values[i] = to_value((*specs_)[i], theta[0][i]);
      return (*r_)(values.data(), residuals);
    }
    jets_.resize(m);
    std::vector<Jet> values(n);
    for (std::size_t first = 0; first < n; first += kStride) {
      for (std::size_t i = 0; i < n; ++i) {
        Jet t(theta[0][i]);
        if (i >= first && i < first + kStride) t.v[static_cast<int>(i - first)] = 1.0;
        values[i] = to_value((*specs_)[i], t);
      }
      if (!(*r_)(values.data(), jets_.data())) return false;
      const std::size_t width = std::min<std::size_t>(kStride, n - first);
      for (std::size_t k = 0; k < m; ++k) {
        if (first == 0 && residuals) residuals[k] = jets_[k].a;
        for (std::size_t c = 0; c < width; ++c) jacobians[0][k * n + first + c] = jets_[k].v[static_cast<int>(c)];
      }
    }
    return true;
  }

 private:
  const Residuals* r_;
  const std::vector<ParameterSpec>* specs_;
  mutable std::vector<Jet> jets_;
};

/// Ceres' logging (glog) initialized once, to stderr and at FATAL only, so that a fit
/// prints nothing unasked (fit.cpp).
void quiet_ceres_logging();

/// Where a model's residuals are first not finite at `values`, as a refusal: "the fit's
/// residual of <what> is not finite ..." (`Residuals::describe(k)` names residual k where
/// it has one).
template <class Residuals>
[[noreturn]] void refuse_non_finite(const Residuals& r, const std::vector<double>& values, const char* when) {
  std::vector<double> res(r.count(), 0.0);
  const bool ok = r(values.data(), res.data());
  std::size_t k = 0;
  while (k < res.size() && std::isfinite(res[k])) ++k;
  std::string what = "a residual";
  if (k < res.size()) {
    if constexpr (requires { r.describe(k); })
      what = r.describe(k);
    else
      what = "residual " + std::to_string(k + 1);
  }
  throw LabDataError(std::string("the fit's numbers are not finite ") + when + " (" +
                     (ok && k == res.size() ? std::string("its Jacobian") : what) +
                     "): the record's values are too large or too small for the model, or the model's start is far "
                     "off; check the units and scales, or start nearer (--set)");
}

/// After a solve: the covariance, the identifiability and the outcome (fit.cpp). False,
/// and nothing analysed, when the cost or the Jacobian at the solution is not finite.
/// `position[k]`: the sample (or bin) of residual k, for the sandwich's blocks (empty: k).
[[nodiscard]] bool analyse(ceres::Problem& problem, double* theta, const std::vector<ParameterSpec>& specs,
                           const ceres::Solver::Summary& summary, const std::vector<std::size_t>& position,
                           SolveOutcome* out);
}  // namespace detail

/// Fits from each start (values; empty = the specs' starts) and keeps the lowest cost.
template <class Residuals>
SolveOutcome solve(const Residuals& residuals, const std::vector<ParameterSpec>& specs,
                   const std::vector<std::vector<double>>& starts, const SolveOptions& opt = {}) {
  std::vector<std::vector<double>> begin = starts;
  if (begin.empty()) {
    begin.emplace_back();
    for (const ParameterSpec& s : specs) begin.back().push_back(s.start);
  }
  const double bytes = static_cast<double>(residuals.count()) * (8.0 * static_cast<double>(specs.size()) + 200.0);
  if (bytes > kSolveMemoryBudgetBytes)
    throw LabDataError("the fit would need " + std::to_string(static_cast<long>(bytes / 1e9)) + " GB for " +
                       std::to_string(residuals.count()) +
                       " residuals (the budget is 4 GB): fit an excerpt of the record, or in the frequency domain");
  detail::quiet_ceres_logging();
  SolveOutcome best;
  best.cost = std::numeric_limits<double>::infinity();
  for (const std::vector<double>& start : begin) {
    std::vector<double> theta(specs.size());
    for (std::size_t i = 0; i < specs.size(); ++i) theta[i] = to_theta(specs[i], start[i]);
    ceres::Problem problem;
    problem.AddResidualBlock(new detail::ScaledCost<Residuals>(&residuals, &specs), nullptr, theta.data());
    for (std::size_t i = 0; i < specs.size(); ++i) {
      problem.SetParameterLowerBound(theta.data(), static_cast<int>(i), to_theta(specs[i], specs[i].lower));
      problem.SetParameterUpperBound(theta.data(), static_cast<int>(i), to_theta(specs[i], specs[i].upper));
    }
    ceres::Solver::Options o;
    o.linear_solver_type = opt.dense_qr ? ceres::DENSE_QR : ceres::DENSE_NORMAL_CHOLESKY;
    o.max_num_iterations = opt.max_iterations;
    o.function_tolerance = opt.function_tolerance;
    o.parameter_tolerance = opt.parameter_tolerance;
    o.num_threads = opt.threads;
    o.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    {
      std::vector<double> r0(residuals.count());
      if (!residuals(start.data(), r0.data()) ||
          !std::all_of(r0.begin(), r0.end(), [](double x) { return std::isfinite(x); }))
        detail::refuse_non_finite(residuals, start, "at the fit's start");
    }
    ceres::Solve(o, &problem, &summary);
    std::vector<double> reached(specs.size());
    for (std::size_t i = 0; i < specs.size(); ++i) reached[i] = to_value(specs[i], theta[i]);
    if (!std::isfinite(summary.final_cost)) detail::refuse_non_finite(residuals, reached, "where the fit ended");
    if (!(summary.final_cost < best.cost) && best.starts > 0) {
      ++best.starts;
      best.iterations += static_cast<int>(summary.iterations.size());
      continue;
    }
    SolveOutcome out;
    std::vector<std::size_t> position;
    if constexpr (requires { residuals.position(std::size_t{0}); }) {
      position.resize(residuals.count());
      for (std::size_t k = 0; k < position.size(); ++k) position[k] = residuals.position(k);
    }
    if (!detail::analyse(problem, theta.data(), specs, summary, position, &out))
      detail::refuse_non_finite(residuals, reached, "where the fit ended");
    out.starts = best.starts + 1;
    out.iterations = best.iterations + static_cast<int>(summary.iterations.size());
    best = std::move(out);
  }
  return best;
}

}  // namespace shakearray::identify
