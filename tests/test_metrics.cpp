// Tracking metrics against signals whose answers are known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "shakearray/core/metrics.hpp"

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
  EXPECT_NEAR(t.time_delay_s, 0.0, 1e-6);
  EXPECT_NEAR(fas_error_percent(x, r, 1000.0, 0.4, 50.0), 10.0, 1e-9);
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
