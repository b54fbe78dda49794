#pragma once
// Features of a magnitude curve |H(f)| in dB on a frequency grid in Hz.

#include <functional>
#include <limits>
#include <span>

namespace shakearray {

struct FrfExtremum {
  double f_hz = std::numeric_limits<double>::quiet_NaN();
  double db = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool found() const noexcept { return f_hz == f_hz; }
};

/// Largest value of db on the grid points with f_lo <= f <= f_hi (grid-point resolution).
[[nodiscard]] FrfExtremum max_in_band(std::span<const double> f_hz, std::span<const double> db, double f_lo,
                                      double f_hi);

/// Deepest interior local minimum (lower than both neighbours) with f_lo <= f <= f_hi;
/// not found if the curve has none there.
[[nodiscard]] FrfExtremum deepest_notch(std::span<const double> f_hz, std::span<const double> db, double f_lo,
                                        double f_hi);

/// Highest interior local maximum (higher than both neighbours) with f_lo <= f <= f_hi.
[[nodiscard]] FrfExtremum highest_local_peak(std::span<const double> f_hz, std::span<const double> db, double f_lo,
                                             double f_hi);

/// Refines a grid extremum found at coarse.f_hz to the true extremum of db_of_f between
/// the neighbouring grid points f_left and f_right, by golden-section search on log f
/// (to 1e-7 relative in frequency). `maximize` selects a peak or a notch.
[[nodiscard]] FrfExtremum refine_extremum(const std::function<double(double)>& db_of_f, FrfExtremum coarse,
                                          double f_left, double f_right, bool maximize);

/// refine_extremum between the grid points f_hz that neighbour coarse.f_hz (an extremum
/// found on that grid); a coarse extremum not found is returned as it is.
[[nodiscard]] FrfExtremum refine_on_grid(const std::function<double(double)>& db_of_f, std::span<const double> f_hz,
                                         FrfExtremum coarse, bool maximize);

}  // namespace shakearray
