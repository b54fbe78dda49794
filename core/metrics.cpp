#include "shakearray/core/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/FFT>

#include "shakearray/core/signal.hpp"

namespace shakearray {

namespace {
double rms(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v * v;
  return x.empty() ? 0.0 : std::sqrt(s / static_cast<double>(x.size()));
}
double peak(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m = std::max(m, std::abs(v));
  return m;
}
}  // namespace

double cross_correlation_delay(const std::vector<double>& x, const std::vector<double>& r, double fs,
                               double max_lag_s) {
  const std::size_t n = std::min(x.size(), r.size());
  if (n < 3) return 0.0;
  const std::size_t L = fft_friendly_length(2 * n);
  std::vector<double> xs(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n)),
      rs(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(n));
  xs.resize(L, 0.0);
  rs.resize(L, 0.0);
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> X, R;
  fft.fwd(X, xs);
  fft.fwd(R, rs);
  for (std::size_t k = 0; k < L; ++k) X[k] *= std::conj(R[k]);
  std::vector<double> c;
  fft.inv(c, X);  // c[m] = sum_t r(t) x(t + m), negative lags at the end
  const auto max_lag = static_cast<long>(std::min<double>(max_lag_s * fs, static_cast<double>(n - 2)));
  auto at = [&](long m) { return c[static_cast<std::size_t>(m >= 0 ? m : static_cast<long>(L) + m)]; };
  long best = 0;
  for (long m = -max_lag; m <= max_lag; ++m)
    if (at(m) > at(best)) best = m;
  double frac = 0.0;
  if (best > -max_lag && best < max_lag) {
    const double a = at(best - 1), b = at(best), d = at(best + 1);
    const double den = a - 2.0 * b + d;
    if (den < 0.0) frac = 0.5 * (a - d) / den;
  }
  return (static_cast<double>(best) + frac) / fs;
}

SignalTracking tracking(const std::vector<double>& x, const std::vector<double>& r, double fs) {
  SignalTracking t;
  const std::size_t n = std::min(x.size(), r.size());
  double se = 0.0, sr = 0.0, pe = 0.0, pr = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double e = x[k] - r[k];
    se += e * e;
    sr += r[k] * r[k];
    pe = std::max(pe, std::abs(e));
    pr = std::max(pr, std::abs(r[k]));
  }
  t.rms_error = n ? std::sqrt(se / static_cast<double>(n)) : 0.0;
  t.nrms_error_percent = sr > 0.0 ? 100.0 * std::sqrt(se / sr) : 0.0;
  t.peak_error = pe;
  t.normalized_peak_error_percent = pr > 0.0 ? 100.0 * pe / pr : 0.0;
  t.time_delay_s = cross_correlation_delay(x, r, fs, 0.1);
  return t;
}

double fas_error_percent(const std::vector<double>& x, const std::vector<double>& r, double fs, double lo, double hi) {
  const FourierAmplitude X = fourier_amplitude_spectrum(x, 1.0 / fs), R = fourier_amplitude_spectrum(r, 1.0 / fs);
  double se = 0.0, sr = 0.0;
  for (std::size_t k = 0; k < X.f_hz.size(); ++k) {
    if (X.f_hz[k] < lo || X.f_hz[k] > hi) continue;
    se += std::pow(X.amplitude[k] - R.amplitude[k], 2);
    sr += std::pow(R.amplitude[k], 2);
  }
  return sr > 0.0 ? 100.0 * std::sqrt(se / sr) : 0.0;
}

RunMetrics compute_metrics(const TimeHistory& log, double lo, double hi) {
  RunMetrics m;
  m.band_lo_hz = lo;
  m.band_hi_hz = hi;
  const double fs = log.fs_hz;
  std::vector<std::vector<double>> a(static_cast<std::size_t>(log.n_tables)), ra(a.size()), d(a.size()), rd(a.size());
  for (int i = 0; i < log.n_tables; ++i) {
    const auto u = static_cast<std::size_t>(i);
    a[u] = log.channel(channel_name(i, Channel::kAcceleration));
    ra[u] = log.channel(channel_name(i, Channel::kReferenceAcceleration));
    d[u] = log.channel(channel_name(i, Channel::kDisplacement));
    rd[u] = log.channel(channel_name(i, Channel::kReferenceDisplacement));
    TableMetrics t;
    t.acceleration = tracking(a[u], ra[u], fs);
    t.displacement = tracking(d[u], rd[u], fs);
    t.fas_error_percent = fas_error_percent(a[u], ra[u], fs, lo, hi);
    t.peak_acceleration_m_s2 = peak(a[u]);
    t.peak_displacement_m = peak(d[u]);
    t.peak_drive = peak(log.channel(channel_name(i, Channel::kDrive)));
    m.tables.push_back(t);
  }
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      SyncMetrics s;
      s.table_a = static_cast<int>(i);
      s.table_b = static_cast<int>(j);
      std::vector<double> ea(a[i].size()), ed(a[i].size());
      for (std::size_t k = 0; k < ea.size(); ++k) {
        ea[k] = (a[i][k] - a[j][k]) - (ra[i][k] - ra[j][k]);
        ed[k] = (d[i][k] - d[j][k]) - (rd[i][k] - rd[j][k]);
      }
      s.acceleration_rms_m_s2 = rms(ea);
      s.displacement_rms_m = rms(ed);
      const double na = rms(ra[i]), nd = rms(rd[i]);
      s.acceleration_percent = na > 0.0 ? 100.0 * s.acceleration_rms_m_s2 / na : 0.0;
      s.displacement_percent = nd > 0.0 ? 100.0 * s.displacement_rms_m / nd : 0.0;
      m.sync.push_back(s);
    }
  return m;
}

}  // namespace shakearray
