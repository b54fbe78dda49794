#include "shakearray/core/signal.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unsupported/Eigen/FFT>

namespace shakearray {

namespace {
using cd = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}  // namespace

std::size_t fft_friendly_length(std::size_t min_n) {
  for (std::size_t n = std::max<std::size_t>(min_n, 1);; ++n) {
    std::size_t m = n;
    for (std::size_t p : {2u, 3u, 5u})
      while (m % p == 0) m /= p;
    if (m == 1) return n;
  }
}

std::vector<double> resample(std::span<const double> x, double fs_in, double fs_out) {
  if (x.empty()) return {};
  if (!(fs_in > 0.0) || !(fs_out > 0.0)) throw std::invalid_argument("resample: sample rates must be > 0");
  // 1. Band-limit to what both rates hold and upsample by 2^k in the frequency domain,
  //    to a rate of at least 4 fs_out (FFT lengths stay 2-3-5 smooth).
  const std::size_t n_in = fft_friendly_length(x.size() + 4);
  std::size_t up = 1;
  while (fs_in * static_cast<double>(up) < 4.0 * fs_out) up *= 2;
  const std::size_t n_up = n_in * up;
  const double fs_up = fs_in * static_cast<double>(up);
  const double band = 0.5 * std::min(fs_in, fs_out);
  std::vector<double> padded(x.begin(), x.end());
  padded.resize(n_in, 0.0);
  Eigen::FFT<double> fft;
  std::vector<cd> X;
  fft.fwd(X, padded);
  std::vector<cd> Y(n_up, cd(0.0));
  for (std::size_t k = 0; k <= n_in / 2; ++k) {
    const double f = static_cast<double>(k) * fs_in / static_cast<double>(n_in);
    if (f >= band) break;
    Y[k] = X[k];
    if (k > 0) Y[n_up - k] = X[n_in - k];
  }
  std::vector<double> y;
  fft.inv(y, Y);
  for (double& v : y) v *= static_cast<double>(up);
  // 2. Four-point cubic (Catmull-Rom) interpolation onto the output grid; at >= 4x
  //    oversampling of a band-limited signal its error is small (see signal.hpp).
  const auto n_out = static_cast<std::size_t>(std::floor(static_cast<double>(x.size() - 1) * fs_out / fs_in)) + 1;
  std::vector<double> out(n_out);
  auto at = [&](long i) { return (i < 0 || i >= static_cast<long>(y.size())) ? 0.0 : y[static_cast<std::size_t>(i)]; };
  for (std::size_t j = 0; j < n_out; ++j) {
    const double pos = static_cast<double>(j) * fs_up / fs_out;
    const auto i = static_cast<long>(std::floor(pos));
    const double t = pos - static_cast<double>(i);
    const double p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
    out[j] = p1 + 0.5 * t * (p2 - p0 + t * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + t * (3.0 * (p1 - p2) + p3 - p0)));
  }
  return out;
}

FourierAmplitude fourier_amplitude_spectrum(std::span<const double> x, double dt) {
  Eigen::FFT<double> fft;
  // Zero padding to a fast length samples the same spectrum more finely.
  std::vector<double> xs(x.begin(), x.end());
  xs.resize(fft_friendly_length(x.size()), 0.0);
  std::vector<cd> X;
  fft.fwd(X, xs);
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
  const std::size_t hop = L / 2, nb = L / 2 + 1;
  std::vector<cd> sxy(nb, 0.0);
  std::vector<double> sxx(nb, 0.0), syy(nb, 0.0);
  Eigen::FFT<double> fft;
  std::vector<double> xs(L), ys(L);
  std::vector<cd> X, Y;
  int m = 0;
  for (std::size_t start = 0; start + L <= x.size(); start += hop, ++m) {
    for (std::size_t i = 0; i < L; ++i) {
      xs[i] = w[i] * x[start + i];
      ys[i] = w[i] * y[start + i];
    }
    fft.fwd(X, xs);
    fft.fwd(Y, ys);
    for (std::size_t k = 0; k < nb; ++k) {
      sxy[k] += std::conj(X[k]) * Y[k];
      sxx[k] += std::norm(X[k]);
      syy[k] += std::norm(Y[k]);
    }
  }
  FrfEstimate e;
  e.segments = m;
  for (std::size_t k = 0; k < nb; ++k) {
    e.f_hz.push_back(static_cast<double>(k) * fs / static_cast<double>(L));
    e.h.push_back(sxx[k] > 0.0 ? sxy[k] / sxx[k] : cd(0.0));
    e.coherence.push_back(sxx[k] > 0.0 && syy[k] > 0.0 ? std::norm(sxy[k]) / (sxx[k] * syy[k]) : 0.0);
  }
  return e;
}

std::vector<double> band_limited_noise(std::size_t n, double fs, double f_lo, double f_hi, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = g(rng);
  Eigen::FFT<double> fft;
  std::vector<cd> X;
  fft.fwd(X, x);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t kk = k <= n / 2 ? k : n - k;
    const double f = static_cast<double>(kk) * fs / static_cast<double>(n);
    if (f < f_lo || f > f_hi) X[k] = 0.0;
  }
  fft.inv(x, X);
  double ss = 0.0;
  for (double v : x) ss += v * v;
  const double rms = std::sqrt(ss / static_cast<double>(n));
  if (rms > 0.0)
    for (double& v : x) v /= rms;
  return x;
}

void integrate_periodic(std::span<const double> a, double fs, std::vector<double>* v, std::vector<double>* d) {
  const std::size_t n = a.size();
  Eigen::FFT<double> fft;
  std::vector<double> as(a.begin(), a.end());
  std::vector<cd> A, V(n), D(n);
  fft.fwd(A, as);
  for (std::size_t k = 0; k < n; ++k) {
    const double kk = k <= n / 2 ? static_cast<double>(k) : static_cast<double>(k) - static_cast<double>(n);
    const double w = kTwoPi * kk * fs / static_cast<double>(n);
    if (k == 0 || (n % 2 == 0 && k == n / 2)) {
      V[k] = D[k] = 0.0;
      continue;
    }
    V[k] = A[k] / cd(0.0, w);
    D[k] = V[k] / cd(0.0, w);
  }
  fft.inv(*v, V);
  fft.inv(*d, D);
}

}  // namespace shakearray
