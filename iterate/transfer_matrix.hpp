#pragma once
// The loop's N x N transfer matrix as a lab measures it, and its regularized inverse.
//
// Measured: every table driven at once by its own seeded band-limited noise (uncorrelated
// between tables), and the multiple-input H1 estimate (core/signal.hpp) of each table's
// response from all the drives:  per bin  H(i, :) = S_xx^-1 S_x y_i,  S_xx the N x N
// cross-spectra of the drives. Row i's coherence is y_i's multiple coherence: the share
// of its power the drives explain (below 1 by sensor noise and by nonlinearity).
//
// Inverted, per bin, with Tikhonov regularization relative to the bin's largest singular
// value sigma_1:
//   H^+ = (H^H H + eps sigma_1^2 I)^-1 H^H        (full matrix)
//   H^+ = diag( conj(h_ii) / (|h_ii|^2 + eps |h_ii|^2_max) )   (diagonal only: the
//         classic per-table iteration, which leaves the off-diagonal interaction out)
// and truncated to zero in a bin where any row's coherence is below a threshold (its
// estimate is not trusted, so nothing is corrected there). Between the estimate's bins
// the inverse is interpolated linearly (real and imaginary parts).

#include <Eigen/Dense>
#include <complex>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "shakearray/core/motion.hpp"

namespace shakearray::iterate {

/// An acceleration at fs made to start and end at rest: a - (c0 + c1 t / t_end), c0 and c1
/// such that its integrals (integrate_reference, core/motion.hpp: exact for an acceleration
/// linear between samples, from rest) end at zero velocity and displacement. The term
/// taken off is a line over the whole record, far below any band the iteration corrects.
[[nodiscard]] Reference at_rest_reference(std::vector<double> a, double fs_hz);

/// The FFT length every spectral operation here uses for n samples (fast, >= n).
[[nodiscard]] std::size_t fft_length_for(std::size_t n);

struct TransferMatrix {
  std::vector<double> f_hz;                // bins, fs / L apart
  std::vector<Eigen::MatrixXcd> h;         // N x N per bin: response i per drive j
  std::vector<Eigen::VectorXd> coherence;  // N per bin: row i's multiple coherence
  int segments = 0;
  [[nodiscard]] int n() const noexcept { return h.empty() ? 0 : static_cast<int>(h.front().rows()); }
};

/// N uncorrelated drives of seeded Gaussian noise band-limited to [f_lo, f_hi] (band_limited_noise,
/// core/signal.hpp, seeds seed, seed + 1, ...), each of RMS `rms`.
[[nodiscard]] std::vector<std::vector<double>> uncorrelated_noise(int n_tables, std::size_t samples, double fs_hz,
                                                                  double f_lo_hz, double f_hi_hz, double rms,
                                                                  std::uint64_t seed);

/// The H1 estimate above from N drives to N responses (all of one length, rate fs), Welch
/// segments of `segment_length` samples. Throws std::invalid_argument for N = 0, unequal
/// counts or lengths, or signals shorter than a segment.
[[nodiscard]] TransferMatrix estimate_transfer_matrix(std::span<const std::vector<double>> drives,
                                                      std::span<const std::vector<double>> responses, double fs_hz,
                                                      std::size_t segment_length);

/// The model's matrix on a grid uniform from 0 Hz (as an estimate's), e.g. from Simulator::digital_frf (for tests and
/// for comparing the estimate with the truth); coherence 1.
template <class Frf>
[[nodiscard]] TransferMatrix model_transfer_matrix(const std::vector<double>& f_hz, Frf&& frf) {
  TransferMatrix m;
  m.f_hz = f_hz;
  for (double f : f_hz) {
    m.h.push_back(frf(f));
    m.coherence.push_back(Eigen::VectorXd::Ones(m.h.back().rows()));
  }
  return m;
}

/// y with a known transfer function g(f) divided out at the bins up to f_max (FFT of a
/// length padded with zeros to a fast one, cut back), the bins above left as they are: a
/// transducer's calibrated dynamics removed offline from its signal.
[[nodiscard]] std::vector<double> divide_out(const std::vector<double>& y, double fs_hz, double f_max_hz,
                                             const std::function<std::complex<double>(double f_hz)>& g);

struct InverseOptions {
  double f_lo_hz = 0.2, f_hi_hz = 40.0;  // the band corrected; nothing outside it
  bool diagonal = false;                 // the diagonal only (per-table iteration)
  double regularization = 1e-3;          // eps above
  double coherence_min = 0.5;            // truncation threshold
  double max_condition = 1e3;            // sigma_1 / sigma_N refused above this, in the band
  void validate() const;                 // std::invalid_argument naming the field
};

/// A bin of the band where the matrix cannot be inverted safely.
class IllConditionedError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The worst-conditioned bin of the band (of the diagonal in diagonal mode).
struct Conditioning {
  double worst = 1.0, at_hz = 0.0;
  int truncated_bins = 0, band_bins = 0;  // bins below coherence_min, bins in the band
};

class RegularizedInverse {
 public:
  /// Throws IllConditionedError naming the frequency and condition number when a bin of
  /// the band that is not truncated has sigma_1 / sigma_N > max_condition (or a zero
  /// diagonal entry in diagonal mode), and std::invalid_argument when the estimate does
  /// not cover the band.
  RegularizedInverse(const TransferMatrix& h, const InverseOptions& options);
  /// The inverse at f (zero outside the band).
  [[nodiscard]] Eigen::MatrixXcd at(double f_hz) const;
  [[nodiscard]] const Conditioning& conditioning() const noexcept { return cond_; }
  [[nodiscard]] const InverseOptions& options() const noexcept { return opt_; }
  [[nodiscard]] int n() const noexcept { return n_; }

  /// y = H^+ x per frequency for N signals of one length n at rate fs (FFT of x padded with
  /// zeros by 1 / df of the matrix, the longest impulse response its bins can describe, so
  /// that nothing wraps around, then cut back to n): band-limited by construction.
  /// With `integrals`, y is made to end at rest (at_rest_reference) and its velocity and
  /// displacement are its integrals, as the simulator's references are. With `minus_identity`, y = (H^+ - I) x
  /// in the band (what turns x into H^+ x there, x left as it is outside).
  struct Filtered {
    std::vector<std::vector<double>> a, v, d;
  };
  [[nodiscard]] Filtered apply(std::span<const std::vector<double>> x, double fs_hz, bool integrals,
                               bool minus_identity = false) const;

 private:
  InverseOptions opt_;
  int n_ = 0;
  std::vector<double> f_hz_;
  std::vector<Eigen::MatrixXcd> inv_;  // per estimate bin; zero outside the band or truncated
  Conditioning cond_;
};

}  // namespace shakearray::iterate
