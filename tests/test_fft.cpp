// The FFT of every length (core/fft.hpp) against the DFT summed directly in long double.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "shakearray/core/fft.hpp"

namespace shakearray {
namespace {

using cd = std::complex<double>;

std::vector<cd> direct_dft(const std::vector<cd>& x) {
  const std::size_t n = x.size();
  std::vector<std::complex<long double>> w(n);  // e^{-2 pi i m / n}
  for (std::size_t m = 0; m < n; ++m) {
    const long double a = -2.0L * std::numbers::pi_v<long double> * static_cast<long double>(m) / static_cast<long double>(n);
    w[m] = {std::cos(a), std::sin(a)};
  }
  std::vector<cd> X(n);
  for (std::size_t k = 0; k < n; ++k) {
    std::complex<long double> s = 0.0L;
    for (std::size_t j = 0; j < n; ++j) s += std::complex<long double>(x[j].real(), x[j].imag()) * w[(j * k) % n];
    X[k] = cd(static_cast<double>(s.real()), static_cast<double>(s.imag()));
  }
  return X;
}

double max_error(const std::vector<cd>& a, const std::vector<cd>& b) {
  double e = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) e = std::max(e, std::abs(a[k] - b[k]));
  return e;
}

std::vector<double> noise(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::vector<double> x(n);
  for (double& v : x) v = g(rng);
  return x;
}

// Lengths direct (small radices), generic radix (7, 11, 13) and Bluestein (primes, 17 x 2^k).
const std::size_t kLengths[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 16, 17, 19, 23, 31, 34, 61, 64, 97, 100,
                                127, 128, 136, 210, 251, 256, 500, 509, 1000, 1021, 1024, 1031, 2047};

TEST(Fft, EqualsTheDftSummedDirectlyForEveryKindOfLength) {
  Fft fft;
  for (std::size_t n : kLengths) {
    const std::vector<double> re = noise(n, 1), im = noise(n, 2);
    std::vector<cd> x(n);
    for (std::size_t j = 0; j < n; ++j) x[j] = cd(re[j], im[j]);
    const std::vector<cd> want = direct_dft(x);
    std::vector<cd> X;
    fft.forward(x, X);
    // Rounding of an O(n log n) transform: a few ulps of the transform's scale sqrt(n).
    const double tol = 1e-13 * std::sqrt(static_cast<double>(n)) * std::log2(2.0 * static_cast<double>(n));
    EXPECT_LT(max_error(X, want), tol) << "n = " << n << (Fft::uses_bluestein(n) ? " (Bluestein)" : "");
    std::vector<cd> back;
    fft.inverse(X, back);
    EXPECT_LT(max_error(back, x), 1e-14 * std::log2(2.0 * static_cast<double>(n))) << "n = " << n;
  }
}

TEST(Fft, RealTransformsAreTheComplexOnesHalfSpectrumEvenAndOdd) {
  Fft fft;
  for (std::size_t n : kLengths) {
    const std::vector<double> x = noise(n, 3);
    const std::vector<cd> want = direct_dft(std::vector<cd>(x.begin(), x.end()));
    std::vector<cd> X;
    fft.forward_real(x, X);
    ASSERT_EQ(X.size(), n / 2 + 1) << n;
    const double tol = 1e-13 * std::sqrt(static_cast<double>(n)) * std::log2(2.0 * static_cast<double>(n));
    for (std::size_t k = 0; k <= n / 2; ++k) EXPECT_LT(std::abs(X[k] - want[k]), tol) << "n = " << n << ", k = " << k;
    std::vector<double> back;
    fft.inverse_real(X, n, back);
    ASSERT_EQ(back.size(), n);
    for (std::size_t j = 0; j < n; ++j) EXPECT_NEAR(back[j], x[j], 1e-14 * std::log2(2.0 * static_cast<double>(n))) << n;
  }
}

TEST(Fft, APrimeLengthGoesThroughBluesteinAndACompositeOneDoesNot) {
  EXPECT_TRUE(Fft::uses_bluestein(8191));
  EXPECT_TRUE(Fft::uses_bluestein(17 * 1024));
  EXPECT_FALSE(Fft::uses_bluestein(8192));
  EXPECT_FALSE(Fft::uses_bluestein(3 * 5 * 7 * 11 * 13));
  EXPECT_EQ(largest_prime_factor(8191), 8191u);
  EXPECT_EQ(largest_prime_factor(2 * 2 * 3 * 97), 97u);
  EXPECT_EQ(fast_fft_length(8191), 8192u);
  EXPECT_EQ(fast_fft_length(1001), 1024u);
  EXPECT_EQ(fast_fft_length(961), 972u);  // 2^2 3^5
}

TEST(Fft, ASineLandsInItsBinAtAPrimeLength) {
  // A cosine of 5 cycles over n = 8191 samples: n/2 at bin 5, nothing elsewhere.
  const std::size_t n = 8191;
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j)
    x[j] = std::cos(2.0 * std::numbers::pi * 5.0 * static_cast<double>(j) / static_cast<double>(n));
  Fft fft;
  std::vector<cd> X;
  fft.forward_real(x, X);
  EXPECT_NEAR(X[5].real(), n / 2.0, 1e-9);
  EXPECT_NEAR(X[5].imag(), 0.0, 1e-9);
  double rest = 0.0;
  for (std::size_t k = 0; k < X.size(); ++k)
    if (k != 5) rest = std::max(rest, std::abs(X[k]));
  EXPECT_LT(rest, 1e-9);
}

TEST(Fft, RefusesATransformOfNothing) {
  Fft fft;
  std::vector<cd> X;
  EXPECT_THROW(fft.forward_real(std::vector<double>{}, X), std::invalid_argument);
}

}  // namespace
}  // namespace shakearray
