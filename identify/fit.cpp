#include "shakearray/identify/fit.hpp"

#include <Eigen/Dense>
#include <glog/logging.h>

#include <algorithm>
#include <mutex>
#include <numeric>
#include <sstream>

namespace shakearray::identify {

double to_theta(const ParameterSpec& s, double value) {
  return s.log_scale ? std::log(value / s.start) : (value - s.start) / s.scale;
}

double fit_percent(const std::vector<double>& y, const std::vector<double>& yhat) {
  const double mean = std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(std::max<std::size_t>(1, y.size()));
  double e = 0.0, d = 0.0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    e += (y[k] - yhat[k]) * (y[k] - yhat[k]);
    d += (y[k] - mean) * (y[k] - mean);
  }
  return d > 0.0 ? 100.0 * (1.0 - std::sqrt(e / d)) : -std::numeric_limits<double>::infinity();
}

Whiteness whiteness(const std::vector<double>& r, int lags) {
  Whiteness w;
  w.lags = lags;
  const std::size_t N = r.size();
  w.band = 2.576 / std::sqrt(static_cast<double>(std::max<std::size_t>(1, N)));
  const double mean = std::accumulate(r.begin(), r.end(), 0.0) / static_cast<double>(std::max<std::size_t>(1, N));
  double r0 = 0.0;
  for (double v : r) r0 += (v - mean) * (v - mean);
  if (!(r0 > 0.0)) return w;
  for (int l = 1; l <= lags && static_cast<std::size_t>(l) < N; ++l) {
    double s = 0.0;
    for (std::size_t k = static_cast<std::size_t>(l); k < N; ++k) s += (r[k] - mean) * (r[k - static_cast<std::size_t>(l)] - mean);
    const double rho = std::abs(s / r0);
    w.worst = std::max(w.worst, rho);
    if (rho > w.band) ++w.outside;
  }
  w.white = w.outside <= 1;
  return w;
}

namespace detail {

namespace {
std::string percent(double v) {
  std::ostringstream o;
  o.precision(3);
  o << 100.0 * v << " %";
  return o.str();
}
}  // namespace

void quiet_ceres_logging() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (google::IsGoogleLoggingInitialized()) return;  // the program's own (Python's host, say)
    FLAGS_logtostderr = true;  // never log files
    FLAGS_minloglevel = google::GLOG_FATAL;
    google::InitGoogleLogging("shakearray");
  });
}

namespace {

// The block sandwich's score covariance M (fit.hpp), p x p, and its block length.
Eigen::MatrixXd block_score_covariance(const ceres::CRSMatrix& crs, const std::vector<double>& r,
                                       const std::vector<std::size_t>& position, Eigen::Index p, std::size_t* block) {
  std::size_t T = 0;
  for (int row = 0; row < crs.num_rows; ++row)
    T = std::max(T, (position.empty() ? static_cast<std::size_t>(row) : position[static_cast<std::size_t>(row)]) + 1);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(p, static_cast<Eigen::Index>(T));  // scores by sample
  for (int row = 0; row < crs.num_rows; ++row) {
    const auto t = static_cast<Eigen::Index>(position.empty() ? static_cast<std::size_t>(row) : position[static_cast<std::size_t>(row)]);
    for (int a = crs.rows[static_cast<std::size_t>(row)]; a < crs.rows[static_cast<std::size_t>(row) + 1]; ++a)
      g(crs.cols[static_cast<std::size_t>(a)], t) += crs.values[static_cast<std::size_t>(a)] * r[static_cast<std::size_t>(row)];
  }
  double rho = 0.0;
  for (Eigen::Index i = 0; i < p; ++i) {
    const double ss = g.row(i).squaredNorm();
    if (ss > 0.0 && T > 1)
      rho = std::max(rho, g.row(i).head(static_cast<Eigen::Index>(T) - 1).dot(g.row(i).tail(static_cast<Eigen::Index>(T) - 1)) / ss);
  }
  rho = std::min(rho, 0.99);
  const double Td = static_cast<double>(T);
  double b = std::max(std::ceil(std::cbrt(Td)), std::ceil(10.0 * (1.0 + rho) / (1.0 - rho)));
  b = std::max(1.0, std::min(b, std::floor(Td / 10.0)));
  const auto B = static_cast<Eigen::Index>(b);
  *block = static_cast<std::size_t>(B);
  // Sliding sums of B scores by running sums.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd G = g.leftCols(B).rowwise().sum();
  const Eigen::Index windows = static_cast<Eigen::Index>(T) - B + 1;
  for (Eigen::Index j = 0; j < windows; ++j) {
    if (j > 0) G += g.col(j + B - 1) - g.col(j - 1);
    M.noalias() += G * G.transpose();
  }
  return M * ((Td / b) / static_cast<double>(windows));
}

}  // namespace

bool analyse(ceres::Problem& problem, double* theta, const std::vector<ParameterSpec>& specs,
             const ceres::Solver::Summary& summary, const std::vector<std::size_t>& position, SolveOutcome* out) {
  const auto n = static_cast<Eigen::Index>(specs.size());
  out->converged = summary.termination_type == ceres::CONVERGENCE;
  out->termination = summary.message;
  out->cost = summary.final_cost;
  out->residuals = static_cast<std::size_t>(summary.num_residuals);
  const double dof = static_cast<double>(summary.num_residuals) - static_cast<double>(n);
  out->residual_variance = dof > 0.0 ? 2.0 * summary.final_cost / dof : 0.0;

  // The Jacobian's singular values name the directions the data cannot see.
  ceres::CRSMatrix crs;
  double cost = 0.0;
  std::vector<double> residual;
  if (!problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residual, nullptr, &crs) || !std::isfinite(cost))
    return false;
  for (double v : crs.values)
    if (!std::isfinite(v)) return false;
  for (Eigen::Index i = 0; i < n; ++i)
    if (!std::isfinite(theta[i])) return false;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);  // J^T J
  for (int row = 0; row < crs.num_rows; ++row)
    for (int a = crs.rows[static_cast<std::size_t>(row)]; a < crs.rows[static_cast<std::size_t>(row) + 1]; ++a)
      for (int b = crs.rows[static_cast<std::size_t>(row)]; b < crs.rows[static_cast<std::size_t>(row) + 1]; ++b)
        J(crs.cols[static_cast<std::size_t>(a)], crs.cols[static_cast<std::size_t>(b)]) +=
            crs.values[static_cast<std::size_t>(a)] * crs.values[static_cast<std::size_t>(b)];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);
  const double lmax = lambda.maxCoeff();
  // The reciprocal condition number of J^T J, as ceres::Covariance judges it.
  std::vector<std::string> null_note(specs.size());
  for (Eigen::Index k = 0; k < n; ++k) {
    if (lmax > 0.0 && lambda(k) / lmax >= 1e-14) continue;
    out->rank_deficient = true;
    const Eigen::VectorXd v = eig.eigenvectors().col(k);
    std::vector<std::string> partners;
    for (Eigen::Index i = 0; i < n; ++i)
      if (v(i) * v(i) >= 0.1) partners.push_back(specs[static_cast<std::size_t>(i)].name);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (v(i) * v(i) < 0.1) continue;
      std::string others;
      for (const std::string& p : partners)
        if (p != specs[static_cast<std::size_t>(i)].name) others += (others.empty() ? "" : ", ") + p;
      null_note[static_cast<std::size_t>(i)] =
          others.empty() ? "the data do not determine it (the Jacobian has no component along it)"
                         : "the data cannot separate it from " + others + " (rank-deficient Jacobian)";
    }
  }

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = out->rank_deficient ? -1 : 0;
  co.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance covariance(co);
  std::vector<double> cov(static_cast<std::size_t>(n * n), std::numeric_limits<double>::quiet_NaN());
  std::vector<std::pair<const double*, const double*>> blocks{{theta, theta}};
  if (covariance.Compute(blocks, &problem)) covariance.GetCovarianceBlock(theta, theta, cov.data());
  // The sandwich B M B with B = (J^T J)^-1 as ceres gave it.
  Eigen::MatrixXd robust = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (std::all_of(cov.begin(), cov.end(), [](double v) { return std::isfinite(v); }) && !residual.empty()) {
    const Eigen::Map<const Eigen::MatrixXd> bread(cov.data(), n, n);
    robust = bread * block_score_covariance(crs, residual, position, n, &out->robust_block) * bread;
  }

  out->values.clear();
  out->parameters.clear();
  for (Eigen::Index i = 0; i < n; ++i) {
    const ParameterSpec& s = specs[static_cast<std::size_t>(i)];
    const double th = theta[i];
    FitParameter p;
    p.name = s.name;
    p.unit = s.unit;
    p.value = to_value(s, th);
    const double var_theta = cov[static_cast<std::size_t>(i * n + i)] * out->residual_variance;
    const double std_theta = std::sqrt(std::max(0.0, var_theta));
    p.std = s.log_scale ? std::abs(p.value) * std_theta : s.scale * std_theta;
    if (!std::isfinite(var_theta)) p.std = std::numeric_limits<double>::quiet_NaN();
    const double robust_theta = std::sqrt(std::max(0.0, robust(i, i)));
    p.std_robust = std::isfinite(robust(i, i)) ? (s.log_scale ? std::abs(p.value) : s.scale) * robust_theta
                                               : std::numeric_limits<double>::quiet_NaN();
    const double lo = to_theta(s, s.lower), hi = to_theta(s, s.upper);
    const double tol = 1e-3 * std::max(1.0, hi - lo);
    if (!null_note[static_cast<std::size_t>(i)].empty()) {
      p.identifiable = false;
      p.note = null_note[static_cast<std::size_t>(i)];
    } else if (std::abs(th - lo) <= tol || std::abs(hi - th) <= tol) {
      p.identifiable = false;
      p.note = std::string("sits on its ") + (std::abs(th - lo) <= tol ? "lower" : "upper") + " bound";
    } else if (!std::isfinite(p.std)) {
      p.identifiable = false;
      p.note = "no standard error (the covariance could not be computed)";
    } else if (p.value != 0.0 && p.std / std::abs(p.value) > 0.3) {
      p.identifiable = false;
      p.note = "relative standard error " + percent(p.std / std::abs(p.value)) + " (above 30 %)";
    }
    out->values.push_back(p.value);
    out->parameters.push_back(std::move(p));
  }
  return true;
}

}  // namespace detail
}  // namespace shakearray::identify
