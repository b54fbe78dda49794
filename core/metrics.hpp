#pragma once
// Tracking metrics of a run, per table, comparing the achieved motion x (the true table
// motion, not the sensor's) with the reference r over all logged samples n:
//
//   RMS error            e_rms  = sqrt( (1/n) sum (x - r)^2 )
//   normalized RMS (J2)  e_nrms = 100 % * sqrt( sum (x - r)^2 / sum r^2 )
//   peak error           e_pk   = max |x - r|
//   normalized peak (J3) e_npk  = 100 % * max |x - r| / max |r|
//   time delay (J1)      tau    = the lag maximizing the cross-correlation
//                                 c(tau) = sum r(t) x(t + tau), refined by a parabola through
//                                 the peak and its neighbours; tau > 0 means x lags r
//   FAS error            e_fas  = 100 % * sqrt( sum (|X(f)| - |R(f)|)^2 / sum |R(f)|^2 ) over
//                                 the band [f_lo, f_hi], X and R the Fourier amplitude spectra
// each for acceleration and for displacement (the FAS error for acceleration only).
// J1-J3 follow the evaluation criteria of the real-time hybrid simulation benchmark
// (Silva, Dyke et al., "Benchmark control problem for real-time hybrid simulation",
// Mechanical Systems and Signal Processing 135, 2020): time delay by cross-correlation,
// normalized RMS and normalized peak tracking errors.
//
// Between tables i < j, the synchronization error is the RMS of the error of their
// relative motion, e_sync = sqrt( (1/n) sum ((x_i - x_j) - (r_i - r_j))^2 ), and its
// normalized form 100 % * e_sync / rms(r_i), for acceleration and displacement.

#include <string>
#include <vector>

#include "shakearray/core/time_history.hpp"

namespace shakearray {

struct SignalTracking {
  double rms_error = 0.0, nrms_error_percent = 0.0, peak_error = 0.0, normalized_peak_error_percent = 0.0;
  double time_delay_s = 0.0;
};

struct TableMetrics {
  SignalTracking acceleration;  // m/s^2
  SignalTracking displacement;  // m
  double fas_error_percent = 0.0;
  double peak_acceleration_m_s2 = 0.0, peak_displacement_m = 0.0, peak_drive = 0.0;
};

struct SyncMetrics {
  int table_a = 0, table_b = 1;
  double acceleration_rms_m_s2 = 0.0, acceleration_percent = 0.0;
  double displacement_rms_m = 0.0, displacement_percent = 0.0;
};

struct RunMetrics {
  std::vector<TableMetrics> tables;
  std::vector<SyncMetrics> sync;
  double band_lo_hz = 0.4, band_hi_hz = 50.0;
};

[[nodiscard]] SignalTracking tracking(const std::vector<double>& x, const std::vector<double>& r, double fs_hz);
/// Delay of x behind r [s] by cross-correlation (FFT), searched within +- max_lag_s.
[[nodiscard]] double cross_correlation_delay(const std::vector<double>& x, const std::vector<double>& r, double fs_hz,
                                             double max_lag_s);
[[nodiscard]] double fas_error_percent(const std::vector<double>& x, const std::vector<double>& r, double fs_hz,
                                       double f_lo_hz, double f_hi_hz);
[[nodiscard]] RunMetrics compute_metrics(const TimeHistory& log, double band_lo_hz = 0.4, double band_hi_hz = 50.0);

}  // namespace shakearray
