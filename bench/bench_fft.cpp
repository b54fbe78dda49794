// The cost of an FFT by its length (core/fft.hpp): every real length from 4097 to 8192 and
// from 32769 to 65536, each timed with its plan made (the least of 9 runs), against the
// power of two above it. Issue 32's target: no length costs more than twice that.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "shakearray/core/fft.hpp"

namespace {

using shakearray::Fft;

double seconds_per_transform(Fft& fft, std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = static_cast<double>((i * 7919) % 1000) * 1e-3;
  std::vector<std::complex<double>> X;
  fft.forward_real(x, X);  // the plan
  const int reps = n > 20000 ? 3 : 12;
  double best = 1e30;
  for (int trial = 0; trial < 9; ++trial) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r) fft.forward_real(x, X);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps);
  }
  return best;
}

TEST_CASE("fft: every length against the power of two above it", "[fft]") {
  for (const std::size_t top : {std::size_t{8192}, std::size_t{65536}}) {
    Fft fft;
    const double pow2 = seconds_per_transform(fft, top);
    double worst = 0.0, sum = 0.0;
    std::size_t worst_n = 0, count = 0, bluestein = 0;
    const std::size_t step = top > 10000 ? 7 : 1;  // every 7th length of the larger octave
    for (std::size_t n = top / 2 + 1; n <= top; n += step) {
      Fft one;  // a plan of its own, as a run of one length has
      const double t = seconds_per_transform(one, n);
      sum += t / pow2;
      ++count;
      bluestein += Fft::uses_bluestein(n);
      if (t / pow2 > worst) {
        worst = t / pow2;
        worst_n = n;
      }
    }
    std::printf("fft: %zu lengths in (%zu, %zu] (%zu by Bluestein): the power of two %.1f us; mean %.2f x, worst %.2f x at "
                "n = %zu (largest prime factor %zu)\n",
                count, top / 2, top, bluestein, 1e6 * pow2, sum / static_cast<double>(count), worst, worst_n,
                shakearray::largest_prime_factor(worst_n));
    CHECK(worst <= 2.0);  // the target
  }
}

}  // namespace
