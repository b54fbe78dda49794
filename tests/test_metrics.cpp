// Tracking metrics against signals whose answers are known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "shakearray/core/metrics.hpp"
#include "shakearray/core/signal.hpp"

namespace shakearray {
namespace {

std::vector<double> chirp_like(double fs, std::size_t n, double shift_s = 0.0) {
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs - shift_s;
    x[k] = std::sin(2.0 * std::numbers::pi * (1.0 + 0.5 * t) * t) * std::exp(-0.05 * (t - 10.0) * (t - 10.0));
  }
  return x;
}

TEST(Metrics, ScaledCopyHasTheScaleAsItsErrors) {
  const auto r = chirp_like(1000.0, 20000);
  std::vector<double> x(r);
  for (double& v : x) v *= 1.1;
  const SignalTracking t = tracking(x, r, 1000.0);
  EXPECT_NEAR(t.nrms_error_percent, 10.0, 1e-9);
  EXPECT_NEAR(t.normalized_peak_error_percent, 10.0, 1e-9);
  EXPECT_NEAR(t.time_delay_ms, 0.0, 1e-3);
  EXPECT_NEAR(fas_error_percent(x, r, 1000.0, 0.4, 50.0), 10.0, 1e-9);
}

TEST(Metrics, ARunStoppedBeforeItsFirstRowHasMetricsAndNoSpectrum) {
  // A run that diverges at its first tick (a compensator's NaN) logs no row; its metrics
  // are still computed (they crashed in the FFT of nothing before).
  EXPECT_TRUE(fourier_amplitude_spectrum(std::vector<double>{}, 1e-3).f_hz.empty());
  MetricsAccumulator m(0.4, 50.0);
  std::vector<std::string> channels;
  for (int c = 0; c < kChannelsPerTable; ++c) channels.push_back(channel_name(0, static_cast<Channel>(c)));
  m.begin(channels, 4096.0, 1, 100);
  m.end();
  ASSERT_EQ(m.metrics().tables.size(), 1u);
  EXPECT_EQ(m.metrics().tables[0].fas_error_percent, 0.0);
  // and one that logs a row or two, the last not finite
  for (std::size_t rows : {1u, 2u}) {
    EXPECT_EQ(fourier_amplitude_spectrum(std::vector<double>(rows, 1.0), 1e-3).f_hz.size(), rows / 2 + 1);
    std::vector<double> data(rows * channels.size(), 0.5);
    data.back() = std::nan("");
    m.begin(channels, 4096.0, 1, rows);
    m.write(data.data(), rows);
    m.end();
    EXPECT_EQ(m.metrics().tables.size(), 1u);
  }
}

TEST(Metrics, DelayedCopyGivesItsDelayToASmallFractionOfASample) {
  const double fs = 1000.0;
  const auto r = chirp_like(fs, 20000);
  const auto x = chirp_like(fs, 20000, 0.0123);  // 12.3 samples late
  EXPECT_NEAR(cross_correlation_delay(x, r, fs, 0.1), 0.0123, 0.2 / fs);
  EXPECT_NEAR(cross_correlation_delay(r, x, fs, 0.1), -0.0123, 0.2 / fs);
}

TEST(Metrics, SynchronizationErrorIsThatOfTheRelativeMotion) {
  TimeHistory log;
  log.fs_hz = 1000.0;
  log.n_tables = 2;
  const std::size_t n = 5000;
  for (int i = 0; i < 2; ++i)
    for (int c = 0; c < kChannelsPerTable; ++c) log.channels.push_back(channel_name(i, static_cast<Channel>(c)));
  log.data = Eigen::MatrixXd::Zero(n, 2 * kChannelsPerTable).eval();
  log.samples = n;
  const auto r = chirp_like(1000.0, n);
  const int cmd = static_cast<int>(Channel::kReferenceAcceleration), acc = static_cast<int>(Channel::kAcceleration);
  for (std::size_t k = 0; k < n; ++k) {
    const auto K = static_cast<Eigen::Index>(k);
    for (int i = 0; i < 2; ++i) log.data(K, i * kChannelsPerTable + cmd) = r[k];
    log.data(K, acc) = r[k];                             // table 1 perfect
    log.data(K, kChannelsPerTable + acc) = 0.95 * r[k];  // table 2 at 95 %
  }
  const RunMetrics m = compute_metrics(log);
  ASSERT_EQ(m.sync.size(), 1u);
  EXPECT_NEAR(m.sync[0].acceleration_percent, 5.0, 1e-9);
  EXPECT_NEAR(m.tables[0].acceleration.nrms_error_percent, 0.0, 1e-12);
  EXPECT_NEAR(m.tables[1].acceleration.nrms_error_percent, 5.0, 1e-9);
}

}  // namespace
}  // namespace shakearray

namespace shakearray {
namespace {

// The block-by-block cross-correlation against the sum itself, at lengths around its
// block size (7372 at this lag) and below the lag.
TEST(Metrics, LagCorrelatorEqualsTheDirectSum) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t n : {std::size_t{5}, std::size_t{300}, std::size_t{7372}, std::size_t{7800}, std::size_t{20000}}) {
    std::vector<double> x(n), r(n);
    for (std::size_t k = 0; k < n; ++k) {
      r[k] = g(rng);
      x[k] = (k >= 7 ? 0.8 * r[k - 7] : 0.0) + 0.3 * g(rng);  // x lags r by 7 samples
    }
    const long L = 409;
    // The direct sums and the parabola through the peak, as the header defines them.
    const long max_lag = std::min<long>(L, static_cast<long>(n) - 2);
    auto c = [&](long m) {
      double s = 0.0;
      for (long t = 0; t < static_cast<long>(n); ++t)
        if (t + m >= 0 && t + m < static_cast<long>(n))
          s += r[static_cast<std::size_t>(t)] * x[static_cast<std::size_t>(t + m)];
      return s;
    };
    long best = 0;
    for (long m = -max_lag; m <= max_lag; ++m)
      if (c(m) > c(best)) best = m;
    double frac = 0.0;
    if (best > -max_lag && best < max_lag) {
      const double a = c(best - 1), b = c(best), d = c(best + 1);
      if (a - 2.0 * b + d < 0.0) frac = 0.5 * (a - d) / (a - 2.0 * b + d);
    }
    const double expected = (static_cast<double>(best) + frac) / 4096.0;
    EXPECT_NEAR(cross_correlation_delay(x, r, 4096.0, 0.1), expected, 1e-12) << n;
    if (n > 100) {
      EXPECT_EQ(best, 7) << n;
    }
  }
}

// The decimation of the FAS keeps the band and removes what would alias into it: an
// in-band tone passes to 1e-6, one in the stopband is gone by 130 dB.
TEST(Metrics, FasDecimatorKeepsTheBandAndStopsAliases) {
  const double fs = 4096.0;
  auto amplitude_after = [&](double f) {
    FasDecimator d(fs, 50.0);
    EXPECT_EQ(d.factor(), 16u);
    const std::size_t n = 4096 * 8;
    for (std::size_t k = 0; k < n; ++k) d.push(std::sin(2.0 * std::numbers::pi * f * static_cast<double>(k) / fs));
    const std::vector<double> y = d.finish();
    EXPECT_EQ(y.size(), n / 16);
    // Phasor at f over the middle (away from the ends' transients); y[m] is at t = 16 m / fs.
    std::complex<double> p(0.0, 0.0);
    std::size_t count = 0;
    for (std::size_t m = y.size() / 4; m < 3 * y.size() / 4; ++m, ++count)
      p += y[m] * std::exp(std::complex<double>(0.0, -2.0 * std::numbers::pi * f * 16.0 * static_cast<double>(m) / fs));
    return 2.0 * std::abs(p) / static_cast<double>(count);
  };
  for (double f : {1.0, 20.0, 49.0}) EXPECT_NEAR(amplitude_after(f), 1.0, 1e-6) << f;
  for (double f : {210.0, 300.0, 1000.0}) EXPECT_LT(amplitude_after(f), 3e-7) << f;
}

// The reference's FAS taken at a run's end from its raw samples (a run whose length is
// known, kept per thread by content) equals the one streamed through the decimator, bit for
// bit: over two FAS segments (600000 samples at 4096 Hz, 73 s decimated by 8 per segment),
// on two tables sharing their reference, and again from the kept spectra. Without the
// displacement delay, only that is NaN.
TEST(Metrics, TheReferenceFasTakenAtTheEndIsTheStreamedOneBitForBit) {
  const double fs = 4096.0;
  const std::size_t n = 600000;
  const int N = 2;
  const std::size_t w = static_cast<std::size_t>(N * kChannelsPerTable);
  std::vector<double> rows(n * w, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    const double r = std::sin(2.0 * std::numbers::pi * (1.0 + 0.05 * t) * t);
    for (int i = 0; i < N; ++i) {
      double* c = &rows[k * w + static_cast<std::size_t>(i * kChannelsPerTable)];
      c[static_cast<int>(Channel::kReferenceAcceleration)] = r;
      c[static_cast<int>(Channel::kAcceleration)] = (0.9 + 0.05 * i) * r + 0.02 * std::sin(2.0 * std::numbers::pi * 7.0 * t);
      c[static_cast<int>(Channel::kReferenceDisplacement)] = 1e-3 * r;
      c[static_cast<int>(Channel::kDisplacement)] = 0.95e-3 * r;
    }
  }
  const std::vector<std::string> channels(w, "x");
  const auto metrics_of = [&](std::size_t max_rows, bool displacement_delay) {
    MetricsAccumulator m;
    m.set_displacement_delay(displacement_delay);
    m.begin(channels, fs, N, max_rows);
    for (std::size_t k = 0; k < n; k += 1000) m.write(&rows[k * w], std::min<std::size_t>(1000, n - k));
    m.end();
    return m.metrics();
  };
  const RunMetrics streamed = metrics_of(0, true), deferred = metrics_of(n, true), again = metrics_of(n, true);
  const RunMetrics no_disp_delay = metrics_of(n, false);
  for (int i = 0; i < N; ++i) {
    const auto t = static_cast<std::size_t>(i);
    EXPECT_GT(streamed.tables[t].fas_error_percent, 1.0);
    EXPECT_EQ(streamed.tables[t].fas_error_percent, deferred.tables[t].fas_error_percent) << i;
    EXPECT_EQ(streamed.tables[t].fas_error_percent, again.tables[t].fas_error_percent) << i;
    EXPECT_EQ(streamed.tables[t].acceleration.time_delay_ms, deferred.tables[t].acceleration.time_delay_ms);
    EXPECT_EQ(no_disp_delay.tables[t].fas_error_percent, deferred.tables[t].fas_error_percent);
    EXPECT_EQ(no_disp_delay.tables[t].acceleration.time_delay_ms, deferred.tables[t].acceleration.time_delay_ms);
    EXPECT_EQ(no_disp_delay.tables[t].displacement.nrms_error_percent, deferred.tables[t].displacement.nrms_error_percent);
    EXPECT_TRUE(std::isfinite(deferred.tables[t].displacement.time_delay_ms));
    EXPECT_TRUE(std::isnan(no_disp_delay.tables[t].displacement.time_delay_ms));
  }
  EXPECT_NE(streamed.tables[0].fas_error_percent, streamed.tables[1].fas_error_percent);
}

// The FAS error from the decimated record against the one from the full-rate spectra (the
// same definition, without the decimation).
TEST(Metrics, FasErrorOfTheDecimatedRecordIsTheFullRateOne) {
  const double fs = 4096.0;
  const std::size_t n = 4096 * 30;
  std::vector<double> r(n), x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    r[k] = std::sin(2.0 * std::numbers::pi * (1.0 + 0.5 * t) * t) * std::exp(-0.02 * (t - 15.0) * (t - 15.0));
    x[k] = 0.9 * r[k] + 0.05 * std::sin(2.0 * std::numbers::pi * 7.0 * t);
  }
  const FourierAmplitude X = fourier_amplitude_spectrum(x, 1.0 / fs), R = fourier_amplitude_spectrum(r, 1.0 / fs);
  double se = 0.0, sr = 0.0;
  for (std::size_t k = 0; k < X.f_hz.size(); ++k)
    if (X.f_hz[k] >= 0.4 && X.f_hz[k] <= 50.0) {
      se += std::pow(X.amplitude[k] - R.amplitude[k], 2);
      sr += std::pow(R.amplitude[k], 2);
    }
  EXPECT_NEAR(fas_error_percent(x, r, fs, 0.4, 50.0), 100.0 * std::sqrt(se / sr), 1e-3);
}

}  // namespace
}  // namespace shakearray
