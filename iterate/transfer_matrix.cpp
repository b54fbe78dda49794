#include "shakearray/iterate/transfer_matrix.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "shakearray/core/fft.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/signal.hpp"

namespace shakearray::iterate {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;
using cd = std::complex<double>;

std::string fmt(const char* f, double a, double b, double c) {
  char buf[320];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}
}  // namespace

std::size_t fft_length_for(std::size_t n) { return fast_fft_length(std::max<std::size_t>(n, 2)); }

std::vector<double> divide_out(const std::vector<double>& y, double fs, double f_max,
                               const std::function<std::complex<double>(double)>& g) {
  const std::size_t L = fft_length_for(y.size());
  const double df = fs / static_cast<double>(L);
  std::vector<double> buf(L, 0.0);
  std::copy(y.begin(), y.end(), buf.begin());
  Fft fft;
  std::vector<cd> Y;
  fft.forward_real(buf, Y);
  for (std::size_t k = 1; k <= L / 2 && static_cast<double>(k) * df <= f_max; ++k) {
    const cd gk = g(static_cast<double>(k) * df);
    if (std::abs(gk) == 0.0) continue;
    Y[k] /= gk;
  }
  fft.inverse_real(Y, L, buf);
  buf.resize(y.size());
  return buf;
}

Reference at_rest_reference(std::vector<double> a, double fs) {
  const std::size_t n = a.size();
  if (n < 3) return integrate_reference(std::move(a), fs);
  // The final velocity and displacement of integrate_reference are linear in a: those of
  // a, of 1 and of t / t_end give c0, c1 with a - (c0 + c1 t / t_end) ending at rest.
  const double T = 1.0 / fs, t_end = static_cast<double>(n - 1) * T;
  auto final_state = [&](auto&& value) {
    double v = 0.0, d = 0.0;
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double a0 = value(k), a1 = value(k + 1);
      d += T * v + T * T * (2.0 * a0 + a1) / 6.0;
      v += T * (a0 + a1) / 2.0;
    }
    return std::pair<double, double>(v, d);
  };
  const auto [va, da] = final_state([&](std::size_t k) { return a[k]; });
  const auto [v0, d0] = final_state([](std::size_t) { return 1.0; });
  const auto [v1, d1] = final_state([&](std::size_t k) { return static_cast<double>(k) * T / t_end; });
  const double det = v0 * d1 - v1 * d0;
  if (det != 0.0) {
    const double c0 = (va * d1 - v1 * da) / det, c1 = (v0 * da - va * d0) / det;
    for (std::size_t k = 0; k < n; ++k) a[k] -= c0 + c1 * static_cast<double>(k) * T / t_end;
  }
  return integrate_reference(std::move(a), fs);
}

std::vector<std::vector<double>> uncorrelated_noise(int n_tables, std::size_t samples, double fs, double f_lo,
                                                    double f_hi, double rms, std::uint64_t seed) {
  std::vector<std::vector<double>> out;
  for (int i = 0; i < n_tables; ++i) {
    out.push_back(band_limited_noise(samples, fs, f_lo, f_hi, seed + static_cast<std::uint64_t>(i)));
    for (double& x : out.back()) x *= rms;
  }
  return out;
}

TransferMatrix estimate_transfer_matrix(std::span<const std::vector<double>> drives,
                                        std::span<const std::vector<double>> responses, double fs, std::size_t L) {
  const std::size_t N = drives.size();
  if (N == 0 || responses.size() != N)
    throw std::invalid_argument("transfer matrix: " + std::to_string(N) + " drives and " +
                                std::to_string(responses.size()) + " responses (one each per table)");
  std::vector<std::span<const double>> in(drives.begin(), drives.end());
  TransferMatrix m;
  for (std::size_t i = 0; i < N; ++i) {
    const std::vector<FrfEstimate> row = h1_estimate(in, responses[i], fs, L);
    if (i == 0) {
      m.f_hz = row[0].f_hz;
      m.segments = row[0].segments;
      m.h.assign(m.f_hz.size(), Eigen::MatrixXcd::Zero(static_cast<Eigen::Index>(N), static_cast<Eigen::Index>(N)));
      m.coherence.assign(m.f_hz.size(), Eigen::VectorXd::Zero(static_cast<Eigen::Index>(N)));
    }
    for (std::size_t k = 0; k < m.f_hz.size(); ++k) {
      for (std::size_t j = 0; j < N; ++j)
        m.h[k](static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j].h[k];
      m.coherence[k](static_cast<Eigen::Index>(i)) = row[0].coherence[k];
    }
  }
  return m;
}

void InverseOptions::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("iterate." + what); };
  if (!(f_lo_hz > 0.0) || !(f_hi_hz > f_lo_hz) || !std::isfinite(f_hi_hz))
    bad("band_hz: needs 0 < low < high, got [" + std::to_string(f_lo_hz) + ", " + std::to_string(f_hi_hz) + "]");
  if (!(regularization >= 0.0) || !(regularization < 1.0))
    bad("regularization: must be in [0, 1), got " + std::to_string(regularization));
  if (!(coherence_min >= 0.0) || !(coherence_min < 1.0))
    bad("coherence_min: must be in [0, 1), got " + std::to_string(coherence_min));
  if (!(max_condition > 1.0) || !std::isfinite(max_condition))
    bad("max_condition: must be a finite number above 1, got " + std::to_string(max_condition));
}

RegularizedInverse::RegularizedInverse(const TransferMatrix& h, const InverseOptions& options)
    : opt_(options), n_(h.n()), f_hz_(h.f_hz) {
  opt_.validate();
  if (n_ == 0 || h.f_hz.size() < 2) throw std::invalid_argument("iterate: the transfer matrix is empty");
  if (h.f_hz.back() < opt_.f_hi_hz)
    throw std::invalid_argument(
        fmt("iterate: the transfer matrix reaches %.4g Hz, below the band's top %.4g Hz "
            "(iterate.band_hz)",
            h.f_hz.back(), opt_.f_hi_hz, 0.0));
  const auto N = static_cast<Eigen::Index>(n_);
  inv_.assign(f_hz_.size(), Eigen::MatrixXcd::Zero(N, N));
  // The bins whose neighbours reach into the band are inverted (for the interpolation).
  const double df = f_hz_[1] - f_hz_[0];
  for (std::size_t k = 0; k < f_hz_.size(); ++k) {
    const double f = f_hz_[k];
    if (f <= 0.0 || f < opt_.f_lo_hz - df || f > opt_.f_hi_hz + df) continue;
    const bool in_band = f >= opt_.f_lo_hz && f <= opt_.f_hi_hz;
    if (in_band) ++cond_.band_bins;
    if (h.coherence[k].minCoeff() < opt_.coherence_min) {
      if (in_band) ++cond_.truncated_bins;
      continue;
    }
    const Eigen::MatrixXcd& H = h.h[k];
    double c = 1.0;
    if (opt_.diagonal) {
      const Eigen::VectorXd mag = H.diagonal().cwiseAbs();
      const double mx = mag.maxCoeff(), mn = mag.minCoeff();
      c = mn > 0.0 ? mx / mn : INFINITY;
      for (Eigen::Index i = 0; i < N; ++i)
        inv_[k](i, i) = std::conj(H(i, i)) / (std::norm(H(i, i)) + opt_.regularization * mx * mx);
    } else {
      const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(H);
      const Eigen::VectorXd s = svd.singularValues();
      c = s(N - 1) > 0.0 ? s(0) / s(N - 1) : INFINITY;
      Eigen::MatrixXcd G = H.adjoint() * H;
      G.diagonal().array() += opt_.regularization * s(0) * s(0);
      inv_[k] = G.ldlt().solve(H.adjoint());
    }
    if (!std::isfinite(c) || !inv_[k].allFinite()) c = INFINITY;
    if (in_band && (c > cond_.worst || !std::isfinite(c))) {
      cond_.worst = c;
      cond_.at_hz = f;
    }
  }
  if (!(cond_.worst <= opt_.max_condition))
    throw IllConditionedError(
        fmt(std::isfinite(cond_.worst)
                ? "iterate: the transfer matrix is badly conditioned at %.4g Hz (condition number "
                  "%.3g, above iterate.max_condition = %.3g); narrow iterate.band_hz or measure again"
                : "iterate: the transfer matrix is singular at %.4g Hz (condition number %.3g, "
                  "iterate.max_condition = %.3g); narrow iterate.band_hz or measure again",
            cond_.at_hz, cond_.worst, opt_.max_condition));
}

Eigen::MatrixXcd RegularizedInverse::at(double f) const {
  const auto N = static_cast<Eigen::Index>(n_);
  if (f < opt_.f_lo_hz || f > opt_.f_hi_hz) return Eigen::MatrixXcd::Zero(N, N);
  const double df = f_hz_[1] - f_hz_[0];
  const auto k = std::min(static_cast<std::size_t>(std::max(0.0, (f - f_hz_[0]) / df)), f_hz_.size() - 2);
  const double u = std::clamp((f - f_hz_[k]) / df, 0.0, 1.0);
  return (1.0 - u) * inv_[k] + u * inv_[k + 1];
}

RegularizedInverse::Filtered RegularizedInverse::apply(std::span<const std::vector<double>> x, double fs,
                                                       bool integrals, bool minus_identity) const {
  if (x.size() != static_cast<std::size_t>(n_))
    throw std::invalid_argument("iterate: " + std::to_string(x.size()) + " signals for a " + std::to_string(n_) +
                                "-table matrix");
  const std::size_t n = x[0].size();
  for (const auto& s : x)
    if (s.size() != n) throw std::invalid_argument("iterate: the signals differ in length");
  // Zeros after the signal, as long as the inverse's impulse response can be (1 / df of the
  // matrix), so that neither its tail nor its anticipation wraps around onto the signal.
  const auto guard = static_cast<std::size_t>(std::ceil(fs / (f_hz_[1] - f_hz_[0])));
  const std::size_t L = fft_length_for(n + guard);
  Fft fft;
  const auto N = static_cast<Eigen::Index>(n_);
  std::vector<std::vector<cd>> X(x.size()), Y(x.size(), std::vector<cd>(L / 2 + 1, cd(0.0)));
  std::vector<double> buf(L, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::fill(buf.begin(), buf.end(), 0.0);
    std::copy(x[i].begin(), x[i].end(), buf.begin());
    fft.forward_real(buf, X[i]);
  }
  Eigen::VectorXcd xi(N), yi(N);
  for (std::size_t k = 1; k <= L / 2; ++k) {
    const double f = static_cast<double>(k) * fs / static_cast<double>(L);
    if (f < opt_.f_lo_hz || f > opt_.f_hi_hz) continue;
    for (Eigen::Index i = 0; i < N; ++i) xi(i) = X[static_cast<std::size_t>(i)][k];
    yi = at(f) * xi;
    if (minus_identity) yi -= xi;
    for (Eigen::Index i = 0; i < N; ++i) Y[static_cast<std::size_t>(i)][k] = yi(i);
  }
  Filtered out;
  std::vector<double> t;
  for (std::size_t i = 0; i < x.size(); ++i) {
    fft.inverse_real(Y[i], L, t);
    t.resize(n);
    if (!integrals) {
      out.a.push_back(t);
      continue;
    }
    Reference r = at_rest_reference(t, fs);
    out.a.push_back(std::move(r.acceleration_m_s2));
    out.v.push_back(std::move(r.velocity_m_s));
    out.d.push_back(std::move(r.displacement_m));
  }
  return out;
}

}  // namespace shakearray::iterate
