#include "shakearray/core/frf_features.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace shakearray {

namespace {
void check_sizes(std::span<const double> f, std::span<const double> db) {
  if (f.size() != db.size()) throw std::invalid_argument("frequency and magnitude grids differ in length");
}

template <class Better>
FrfExtremum interior_extremum(std::span<const double> f, std::span<const double> db, double lo, double hi,
                              Better better) {
  check_sizes(f, db);
  FrfExtremum best;
  for (std::size_t i = 1; i + 1 < f.size(); ++i) {
    if (f[i] < lo || f[i] > hi) continue;
    if (!(better(db[i], db[i - 1]) && better(db[i], db[i + 1]))) continue;
    if (!best.found() || better(db[i], best.db)) best = {f[i], db[i]};
  }
  return best;
}
}  // namespace

FrfExtremum max_in_band(std::span<const double> f, std::span<const double> db, double lo, double hi) {
  check_sizes(f, db);
  FrfExtremum best;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f[i] >= lo && f[i] <= hi && (!best.found() || db[i] > best.db)) best = {f[i], db[i]};
  return best;
}

FrfExtremum deepest_notch(std::span<const double> f, std::span<const double> db, double lo, double hi) {
  return interior_extremum(f, db, lo, hi, [](double a, double b) { return a < b; });
}

FrfExtremum highest_local_peak(std::span<const double> f, std::span<const double> db, double lo, double hi) {
  return interior_extremum(f, db, lo, hi, [](double a, double b) { return a > b; });
}

FrfExtremum refine_extremum(const std::function<double(double)>& db_of_f, FrfExtremum coarse, double f_left,
                            double f_right, bool maximize) {
  if (!coarse.found()) return coarse;
  const double sign = maximize ? -1.0 : 1.0;  // minimize sign * db
  auto cost = [&](double logf) { return sign * db_of_f(std::exp(logf)); };
  constexpr double kInvPhi = 0.6180339887498949;
  double a = std::log(f_left), b = std::log(f_right);
  double c = b - kInvPhi * (b - a), d = a + kInvPhi * (b - a);
  double fc = cost(c), fd = cost(d);
  while (b - a > 1e-7) {
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - kInvPhi * (b - a);
      fc = cost(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + kInvPhi * (b - a);
      fd = cost(d);
    }
  }
  const double x = 0.5 * (a + b);
  FrfExtremum r{std::exp(x), db_of_f(std::exp(x))};
  // Never worse than the grid point it started from.
  return (sign * r.db <= sign * coarse.db) ? r : coarse;
}

FrfExtremum refine_on_grid(const std::function<double(double)>& db_of_f, std::span<const double> f_hz,
                           FrfExtremum coarse, bool maximize) {
  if (!coarse.found() || f_hz.empty()) return coarse;
  std::size_t k = 0;
  while (k + 1 < f_hz.size() && f_hz[k] < coarse.f_hz) ++k;
  return refine_extremum(db_of_f, coarse, f_hz[k > 0 ? k - 1 : 0], f_hz[std::min(k + 1, f_hz.size() - 1)], maximize);
}

}  // namespace shakearray
