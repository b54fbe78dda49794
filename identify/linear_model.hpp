#pragma once
// Linear models templated on the scalar, so that Ceres' Jets differentiate them exactly:
// a continuous single-input state space, its discretization at a record's sample rate,
// its simulation, and its frequency response.
//
// Discretization (Ts = 1 / fs of the record):
//   zoh  the input held constant between samples, as a digital loop's drive is:
//        exp([A B; 0 0] Ts) = [Phi G; 0 I],  x[k+1] = Phi x[k] + G u[k];
//   foh  the input linear between samples (a recorder's smooth channel, or a record not
//        sampled on the controller's clock):
//        exp([A B 0; 0 0 I; 0 0 0] with the first row scaled by Ts) = [Phi G1 G2; 0 I I; 0 0 I],
//        x[k+1] = Phi x[k] + G1 u[k] + G2 (u[k+1] - u[k]).
// The exponential is a scaling-and-squaring Taylor series (order 14, the scaled matrix's
// norm below 1/2: truncation below 1e-19) of the augmented matrix after a diagonal
// similarity that balances it (core's balancing_scale on the values, the same scale
// applied to the derivatives), because hydraulic loops mix entries 16 decades apart.
//
// A pure input delay tau = (m + phi) Ts is m whole samples and a linear interpolation
// phi between the two, u_tau[k] = (1 - phi) u[k - m] + phi u[k - m - 1] (the foh reading of
// the delayed input); the samples before the record are zero.

#include <ceres/jet.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <vector>

#include "shakearray/core/state_space.hpp"

namespace shakearray::identify {

template <class T>
using MatrixT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
template <class T>
using VectorT = Eigen::Matrix<T, Eigen::Dynamic, 1>;

enum class Hold { kZoh, kFoh };

/// x' = A x + B u, y = C x + D u, one input.
template <class T>
struct LinearModelT {
  MatrixT<T> A, B, C, D;  // B: n x 1, C: p x n, D: p x 1
};

inline double value_of(double v) { return v; }
template <class T, int N>
double value_of(const ceres::Jet<T, N>& v) {
  return v.a;
}

template <class T>
MatrixT<T> expm(const MatrixT<T>& M) {
  const Eigen::Index n = M.rows();
  Eigen::MatrixXd Mv(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) Mv(i, j) = value_of(M(i, j));
  const Eigen::VectorXd d = balancing_scale(Mv);  // D^-1 M D is balanced
  MatrixT<T> B(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) B(i, j) = M(i, j) * (d(j) / d(i));
  double norm = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double row = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) row += std::abs(value_of(B(i, j)));
    norm = std::max(norm, row);
  }
  int s = 0;
  while (norm > 0.5) norm *= 0.5, ++s;
  B *= T(std::ldexp(1.0, -s));
  MatrixT<T> E = MatrixT<T>::Identity(n, n), term = MatrixT<T>::Identity(n, n);
  for (int k = 1; k <= 14; ++k) {
    term = (term * B) / T(static_cast<double>(k));
    E += term;
  }
  for (int k = 0; k < s; ++k) E = (E * E).eval();
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) E(i, j) *= T(d(i) / d(j));
  return E;
}

template <class T>
struct DiscreteModelT {
  MatrixT<T> Phi, G1, G2, C, D;  // G2 empty for zoh
};

template <class T>
DiscreteModelT<T> discretize(const LinearModelT<T>& m, double ts, Hold hold) {
  const Eigen::Index n = m.A.rows();
  const Eigen::Index na = n + (hold == Hold::kZoh ? 1 : 2);
  MatrixT<T> M = MatrixT<T>::Zero(na, na);
  M.topLeftCorner(n, n) = m.A * T(ts);
  M.block(0, n, n, 1) = m.B * T(ts);
  if (hold == Hold::kFoh) M(n, n + 1) = T(1.0);
  const MatrixT<T> E = expm<T>(M);
  DiscreteModelT<T> d;
  d.Phi = E.topLeftCorner(n, n);
  d.G1 = E.block(0, n, n, 1);
  if (hold == Hold::kFoh) d.G2 = E.block(0, n + 1, n, 1);
  d.C = m.C;
  d.D = m.D;
  return d;
}

/// The delayed input (see the header); tau >= 0 in seconds.
template <class T>
std::vector<T> delayed_input(const std::vector<double>& u, double ts, const T& tau) {
  const double steps = value_of(tau) / ts;
  const auto m = static_cast<long>(std::floor(steps));
  const T phi = tau / T(ts) - T(static_cast<double>(m));
  std::vector<T> out(u.size(), T(0.0));
  for (std::size_t k = 0; k < u.size(); ++k) {
    const long i0 = static_cast<long>(k) - m, i1 = i0 - 1;
    const double a = i0 >= 0 && i0 < static_cast<long>(u.size()) ? u[static_cast<std::size_t>(i0)] : 0.0;
    const double b = i1 >= 0 && i1 < static_cast<long>(u.size()) ? u[static_cast<std::size_t>(i1)] : 0.0;
    out[k] = T(a) + phi * T(b - a);
  }
  return out;
}

inline bool is_exact_zero(double v) { return v == 0.0; }
template <class T, int N>
bool is_exact_zero(const ceres::Jet<T, N>& v) {
  return v.a == 0.0 && v.v.isZero(0.0);
}

/// Simulates from rest; output j at sample k is out[j * samples + k]. The products skip
/// the entries that are exactly zero (a cascade's Phi is block triangular).
template <class T, class U>
void simulate(const DiscreteModelT<T>& d, const std::vector<U>& u, std::vector<T>* out) {
  const auto n = static_cast<std::size_t>(d.Phi.rows()), p = static_cast<std::size_t>(d.C.rows());
  const std::size_t N = u.size();
  struct Entry {
    std::size_t col;
    T coef;
  };
  auto sparse = [](const MatrixT<T>& M) {
    std::vector<std::vector<Entry>> rows(static_cast<std::size_t>(M.rows()));
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      for (Eigen::Index j = 0; j < M.cols(); ++j)
        if (!is_exact_zero(M(i, j))) rows[static_cast<std::size_t>(i)].push_back({static_cast<std::size_t>(j), M(i, j)});
    return rows;
  };
  const auto phi = sparse(d.Phi), c = sparse(d.C);
  const bool foh = d.G2.size() > 0;
  out->assign(p * N, T(0.0));
  std::vector<T> x(n, T(0.0)), next(n, T(0.0));
  for (std::size_t k = 0; k < N; ++k) {
    const T uk = T(u[k]);
    for (std::size_t j = 0; j < p; ++j) {
      T y = d.D(static_cast<Eigen::Index>(j), 0) * uk;
      for (const Entry& e : c[j]) y += e.coef * x[e.col];
      (*out)[j * N + k] = y;
    }
    if (k + 1 == N) break;
    const T du = foh ? T(u[k + 1]) - uk : T(0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      T v = d.G1(r, 0) * uk;
      if (foh) v += d.G2(r, 0) * du;
      for (const Entry& e : phi[i]) v += e.coef * x[e.col];
      next[i] = v;
    }
    x.swap(next);
  }
}

/// A complex number over any scalar (std::complex does not take Jets).
template <class T>
struct Cx {
  T re, im;
  Cx() : re(0.0), im(0.0) {}
  Cx(T r, T i = T(0.0)) : re(r), im(i) {}
  friend Cx operator+(const Cx& a, const Cx& b) { return {a.re + b.re, a.im + b.im}; }
  friend Cx operator-(const Cx& a, const Cx& b) { return {a.re - b.re, a.im - b.im}; }
  friend Cx operator*(const Cx& a, const Cx& b) { return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re}; }
  friend Cx operator/(const Cx& a, const Cx& b) {
    const T den = b.re * b.re + b.im * b.im;
    return {(a.re * b.re + a.im * b.im) / den, (a.im * b.re - a.re * b.im) / den};
  }
  [[nodiscard]] std::complex<double> value() const { return {value_of(re), value_of(im)}; }
};

/// e^{-j w tau}.
template <class T>
Cx<T> delay_factor(double w, const T& tau) {
  using std::cos;
  using std::sin;
  return {cos(T(w) * tau), -sin(T(w) * tau)};
}

/// The frequency response of the hold at omega [rad/s] between the record's input samples
/// and its output samples, besides the model's own: zoh (a staircase input, a digital
/// loop's drive) (1 - e^{-j w Ts}) / (j w Ts); foh 1 (a band-limited input, whose samples
/// relate to the output's by the model's continuous FRF; the triangle hold of the time
/// domain approximates that).
inline std::complex<double> hold_response(double omega, double ts, Hold hold) {
  const double x = omega * ts;
  if (x == 0.0 || hold == Hold::kFoh) return 1.0;
  return (1.0 - std::exp(std::complex<double>(0.0, -x))) / std::complex<double>(0.0, x);
}

/// The frequency response of a zero-order-hold discrete model at z = e^{j omega ts}, per
/// output: C (z I - Phi)^-1 G1 + D, by Gaussian elimination with partial pivoting over Cx<T>
/// (exact for a staircase input, aliasing included, which the continuous FRF times the
/// hold's response is not).
template <class T>
std::vector<Cx<T>> zoh_frf(const DiscreteModelT<T>& d, double omega_ts) {
  using std::cos;
  using std::sin;
  const auto n = static_cast<std::size_t>(d.Phi.rows()), p = static_cast<std::size_t>(d.C.rows());
  // [z I - Phi | G1], n x (n + 1), row-major.
  std::vector<Cx<T>> a(n * (n + 1));
  const Cx<T> z(T(cos(omega_ts)), T(sin(omega_ts)));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j)
      a[i * (n + 1) + j] = Cx<T>(T(0.0) - d.Phi(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
    a[i * (n + 1) + i] = a[i * (n + 1) + i] + z;
    a[i * (n + 1) + n] = Cx<T>(d.G1(static_cast<Eigen::Index>(i), 0));
  }
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t pivot = c;
    double best = -1.0;
    for (std::size_t r = c; r < n; ++r) {
      const double m = std::abs(a[r * (n + 1) + c].value());
      if (m > best) {
        best = m;
        pivot = r;
      }
    }
    if (pivot != c)
      for (std::size_t j = c; j <= n; ++j) std::swap(a[c * (n + 1) + j], a[pivot * (n + 1) + j]);
    for (std::size_t r = c + 1; r < n; ++r) {
      const Cx<T> f = a[r * (n + 1) + c] / a[c * (n + 1) + c];
      for (std::size_t j = c; j <= n; ++j) a[r * (n + 1) + j] = a[r * (n + 1) + j] - f * a[c * (n + 1) + j];
    }
  }
  std::vector<Cx<T>> x(n);
  for (std::size_t c = n; c-- > 0;) {
    Cx<T> v = a[c * (n + 1) + n];
    for (std::size_t j = c + 1; j < n; ++j) v = v - a[c * (n + 1) + j] * x[j];
    x[c] = v / a[c * (n + 1) + c];
  }
  std::vector<Cx<T>> y(p);
  for (std::size_t j = 0; j < p; ++j) {
    Cx<T> v(d.D(static_cast<Eigen::Index>(j), 0));
    for (std::size_t i = 0; i < n; ++i) v = v + Cx<T>(d.C(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i))) * x[i];
    y[j] = v;
  }
  return y;
}

/// w^2 / (s^2 + 2 z w s + w^2) at s = j omega (a unit-DC-gain second-order low pass).
template <class T>
Cx<T> second_order_lowpass(double omega, const T& w, const T& z) {
  return Cx<T>(w * w) / Cx<T>(w * w - T(omega * omega), T(2.0) * z * w * T(omega));
}

}  // namespace shakearray::identify
