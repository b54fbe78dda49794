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

#include <array>
#include <complex>
#include <limits>
#include <span>

#include "shakearray/core/frf_features.hpp"

#include "shakearray/core/loop.hpp"

namespace shakearray::tune {

struct Band {
  double lo_hz = 0.4, hi_hz = 50.0;
  int points = 200;  // log-spaced (tune::TuneOptions checks the band)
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

using shakearray::LoopResponse;  // core/loop.hpp
/// The frequencies band_response checks the modal form at: f_lo, sqrt(f_lo f_hi), f_hi.
[[nodiscard]] std::array<double, 3> band_checks(const Band& band);
/// band_response on a loop already decomposed (its checks are the caller's).
[[nodiscard]] BandResponse band_response(const LoopResponse& response, const Band& band, bool diagonal_only = false);

/// The features of the seed paper's curves (experiments/paper/paper.hpp defines them alike) on a
/// loop with a specimen, for table 1's reference: H11 = table 1's acceleration, H12 = table
/// 2's. f_p is the specimen's frequency:
///   h11_peak, h11_notch   highest local maximum and deepest local minimum of |H11| in
///                         [f_p/2, 2 f_p] (not found if |H11| has none there);
///   h11_max, h11_min      the largest and smallest |H11| there, found or not;
///   h12_peak              the largest |H12| in [h12_lo, h12_hi];
///   h11_at_fp, h12_at_fp  |H11(f_p)|, |H12(f_p)|.
/// Extrema are searched on `points` log-spaced frequencies of each band and refined between
/// the neighbouring points by golden-section search on the exact response. Magnitudes in
/// dB, frequencies in Hz.
struct SpecimenFeatures {
  FrfExtremum h11_peak, h11_notch, h11_max, h11_min, h12_peak;
  double h11_at_fp_db = 0.0, h12_at_fp_db = 0.0;
};
/// Throws std::invalid_argument for fewer than two tables or bad frequencies.
[[nodiscard]] SpecimenFeatures specimen_features(const LoopResponse& loaded, double fp_hz, double h12_lo_hz,
                                                 double h12_hi_hz, int points = 400);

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
