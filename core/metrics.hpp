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
//
// All of them are computed as the rows arrive (MetricsAccumulator), in memory that does not
// grow with the run but for the FAS: the sums and peaks as they go; the cross-correlation
// only at lags within +-0.1 s, block by block (an FFT of 8192 points per block), which is
// the same sum as one FFT of the whole record; the spectra from the record decimated by D,
// the largest power of two that keeps the rate at or above 4 f_hi (D = 16 at 4096 Hz for
// the 50 Hz band), through a Kaiser-window FIR low-pass (140 dB stopband from fs/D - f_hi,
// so nothing aliases into the band; passband ripple 1e-7), zero-padded to a fast length.
// A run longer than kFasSegment decimated samples (256 s at 4096 Hz) has its spectra taken
// segment by segment, consecutive and not overlapping, the last one the remainder, and
// e_fas = 100 % sqrt( sum over segments of the numerators / sum of the denominators ):
// the same number as one spectrum for a run of one segment, and memory that does not grow
// with the run (a 30-minute test keeps one segment, 2 x 65536 numbers per table).
// J1-J3 follow the evaluation criteria of the real-time hybrid simulation benchmark
// (Silva, Dyke et al., "Benchmark control problem for real-time hybrid simulation",
// Mechanical Systems and Signal Processing 135, 2020): time delay by cross-correlation,
// normalized RMS and normalized peak tracking errors.
//
// Between tables i < j, the synchronization error is the RMS of the error of their
// relative motion, e_sync = sqrt( (1/n) sum ((x_i - x_j) - (r_i - r_j))^2 ), and its
// normalized form 100 % * e_sync / rms(r_i), for acceleration and displacement.

#include <complex>
#include <cstddef>
#include <string>
#include <vector>

#include "shakearray/core/fft.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/time_history.hpp"

namespace shakearray {

struct SignalTracking {
  double rms_error = 0.0, nrms_error_percent = 0.0, peak_error = 0.0, normalized_peak_error_percent = 0.0;
  double time_delay_ms = 0.0;  // J1: metrics.json's time_delay_ms_J1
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
/// The largest acceleration NRMS error (J2) over the tables [%] (0 for none).
[[nodiscard]] double worst_acceleration_nrms_percent(const RunMetrics& m) noexcept;
[[nodiscard]] RunMetrics compute_metrics(const TimeHistory& log, double band_lo_hz = 0.4, double band_hi_hz = 50.0);

/// The sums and peaks of the RMS, normalized RMS and peak errors above, as samples come.
struct TrackingSums {
  double se = 0.0, sr = 0.0, pe = 0.0, pr = 0.0, px = 0.0;  // px: peak |x|
  std::size_t n = 0;
  void add(double x, double r) noexcept;
  /// The errors of the samples so far, with the delay found apart.
  [[nodiscard]] SignalTracking result(double time_delay_s) const noexcept;  // in s
};

/// Sums r(t) x(t + m) over the rows as they arrive, for lags |m| <= max_lag, x and r zero
/// outside the record; block by block with FFTs.
class LagCorrelator {
 public:
  explicit LagCorrelator(std::size_t max_lag);
  void push(double x, double r);
  /// The delay of x behind r [s]: the lag of the largest sum (within min(max_lag, n - 2)),
  /// refined by a parabola. Call once, after the last push.
  [[nodiscard]] double delay_s(double fs_hz);

 private:
  void flush_block(std::size_t rows);
  std::size_t L_, B_, F_;
  std::vector<double> x_, r_;  // x from t0 - L, r from t0
  std::size_t n_ = 0;
  // Kept from block to block: the FFT's buffers (rs_ zero past B_ rows) and
  // the sum of the blocks' cross spectra, whose inverse holds the 2L + 1 sums (lag -L first).
  std::vector<double> xs_, rs_, out_;
  std::vector<std::complex<double>> X_, R_, S_;
};

/// Decimation by D for the FAS (above): zero-phase FIR, outputs y[m] at input index m D.
class FasDecimator {
 public:
  FasDecimator(double fs_hz, double band_hi_hz);
  void push(double x);
  /// Decimated samples ready so far, and the first n of them, removed.
  [[nodiscard]] std::size_t ready() const noexcept { return out_.size(); }
  [[nodiscard]] std::vector<double> take(std::size_t n);
  /// The decimated record (call once, after the last push) and its sample period.
  [[nodiscard]] std::vector<double> finish();
  [[nodiscard]] double dt_s() const noexcept { return dt_; }
  [[nodiscard]] std::size_t factor() const noexcept { return D_; }

 private:
  std::size_t D_;
  double dt_;
  std::vector<double> h_;     // taps, length 2c + 1
  std::vector<double> hist_;  // ring of the last 2c + 1 inputs, each stored twice
  std::size_t n_ = 0, head_ = 0, taken_ = 0;
  std::size_t phase_ = 0;  // (n_ - 1 - c) mod D once n_ - 1 >= c
  std::vector<double> out_;
  void emit();  // the next output, once the ring holds the inputs up to its index D + c
};

/// Decimated samples per FAS segment (above).
inline constexpr std::size_t kFasSegment = std::size_t{1} << 16;

/// Every metric of this header from the rows of a run (a RunSink).
class MetricsAccumulator final : public RunSink {
 public:
  MetricsAccumulator(double band_lo_hz = 0.4, double band_hi_hz = 50.0) : lo_(band_lo_hz), hi_(band_hi_hz) {}
  /// Whether the displacement's delay (its J1) is computed, before begin(); without it,
  /// displacement.time_delay_ms is NaN (a suite, whose rows do not report it, saves half
  /// of the correlations).
  void set_displacement_delay(bool on) noexcept { displacement_delay_ = on; }
  void begin(const std::vector<std::string>& channels, double fs_hz, int n_tables, std::size_t max_rows) override;
  void write(const double* rows, std::size_t n_rows) override;
  void end() override;
  /// After end().
  [[nodiscard]] const RunMetrics& metrics() const noexcept { return result_; }

 private:
  struct Table {
    TrackingSums acc, disp;
    double peak_drive = 0.0;
    LagCorrelator acc_lag, disp_lag;
    FasDecimator fas_x, fas_r;
    double fas_se = 0.0, fas_sr = 0.0;  // of the segments done
    // Deferred reference (defer_reference_): its raw samples, and the spectra of x's
    // full segments, summed against the reference's at end().
    std::vector<double> ref_raw;
    std::vector<FourierAmplitude> x_segments;
  };
  // The reference's FAS taken at end() from its raw samples, where a run's references fit
  // kDeferredReferenceValues: a thread's earlier run (or table) with the very same
  // reference samples (memcmp) gives its spectra without a decimation or a transform.
  static constexpr std::size_t kDeferredReferenceValues = std::size_t{1} << 22;
  bool defer_reference_ = false;
  bool displacement_delay_ = true;
  double lo_, hi_, fs_ = 0.0;
  int N_ = 0;
  std::size_t width_ = 0, rows_ = 0;
  std::vector<Table> tables_;
  std::vector<double> sync_a_, sync_d_;  // per pair i < j, sum of squared errors
  RunMetrics result_;
};

}  // namespace shakearray
