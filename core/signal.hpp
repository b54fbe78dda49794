#pragma once
// Signal tools for the time view. Their FFTs are core/fft.hpp's (any length).
//
// Spectra are one-sided. The Fourier amplitude spectrum of x sampled at dt is
// |X(f_k)| = dt |sum_n x_n e^{-j 2 pi k n / N}| (units of x times seconds), f_k = k / (N dt),
// with x zero-padded to a fast FFT length N >= its length.
// The H1 estimate of the transfer function from x to y is H1(f) = S_xy(f) / S_xx(f),
// with S_xy = mean over segments of conj(X_m) Y_m (Welch: Hann window, 50 % overlap).

#include <complex>
#include <cstdint>
#include <span>
#include <vector>

namespace shakearray {

/// Band-limited resampling of x from rate fs_in to rate fs_out [Hz], computed for any
/// range of output samples on demand (so a long record is resampled in bounded memory):
///   y(t_j) = sum_n x[n] h(u_j - n),  u_j = j fs_in / fs_out (t_j = j / fs_out),
/// h a Kaiser-window low-pass (the windowed ideal filter): flat within 1e-6 up to 0.45
/// min(fs_in, fs_out), at least 120 dB down from 0.5 min(fs_in, fs_out), 156 input samples
/// wide when upsampling (more when downsampling, in proportion). x is zero outside its span
/// (pad it first if its ends are not at rest). When fs_in / fs_out is p / q with q <= 4096
/// (records at 50, 100, 200 Hz... onto 4096 Hz), the q phases of h are tabulated once;
/// otherwise h is evaluated per tap (the same h, from a finely tabulated window).
class Resampler {
 public:
  Resampler(std::span<const double> x, double fs_in_hz, double fs_out_hz);
  /// Output samples: floor((x.size() - 1) fs_out / fs_in) + 1.
  [[nodiscard]] std::size_t size() const noexcept { return n_out_; }
  /// y[j0], ..., y[j0 + n - 1] into out (j0 + n <= size()).
  void read(std::size_t j0, std::size_t n, double* out) const;

 private:
  [[nodiscard]] double kernel(double x) const noexcept;  // h at x input samples
  std::span<const double> x_;
  double ratio_;                      // fs_in / fs_out
  double fc_ = 0.0, half_width_ = 0;  // cutoff [cycles per input sample], K [input samples]
  std::vector<double> window_;        // Kaiser window against s = (x / K)^2 on [0, 1]
  std::size_t n_out_ = 0;
  std::int64_t p_ = 0, q_ = 0;  // ratio_ = p / q when tabulated
  std::size_t taps_ = 0;        // per phase
  std::vector<double> phases_;  // q x taps: h(frac - n0 - i)
};

/// The Kaiser window at u in [-1, 1]: I0(beta sqrt(1 - u^2)) / I0(beta) (I0 the modified
/// Bessel function of order 0, by its power series); 0 outside.
[[nodiscard]] double kaiser_window(double beta, double u) noexcept;

/// All of y at once: Resampler(x, fs_in, fs_out) read whole.
[[nodiscard]] std::vector<double> resample(std::span<const double> x, double fs_in_hz, double fs_out_hz);

struct FourierAmplitude {
  std::vector<double> f_hz;
  std::vector<double> amplitude;  // unit of x times s
};
[[nodiscard]] FourierAmplitude fourier_amplitude_spectrum(std::span<const double> x, double dt_s);

/// The Fourier amplitude spectrum of x, fractional-octave smoothed (see octave_smooth).
[[nodiscard]] FourierAmplitude smoothed_fourier_amplitude(std::span<const double> x, double dt_s, double octaves);

/// Fractional-octave smoothing: each amplitude replaced by the mean of the amplitudes
/// within [f 2^(-w/2), f 2^(w/2)], w = `octaves` (the DC bin is kept as is).
[[nodiscard]] std::vector<double> octave_smooth(const std::vector<double>& f_hz, const std::vector<double>& amplitude,
                                                double octaves);

struct FrfEstimate {
  std::vector<double> f_hz;
  std::vector<std::complex<double>> h;  // H1 = S_xy / S_xx
  std::vector<double> coherence;        // |S_xy|^2 / (S_xx S_yy)
  std::vector<double> input_psd;        // S_xx, one-sided [unit of x^2 / Hz]
  int segments = 0;
};

/// Welch H1 estimate from input x to output y (same length, rate fs), segments of
/// `segment_length` samples L, Hann window, 50 % overlap; each windowed segment
/// zero-padded to the fast length F = fast_fft_length(L) >= L (F = L when L's prime
/// factors are 2, 3 and 5), so the bins are k fs / F and any L costs what a power of two
/// does. Throws std::invalid_argument if
/// the signals are shorter than one segment or differ in length.
[[nodiscard]] FrfEstimate h1_estimate(std::span<const double> x, std::span<const double> y, double fs_hz,
                                      std::size_t segment_length);

/// The multiple-input H1 estimate from m inputs (each the length of y) to y, segmented as
/// h1_estimate: per bin H = S_xx^-1 S_xy with S_xx the m x m input cross-spectra, so that
/// each input's H is its own with the others' share removed (inputs correlated or not).
/// One FrfEstimate per input; its coherence is y's multiple coherence (the same for all),
/// its input_psd that input's. A bin whose S_xx is singular gets H = 0. Throws as
/// h1_estimate does, and for no input.
[[nodiscard]] std::vector<FrfEstimate> h1_estimate(std::span<const std::span<const double>> inputs,
                                                   std::span<const double> y, double fs_hz, std::size_t segment_length);

/// Gaussian noise band-limited to [f_lo, f_hi] Hz by zeroing its spectrum outside the
/// band, length n at rate fs, unit RMS, from a seeded generator (std::mt19937_64).
/// It is periodic in n, so its exact integrals are periodic too (see integrate_periodic).
[[nodiscard]] std::vector<double> band_limited_noise(std::size_t n, double fs_hz, double f_lo_hz, double f_hi_hz,
                                                     std::uint64_t seed);

/// Velocity and displacement of a zero-mean periodic acceleration, integrated in the
/// frequency domain (divided by j w), both zero-mean.
void integrate_periodic(std::span<const double> a, double fs_hz, std::vector<double>* v, std::vector<double>* d);

}  // namespace shakearray
