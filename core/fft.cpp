#include "shakearray/core/fft.hpp"

#include <kissfft/kissfft.hh>

#include <algorithm>
#include <cstdint>
#include <numbers>
#include <stdexcept>

namespace shakearray {

using cd = Fft::cd;

std::size_t largest_prime_factor(std::size_t n) noexcept {
  if (n <= 1) return 1;
  std::size_t largest = 1;
  for (std::size_t p = 2; p * p <= n; p += p == 2 ? 1 : 2)
    while (n % p == 0) {
      largest = p;
      n /= p;
    }
  return n > 1 ? n : largest;
}

std::size_t fast_fft_length(std::size_t n) {
  for (std::size_t m = std::max<std::size_t>(n, 1);; ++m) {
    std::size_t r = m;
    for (std::size_t p : {2u, 3u, 5u})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

Fft& thread_fft() {
  thread_local Fft fft;
  if (fft.plan_count() > kThreadFftPlans) fft = Fft();
  return fft;
}

bool Fft::uses_bluestein(std::size_t n) noexcept { return largest_prime_factor(n) > kMaxDirectRadix; }

// A complex transform of one length n: KISS FFT's, or Bluestein's over a fast length m.
struct Fft::Plan {
  std::size_t n = 0;
  std::unique_ptr<kissfft<double>> direct;  // when n's prime factors are all small
  // Bluestein: X_k = w_k sum_j (x_j w_j) conj(w_{k-j}), w_k = e^{-i pi k^2 / n}.
  std::size_t m = 0;
  const Plan* inner = nullptr;  // the direct plan of length m
  std::vector<cd> chirp;        // w_k, k < n
  std::vector<cd> spectrum;     // the DFT of conj(w) wrapped onto m points, over m
  std::vector<cd> split;        // for a real length 2n: e^{-i pi k / n}, k = 0..n
};

Fft::Fft() = default;
Fft::~Fft() = default;
Fft::Fft(Fft&&) noexcept = default;
Fft& Fft::operator=(Fft&&) noexcept = default;

Fft::Plan& Fft::plan(std::size_t n) {
  if (n == 0) throw std::invalid_argument("Fft: a transform of no samples");
  if (auto it = plans_.find(n); it != plans_.end()) return *it->second;
  auto p = std::make_unique<Plan>();
  p->n = n;
  if (!uses_bluestein(n)) {
    p->direct = std::make_unique<kissfft<double>>(n, false);
  } else {
    p->m = fast_fft_length(2 * n - 1);
    p->inner = &plan(p->m);
    p->chirp.resize(n);
    const std::uint64_t two_n = 2 * static_cast<std::uint64_t>(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint64_t q = (static_cast<std::uint64_t>(k) * k) % two_n;  // k^2 mod 2n: the chirp's period
      p->chirp[k] = std::polar(1.0, -std::numbers::pi * static_cast<double>(q) / static_cast<double>(n));
    }
    std::vector<cd> b(p->m, cd(0.0));
    b[0] = std::conj(p->chirp[0]);
    for (std::size_t j = 1; j < n; ++j) b[j] = b[p->m - j] = std::conj(p->chirp[j]);
    p->spectrum.resize(p->m);
    p->inner->direct->transform(b.data(), p->spectrum.data());
    for (cd& v : p->spectrum) v /= static_cast<double>(p->m);
  }
  return *plans_.emplace(n, std::move(p)).first->second;
}

namespace {
// out = DFT(in), unscaled; out and in distinct, each p.n long. a, b: scratch.
void transform(const Fft::Plan& p, const cd* in, cd* out, std::vector<cd>& a, std::vector<cd>& b) {
  if (p.direct) {
    p.direct->transform(in, out);
    return;
  }
  a.assign(p.m, cd(0.0));
  for (std::size_t k = 0; k < p.n; ++k) a[k] = in[k] * p.chirp[k];
  b.resize(p.m);
  p.inner->direct->transform(a.data(), b.data());
  // The inverse of the product, by conjugation: conj(DFT(conj(B S))).
  for (std::size_t j = 0; j < p.m; ++j) b[j] = std::conj(b[j] * p.spectrum[j]);
  p.inner->direct->transform(b.data(), a.data());
  for (std::size_t k = 0; k < p.n; ++k) out[k] = p.chirp[k] * std::conj(a[k]);
}
}  // namespace

void Fft::forward(std::span<const cd> x, std::vector<cd>& X) {
  X.resize(x.size());
  if (x.empty()) return;
  c_.assign(x.begin(), x.end());  // x may alias X
  transform(plan(x.size()), c_.data(), X.data(), a_, b_);
}

void Fft::inverse(std::span<const cd> X, std::vector<cd>& x) {
  const std::size_t n = X.size();
  x.resize(n);
  if (n == 0) return;
  c_.resize(n);
  for (std::size_t k = 0; k < n; ++k) c_[k] = std::conj(X[k]);
  d_.resize(n);
  transform(plan(n), c_.data(), d_.data(), a_, b_);
  const double s = 1.0 / static_cast<double>(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = std::conj(d_[k]) * s;
}

namespace {
const std::vector<cd>& split_twiddles(Fft::Plan& p) {  // p: the plan of the half length
  if (p.split.empty()) {
    const double N = 2.0 * static_cast<double>(p.n);
    p.split.resize(p.n + 1);
    for (std::size_t k = 0; k <= p.n; ++k)
      p.split[k] = std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>(k) / N);
  }
  return p.split;
}
}  // namespace

void Fft::forward_real(std::span<const double> x, std::vector<cd>& X) {
  const std::size_t N = x.size();
  if (N == 0) throw std::invalid_argument("Fft: a transform of no samples");
  if (N % 2 == 1) {
    c_.assign(x.begin(), x.end());
    X.resize(N);
    transform(plan(N), c_.data(), X.data(), a_, b_);
    X.resize(N / 2 + 1);
    return;
  }
  // Even N = 2n: z_j = x_2j + i x_2j+1, Z = DFT_n(z); E_k = (Z_k + conj Z_{n-k}) / 2 is the
  // even samples' DFT, O_k = (Z_k - conj Z_{n-k}) / 2i the odd ones', X_k = E_k + W^k O_k.
  const std::size_t n = N / 2;
  c_.resize(n);
  for (std::size_t j = 0; j < n; ++j) c_[j] = cd(x[2 * j], x[2 * j + 1]);
  d_.resize(n);
  Plan& half = plan(n);
  transform(half, c_.data(), d_.data(), a_, b_);
  const std::vector<cd>& W = split_twiddles(half);
  const std::vector<cd>& Z = d_;
  X.resize(n + 1);
  // Z is periodic in n: Z_n = Z_0 (bins 0 and n apart, so that the loop has no modulo).
  auto split = [&](std::size_t k, const cd& zk, const cd& znk_conj) {
    const cd e = 0.5 * (zk + znk_conj), o = cd(0.0, -0.5) * (zk - znk_conj);
    X[k] = e + W[k] * o;
  };
  split(0, Z[0], std::conj(Z[0]));
  for (std::size_t k = 1; k < n; ++k) split(k, Z[k], std::conj(Z[n - k]));
  split(n, Z[0], std::conj(Z[0]));
}

void Fft::inverse_real(std::span<const cd> X, std::size_t N, std::vector<double>& x) {
  if (N == 0) throw std::invalid_argument("Fft: a transform of no samples");
  if (X.size() != N / 2 + 1) throw std::invalid_argument("Fft: inverse_real needs n/2 + 1 bins");
  x.resize(N);
  if (N % 2 == 1) {
    std::vector<cd> full(N);
    full[0] = X[0].real();
    for (std::size_t k = 1; k <= N / 2; ++k) {
      full[k] = X[k];
      full[N - k] = std::conj(X[k]);
    }
    inverse(full, full);
    for (std::size_t j = 0; j < N; ++j) x[j] = full[j].real();
    return;
  }
  // The even split above run backwards: E_k = (X_k + conj X_{n-k}) / 2, O_k = (X_k - conj X_{n-k}) / 2W^k,
  // Z_k = E_k + i O_k, z = IDFT_n(Z).
  const std::size_t n = N / 2;
  Plan& half = plan(n);
  const std::vector<cd>& W = split_twiddles(half);
  auto bin = [&](std::size_t k) { return k == 0 || k == n ? cd(X[k].real()) : X[k]; };
  c_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const cd xk = bin(k), xnk = std::conj(bin(n - k));
    const cd e = 0.5 * (xk + xnk), o = 0.5 * (xk - xnk) * std::conj(W[k]);
    c_[k] = std::conj(e + cd(0.0, 1.0) * o);  // conjugated: the inverse by the forward transform
  }
  d_.resize(n);
  transform(half, c_.data(), d_.data(), a_, b_);
  const double s = 1.0 / static_cast<double>(n);
  for (std::size_t j = 0; j < n; ++j) {
    const cd v = std::conj(d_[j]) * s;
    x[2 * j] = v.real();
    x[2 * j + 1] = v.imag();
  }
}

}  // namespace shakearray
