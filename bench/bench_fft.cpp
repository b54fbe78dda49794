// The cost of an FFT by its length (core/fft.hpp), each timed with its plan made (the least
// of 5 runs), against the power of two above it:
//   - where the length is free (a spectral segment, a correlation), the transform of the
//     fast length F = fast_fft_length(n) that the project pads to: issue 32's target, no
//     length costs more than twice the power of two;
//   - an exact length-n DFT (periodic signals), by Bluestein where n has a prime factor
//     above 13: reported, not targeted (two transforms of at least 2n - 1 points).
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
  for (int trial = 0; trial < 5; ++trial) {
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
    double padded_worst = 0.0, exact_worst = 0.0, exact_sum = 0.0;
    std::size_t padded_n = 0, exact_n = 0, count = 0, exact_count = 0;
    const std::size_t step = top > 10000 ? 17 : 3;
    for (std::size_t n = top / 2 + 1; n <= top; n += step) {
      Fft one;  // a plan of its own, as a run of one length has
      const double padded = seconds_per_transform(one, shakearray::fast_fft_length(n)) / pow2;
      ++count;
      if (padded > padded_worst) {
        padded_worst = padded;
        padded_n = n;
      }
      if (count % 5 != 1) continue;  // the exact DFT on every fifth of those lengths
      const double exact = seconds_per_transform(one, n) / pow2;
      exact_sum += exact;
      ++exact_count;
      if (exact > exact_worst) {
        exact_worst = exact;
        exact_n = n;
      }
    }
    std::printf("fft (%zu, %zu], the power of two %.1f us: padded to a fast length, %zu lengths, worst %.2f x (n = %zu, "
                "F = %zu); exact by Bluestein where needed, %zu lengths, mean %.2f x, worst %.2f x (n = %zu)\n",
                top / 2, top, 1e6 * pow2, count, padded_worst, padded_n, shakearray::fast_fft_length(padded_n), exact_count,
                exact_sum / static_cast<double>(std::max<std::size_t>(exact_count, 1)), exact_worst, exact_n);
    CHECK(padded_worst <= 2.0);  // the target
  }
}

}  // namespace
