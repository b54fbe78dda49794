#pragma once
// Discrete Fourier transforms of any length, for every FFT of the project.
//
// The transforms are KISS FFT's (Mark Borgerding; BSD-3-Clause; Debian's libkissfft-dev,
// its header-only C++ class kissfft<double>), chosen over FFTW for its licence: FFTW is
// GPL, and linking it would put this Apache-2.0 project and every user's plugin under the
// GPL. KISS FFT runs mixed radix 2, 3, 4 and 5 fast, and any other prime factor p with a
// generic butterfly of O(p) per sample; so on its own a prime length such as 8191 costs
// O(n^2). Here a length whose largest prime factor exceeds kMaxDirectRadix goes through
// Bluestein's chirp z-transform instead: the DFT as a convolution with the chirp
// e^{-i pi k^2 / n}, done by FFTs of a fast length M >= 2n - 1, in O(n log n) for every n.
// Real signals use the half-length complex transform and its split (real transforms).
//
// Conventions: forward X[k] = sum_j x[j] e^{-2 pi i j k / n}; the inverses are scaled by
// 1/n, so inverse(forward(x)) == x to rounding (as Eigen's FFT, which this replaces).
//
// A Fft object keeps its plans (twiddles, chirps and their spectra) per length, so reusing
// one object over equal lengths pays for a plan once; one object is not for use by two
// threads at once (its scratch buffers are its own), while separate objects are.

#include <complex>
#include <cstddef>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

namespace shakearray {

/// Largest prime factor that a length may have to be transformed directly by KISS FFT;
/// lengths with a larger prime factor go through Bluestein.
inline constexpr std::size_t kMaxDirectRadix = 13;

/// Smallest n' >= n whose only prime factors are 2, 3 and 5 (KISS FFT's fast radices),
/// for zero padding where the length is free (correlations, convolutions, amplitude spectra).
[[nodiscard]] std::size_t fast_fft_length(std::size_t n);

/// The largest prime factor of n (1 for n <= 1).
[[nodiscard]] std::size_t largest_prime_factor(std::size_t n) noexcept;

class Fft;

/// This thread's own Fft, shared by the calls on it that transform records of the same
/// lengths over and over (a suite's metrics, amplitude spectra): each length's plan is
/// made once per thread. It holds the plans of at most kThreadFftPlans lengths and starts
/// afresh past that, so that a sweep over many lengths does not grow it without bound. Not
/// to be held across a call that might itself use it.
[[nodiscard]] Fft& thread_fft();
inline constexpr std::size_t kThreadFftPlans = 16;

class Fft {
 public:
  using cd = std::complex<double>;
  Fft();
  ~Fft();
  Fft(Fft&&) noexcept;
  Fft& operator=(Fft&&) noexcept;
  Fft(const Fft&) = delete;
  Fft& operator=(const Fft&) = delete;

  /// Complex DFT of x into X (X resized to x.size()).
  void forward(std::span<const cd> x, std::vector<cd>& X);
  /// Inverse complex DFT, scaled by 1/n.
  void inverse(std::span<const cd> X, std::vector<cd>& x);
  /// Real DFT: the n/2 + 1 bins k = 0..n/2 of real x (n = x.size() >= 1); the others are
  /// their conjugates.
  void forward_real(std::span<const double> x, std::vector<cd>& X);
  /// Real signal of length n from its n/2 + 1 bins (X.size() == n/2 + 1), scaled by 1/n.
  /// The imaginary parts of bin 0 and, for even n, bin n/2 are ignored.
  void inverse_real(std::span<const cd> X, std::size_t n, std::vector<double>& x);

  /// Whether a complex transform of length n runs through Bluestein (its largest prime
  /// factor exceeds kMaxDirectRadix).
  [[nodiscard]] static bool uses_bluestein(std::size_t n) noexcept;

  struct Plan;  // defined in fft.cpp

  /// Lengths whose plans this object holds (a Bluestein length counts its inner one too).
  [[nodiscard]] std::size_t plan_count() const noexcept { return plans_.size(); }

 private:
  [[nodiscard]] Plan& plan(std::size_t n);
  std::unordered_map<std::size_t, std::unique_ptr<Plan>> plans_;
  std::vector<cd> a_, b_, c_, d_;  // scratch
};

}  // namespace shakearray
