#include "shakearray/core/signal.hpp"

#include "shakearray/core/fft.hpp"

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <Eigen/LU>

namespace shakearray {

namespace {
using cd = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace

namespace {
double bessel_i0(double x) {
  double sum = 1.0, term = 1.0;
  for (int k = 1; k < 500 && term > 1e-17 * sum; ++k) {
    term *= (x / (2.0 * k)) * (x / (2.0 * k));
    sum += term;
  }
  return sum;
}
}  // namespace

double kaiser_window(double beta, double u) noexcept {
  if (!(std::abs(u) <= 1.0)) return 0.0;
  return bessel_i0(beta * std::sqrt(std::max(0.0, 1.0 - u * u))) / bessel_i0(beta);
}

namespace {
constexpr double kResampleAttenuationDb = 120.0;
constexpr std::size_t kWindowTable = 65536;
}  // namespace

Resampler::Resampler(std::span<const double> x, double fs_in, double fs_out) : x_(x), ratio_(fs_in / fs_out) {
  if (!(fs_in > 0.0) || !(fs_out > 0.0) || !std::isfinite(ratio_) || !(ratio_ > 0.0))
    throw std::invalid_argument("resample: sample rates must be finite and > 0");
  if (x.empty()) return;
  n_out_ = static_cast<std::size_t>(std::floor(static_cast<double>(x.size() - 1) / ratio_)) + 1;
  // Passband to 0.49, stopband from 0.5 of the lower rate, in cycles per input sample.
  const double m = std::min(1.0, 1.0 / ratio_);
  const double transition = 0.01 * m;
  fc_ = 0.495 * m;
  const double A = kResampleAttenuationDb, beta = 0.1102 * (A - 8.7);
  half_width_ = (A - 8.0) / (2.285 * 2.0 * std::numbers::pi * transition) / 2.0;
  window_.resize(kWindowTable + 1);
  for (std::size_t i = 0; i <= kWindowTable; ++i) {
    const double sq = static_cast<double>(i) / static_cast<double>(kWindowTable);  // (x / K)^2
    window_[i] = kaiser_window(beta, std::sqrt(sq));
  }
  const auto K = static_cast<std::int64_t>(std::ceil(half_width_));
  taps_ = static_cast<std::size_t>(2 * K);
  // ratio_ = p / q exactly (to 1e-12) with a small q: tabulate the q phases.
  for (std::int64_t q = 1; q <= 4096; ++q) {
    const double pq = ratio_ * static_cast<double>(q);
    if (std::abs(pq - std::round(pq)) <= 1e-12 * pq && std::round(pq) >= 1.0) {
      q_ = q;
      p_ = static_cast<std::int64_t>(std::round(pq));
      break;
    }
  }
  if (q_ > 0) {
    phases_.resize(static_cast<std::size_t>(q_) * taps_);
    for (std::int64_t ph = 0; ph < q_; ++ph) {
      const double frac = static_cast<double>(ph) / static_cast<double>(q_);
      for (std::size_t i = 0; i < taps_; ++i) {
        const double n_rel = static_cast<double>(static_cast<std::int64_t>(i) - K + 1);  // n - floor(u)
        phases_[static_cast<std::size_t>(ph) * taps_ + i] = kernel(frac - n_rel);
      }
    }
  }
}

double Resampler::kernel(double x) const noexcept {
  const double u = x / half_width_;
  const double sq = u * u;
  if (sq >= 1.0) return 0.0;
  const double pos = sq * static_cast<double>(kWindowTable);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  const double w = i >= kWindowTable ? window_[kWindowTable] : window_[i] + f * (window_[i + 1] - window_[i]);
  const double a = 2.0 * std::numbers::pi * fc_ * x;
  const double sinc = std::abs(a) < 1e-12 ? 1.0 : std::sin(a) / a;
  return 2.0 * fc_ * sinc * w;
}

void Resampler::read(std::size_t j0, std::size_t n, double* out) const {
  if (j0 + n > n_out_) throw std::logic_error("Resampler::read beyond the end");
  const auto K = static_cast<std::int64_t>(taps_ / 2);
  const auto n_in = static_cast<std::int64_t>(x_.size());
  for (std::size_t k = 0; k < n; ++k) {
    const auto j = static_cast<std::int64_t>(j0 + k);
    std::int64_t base = 0;
    const double* h = nullptr;
    double frac = 0.0;
    if (q_ > 0) {
      base = (j * p_) / q_;
      h = phases_.data() + static_cast<std::size_t>((j * p_) % q_) * taps_;
    } else {
      const double u = static_cast<double>(j) * ratio_;
      base = static_cast<std::int64_t>(std::floor(u));
      frac = u - static_cast<double>(base);
    }
    // Taps n = base - K + 1 + i, i in [0, taps), clipped to the record.
    const std::int64_t first = base - K + 1;
    const std::int64_t lo = std::max<std::int64_t>(0, -first);
    const std::int64_t hi = std::min<std::int64_t>(static_cast<std::int64_t>(taps_), n_in - first);
    double y = 0.0;
    if (hi > lo && h) {  // a dot product (Eigen's, vectorized)
      y = Eigen::Map<const Eigen::VectorXd>(h + lo, hi - lo)
              .dot(Eigen::Map<const Eigen::VectorXd>(x_.data() + first + lo, hi - lo));
    } else {
      for (std::int64_t i = lo; i < hi; ++i)
        y += kernel(frac - static_cast<double>(i - K + 1)) * x_[static_cast<std::size_t>(first + i)];
    }
    out[k] = y;
  }
}

std::vector<double> resample(std::span<const double> x, double fs_in, double fs_out) {
  const Resampler r(x, fs_in, fs_out);
  std::vector<double> y(r.size());
  r.read(0, y.size(), y.data());
  return y;
}

FourierAmplitude fourier_amplitude_spectrum(std::span<const double> x, double dt) {
  if (x.empty()) return {};
  if (x.size() == 1) return FourierAmplitude{{0.0}, {dt * std::abs(x[0])}};
  Fft& fft = thread_fft();  // a record's length is transformed again and again (suites)
  // Zero padding to a fast length samples the same spectrum more finely.
  std::vector<double> xs(x.begin(), x.end());
  xs.resize(fast_fft_length(x.size()), 0.0);
  std::vector<cd> X;
  fft.forward_real(xs, X);
  FourierAmplitude out;
  const std::size_t n = xs.size();
  for (std::size_t k = 0; k <= n / 2; ++k) {
    out.f_hz.push_back(static_cast<double>(k) / (static_cast<double>(n) * dt));
    out.amplitude.push_back(dt * std::abs(X[k]));
  }
  return out;
}

FourierAmplitude smoothed_fourier_amplitude(std::span<const double> x, double dt, double octaves) {
  FourierAmplitude F = fourier_amplitude_spectrum(x, dt);
  F.amplitude = octave_smooth(F.f_hz, F.amplitude, octaves);
  return F;
}

std::vector<double> octave_smooth(const std::vector<double>& f, const std::vector<double>& a, double octaves) {
  if (f.size() != a.size()) throw std::invalid_argument("octave_smooth: grids differ in length");
  std::vector<double> prefix(a.size() + 1, 0.0);
  for (std::size_t k = 0; k < a.size(); ++k) prefix[k + 1] = prefix[k] + a[k];
  std::vector<double> out(a);
  const double half = std::pow(2.0, 0.5 * octaves);
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (!(f[k] > 0.0)) continue;
    while (lo < k && f[lo] < f[k] / half) ++lo;
    if (hi < k) hi = k;
    while (hi + 1 < f.size() && f[hi + 1] <= f[k] * half) ++hi;
    out[k] = (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi + 1 - lo);
  }
  return out;
}

FrfEstimate h1_estimate(std::span<const double> x, std::span<const double> y, double fs, std::size_t L) {
  if (x.size() != y.size()) throw std::invalid_argument("h1_estimate: input and output differ in length");
  if (L < 8 || x.size() < L) throw std::invalid_argument("h1_estimate: the signals are shorter than one segment");
  std::vector<double> w(L);
  for (std::size_t i = 0; i < L; ++i)
    w[i] = 0.5 - 0.5 * std::cos(kTwoPi * static_cast<double>(i) / static_cast<double>(L));
  // Each windowed segment zero-padded to a fast length F >= L (F = L when L's prime
  // factors are 2, 3 and 5): the same spectrum sampled at k fs / F, at the cost of a power
  // of two whatever L is.
  const std::size_t F = fast_fft_length(L);
  const std::size_t hop = L / 2, nb = F / 2 + 1;
  std::vector<cd> sxy(nb, 0.0);
  std::vector<double> sxx(nb, 0.0), syy(nb, 0.0);
  Fft fft;
  std::vector<double> xs(F, 0.0), ys(F, 0.0);
  std::vector<cd> X, Y;
  int m = 0;
  for (std::size_t start = 0; start + L <= x.size(); start += hop, ++m) {
    for (std::size_t i = 0; i < L; ++i) {
      xs[i] = w[i] * x[start + i];
      ys[i] = w[i] * y[start + i];
    }
    fft.forward_real(xs, X);
    fft.forward_real(ys, Y);
    for (std::size_t k = 0; k < nb; ++k) {
      sxy[k] += std::conj(X[k]) * Y[k];
      sxx[k] += std::norm(X[k]);
      syy[k] += std::norm(Y[k]);
    }
  }
  FrfEstimate e;
  e.segments = m;
  double w2 = 0.0;
  for (double wi : w) w2 += wi * wi;
  for (std::size_t k = 0; k < nb; ++k) {
    const double one_sided = k == 0 || 2 * k == F ? 1.0 : 2.0;
    e.input_psd.push_back(one_sided * sxx[k] / (static_cast<double>(m) * w2 * fs));
    e.f_hz.push_back(static_cast<double>(k) * fs / static_cast<double>(F));
    e.h.push_back(sxx[k] > 0.0 ? sxy[k] / sxx[k] : cd(0.0));
    e.coherence.push_back(sxx[k] > 0.0 && syy[k] > 0.0 ? std::norm(sxy[k]) / (sxx[k] * syy[k]) : 0.0);
  }
  return e;
}

std::vector<FrfEstimate> h1_estimate(std::span<const std::span<const double>> inputs, std::span<const double> y,
                                     double fs, std::size_t L) {
  const std::size_t m = inputs.size();
  if (m == 0) throw std::invalid_argument("h1_estimate: no input");
  for (const auto& x : inputs)
    if (x.size() != y.size()) throw std::invalid_argument("h1_estimate: an input and the output differ in length");
  if (L < 8 || y.size() < L) throw std::invalid_argument("h1_estimate: the signals are shorter than one segment");
  std::vector<double> w(L);
  for (std::size_t i = 0; i < L; ++i)
    w[i] = 0.5 - 0.5 * std::cos(kTwoPi * static_cast<double>(i) / static_cast<double>(L));
  const std::size_t F = fast_fft_length(L);  // zero-padded, as above
  const std::size_t hop = L / 2, nb = F / 2 + 1;
  const auto M = static_cast<Eigen::Index>(m);
  std::vector<Eigen::MatrixXcd> sxx(nb, Eigen::MatrixXcd::Zero(M, M));
  std::vector<Eigen::VectorXcd> sxy(nb, Eigen::VectorXcd::Zero(M));
  std::vector<double> syy(nb, 0.0), buf(F, 0.0);
  Fft fft;
  std::vector<std::vector<cd>> X(m);
  std::vector<cd> Y;
  int segs = 0;
  for (std::size_t start = 0; start + L <= y.size(); start += hop, ++segs) {
    for (std::size_t j = 0; j < m; ++j) {
      for (std::size_t i = 0; i < L; ++i) buf[i] = w[i] * inputs[j][start + i];
      fft.forward_real(buf, X[j]);
    }
    for (std::size_t i = 0; i < L; ++i) buf[i] = w[i] * y[start + i];
    fft.forward_real(buf, Y);
    for (std::size_t k = 0; k < nb; ++k) {
      for (std::size_t a = 0; a < m; ++a) {
        const auto ia = static_cast<Eigen::Index>(a);
        sxy[k](ia) += std::conj(X[a][k]) * Y[k];
        for (std::size_t b = 0; b < m; ++b) sxx[k](ia, static_cast<Eigen::Index>(b)) += std::conj(X[a][k]) * X[b][k];
      }
      syy[k] += std::norm(Y[k]);
    }
  }
  double w2 = 0.0;
  for (double wi : w) w2 += wi * wi;
  std::vector<FrfEstimate> out(m);
  for (FrfEstimate& e : out) e.segments = segs;
  for (std::size_t k = 0; k < nb; ++k) {
    const double one_sided = k == 0 || 2 * k == F ? 1.0 : 2.0;
    const Eigen::FullPivLU<Eigen::MatrixXcd> lu(sxx[k]);
    const bool ok = lu.rank() == M;
    const Eigen::VectorXcd h = ok ? Eigen::VectorXcd(lu.solve(sxy[k])) : Eigen::VectorXcd::Zero(M);
    // Multiple coherence: the share of S_yy the inputs explain, S_xy^H H / S_yy.
    const double coh = ok && syy[k] > 0.0 ? std::min(1.0, std::max(0.0, sxy[k].dot(h).real() / syy[k])) : 0.0;
    for (std::size_t j = 0; j < m; ++j) {
      FrfEstimate& e = out[j];
      const auto ij = static_cast<Eigen::Index>(j);
      e.f_hz.push_back(static_cast<double>(k) * fs / static_cast<double>(F));
      e.h.push_back(h(ij));
      e.coherence.push_back(coh);
      e.input_psd.push_back(one_sided * sxx[k](ij, ij).real() / (static_cast<double>(segs) * w2 * fs));
    }
  }
  return out;
}

std::vector<double> band_limited_noise(std::size_t n, double fs, double f_lo, double f_hi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = g(rng);
  Fft fft;
  std::vector<cd> X;
  fft.forward_real(x, X);
  for (std::size_t k = 0; k < X.size(); ++k) {
    const double f = static_cast<double>(k) * fs / static_cast<double>(n);
    if (f < f_lo || f > f_hi) X[k] = 0.0;
  }
  fft.inverse_real(X, n, x);
  double ss = 0.0;
  for (double v : x) ss += v * v;
  const double rms = std::sqrt(ss / static_cast<double>(n));
  if (rms > 0.0)
    for (double& v : x) v /= rms;
  return x;
}

void integrate_periodic(std::span<const double> a, double fs, std::vector<double>* v, std::vector<double>* d) {
  const std::size_t n = a.size();
  if (n == 0) {
    v->clear();
    d->clear();
    return;
  }
  Fft fft;
  std::vector<cd> A;
  fft.forward_real(a, A);
  std::vector<cd> V(A.size()), D(A.size());
  for (std::size_t k = 1; k < A.size(); ++k) {
    if (n % 2 == 0 && k == n / 2) continue;  // the Nyquist bin: its integral is not real
    const double w = kTwoPi * static_cast<double>(k) * fs / static_cast<double>(n);
    V[k] = A[k] / cd(0.0, w);
    D[k] = V[k] / cd(0.0, w);
  }
  fft.inverse_real(V, n, *v);
  fft.inverse_real(D, n, *d);
}

}  // namespace shakearray
