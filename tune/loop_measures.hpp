#pragma once
// What a tuning measures on the loop in the frequency view (objectives and constraints of
// tune/optimizer.hpp's problems): the bare table's flatness, the specimen's interaction,
// the least damped closed-loop pole and the stability margins at the valve inputs. Every
// measure is on a log-spaced grid of the band (grid-point resolution; margins refined).
//
//   flatness      20 log10 |H_ii| of the bare tables (no specimen) against 0 dB, over every
//                 table i: the RMS over the grid and tables, and the worst |deviation|
//   interaction   with the specimen: the worst |20 log10 |H_ii| - 20 log10 |H_ii,bare||
//                 over tables i, and the peak of 20 log10 |H_ij|, i != j (the paper's H12)
//   damping       zeta = -Re(p) / |p| of every closed-loop pole p; the least (negative for
//                 an unstable loop, so that it is a continuous constraint across the
//                 stability boundary)
//   margins       at each valve input, loop at a time with the other loops closed
//                 (loop.hpp, valve_return_ratio): T_i = -(1 - 1/S_ii). The gain margin is
//                 the smallest |20 log10 |T_i|| over the phase crossovers (T_i real and
//                 negative): the gain change, up or down, that puts T_i on -1. The phase
//                 margin is the smallest 180 deg - |arg T_i| over the gain crossovers
//                 (|T_i| = 1). Both are over the tables; a loop without a crossover has
//                 an infinite margin. Stability itself is the poles', not the margins'.

#include <complex>
#include <limits>

#include "shakearray/core/loop.hpp"

namespace shakearray::tune {

struct Band {
  double lo_hz = 0.4, hi_hz = 50.0;
  int points = 200;  // log-spaced (Config::tune_section checks the band)
};

/// A loop's N x N transfer matrix H_ij(f) (as ClosedLoop::acceleration_frf) on a band's
/// grid, from its feedback loop (core feedback_loop): in the modal form (core
/// ModalEvaluator) where that agrees with a direct solve to 1e-6 of the largest entry at
/// three checks (f_lo, sqrt(f_lo f_hi), f_hi); by the exact FrequencyEvaluator otherwise.
/// The loop's poles come with it (the modal form's eigenvalues, or LAPACK's in the
/// fallback).
struct BandResponse {
  std::vector<double> f_hz;
  std::vector<Eigen::MatrixXcd> h;
  Eigen::VectorXcd poles;
  int n_tables = 0;
  bool modal = false;
};
/// `diagonal_only`: only H_ii is computed (the off-diagonal entries are left 0), as a bare
/// loop's flatness needs.
[[nodiscard]] BandResponse band_response(const StateSpace& feedback_loop, int n_tables, const Band& band,
                                         bool diagonal_only = false);

struct Flatness {
  double rms_db = 0.0, worst_db = 0.0;
  double worst_f_hz = 0.0;
  int worst_table = 0;  // 0-based
};
/// `bare` is the loop without a specimen.
[[nodiscard]] Flatness flatness(const BandResponse& bare);

struct Interaction {
  double h11_deviation_db = 0.0, h11_deviation_f_hz = 0.0;
  double h12_peak_db = -std::numeric_limits<double>::infinity(), h12_peak_f_hz = 0.0;
};
/// `loaded` with the specimen, `bare` the same tables without it (the same grid and tables).
[[nodiscard]] Interaction interaction(const BandResponse& loaded, const BandResponse& bare);

struct Damping {
  double least_ratio = std::numeric_limits<double>::infinity();
  std::complex<double> pole;                                            // the least damped one [rad/s]
  double spectral_abscissa = -std::numeric_limits<double>::infinity();  // max Re(p) [rad/s]
  /// What the stability constraint reads: least_ratio, except that every unstable real
  /// pole has a ratio of -1 whatever its size, so from there on it continues as
  /// -1 - ln(1 + sigma / (2 pi rad/s)), sigma the largest real part: continuous, and
  /// lower the more unstable the loop, so that a search started unstable finds its way back.
  [[nodiscard]] double constraint_value() const noexcept;
};
[[nodiscard]] Damping least_damping(const Eigen::VectorXcd& poles);

struct Margins {
  double gain_margin_db = std::numeric_limits<double>::infinity();
  double gain_margin_f_hz = std::numeric_limits<double>::quiet_NaN();
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double phase_margin_f_hz = std::numeric_limits<double>::quiet_NaN();
  int gain_margin_table = 0, phase_margin_table = 0;  // 0-based
};
/// Margins of the return ratio `L` of valve_return_ratio, crossovers searched on `points`
/// log-spaced frequencies from f_lo to f_hi and refined by bisection on log f (in the modal
/// form, checked as band_response checks it).
[[nodiscard]] Margins valve_margins(const StateSpace& L, double f_lo_hz = 0.01, double f_hi_hz = 2000.0,
                                    int points = 200);

}  // namespace shakearray::tune
