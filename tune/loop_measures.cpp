#include "shakearray/tune/loop_measures.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>

#include "shakearray/core/plant.hpp"
#include "shakearray/core/tvc.hpp"

namespace shakearray::tune {

namespace {
double db(std::complex<double> h) { return 20.0 * std::log10(std::abs(h)); }

}  // namespace

std::array<double, 3> band_checks(const Band& band) {
  return {band.lo_hz, std::sqrt(band.lo_hz * band.hi_hz), band.hi_hz};
}

BandResponse band_response(const StateSpace& feedback_loop, int n_tables, const Band& band, bool diagonal_only) {
  return band_response(LoopResponse(feedback_loop, n_tables, band_checks(band)), band, diagonal_only);
}

BandResponse band_response(const LoopResponse& response, const Band& band, bool diagonal_only) {
  BandResponse out;
  out.n_tables = response.n_tables();
  out.f_hz = log_frequencies(band.lo_hz, band.hi_hz, band.points);
  out.modal = response.modal();
  out.poles = response.poles();
  out.h.reserve(out.f_hz.size());
  for (double f : out.f_hz) out.h.push_back(response(f, diagonal_only));
  return out;
}

SpecimenFeatures specimen_features(const LoopResponse& loaded, double fp_hz, double h12_lo_hz, double h12_hi_hz,
                                   int points) {
  if (loaded.n_tables() < 2) throw std::invalid_argument("specimen_features: H12 needs at least two tables");
  if (!(fp_hz > 0.0) || !(h12_lo_hz > 0.0) || !(h12_hi_hz > h12_lo_hz) || points < 3)
    throw std::invalid_argument("specimen_features: bad frequencies or grid");
  auto magnitude = [&](int i) { return [&loaded, i](double f) { return db(loaded(f)(i, 0)); }; };
  SpecimenFeatures out;
  const std::vector<double> near = log_frequencies(0.5 * fp_hz, 2.0 * fp_hz, points);
  std::vector<double> m11;
  for (double f : near) m11.push_back(db(loaded(f)(0, 0)));
  out.h11_peak = refine_on_grid(magnitude(0), near, highest_local_peak(near, m11, near.front(), near.back()), true);
  out.h11_notch = refine_on_grid(magnitude(0), near, deepest_notch(near, m11, near.front(), near.back()), false);
  out.h11_max = refine_on_grid(magnitude(0), near, max_in_band(near, m11, near.front(), near.back()), true);
  const auto lowest = std::min_element(m11.begin(), m11.end());
  out.h11_min =
      refine_on_grid(magnitude(0), near, {near[static_cast<std::size_t>(lowest - m11.begin())], *lowest}, false);
  const std::vector<double> band = log_frequencies(h12_lo_hz, h12_hi_hz, points);
  std::vector<double> m12;
  for (double f : band) m12.push_back(db(loaded(f)(1, 0)));
  out.h12_peak = refine_on_grid(magnitude(1), band, max_in_band(band, m12, band.front(), band.back()), true);
  const Eigen::MatrixXcd at = loaded(fp_hz);
  out.h11_at_fp_db = db(at(0, 0));
  out.h12_at_fp_db = db(at(1, 0));
  return out;
}

Flatness flatness(const BandResponse& bare) {
  Flatness out;
  double sum2 = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < bare.f_hz.size(); ++k) {
    const double f = bare.f_hz[k];
    const Eigen::MatrixXcd& H = bare.h[k];
    for (int i = 0; i < bare.n_tables; ++i) {
      const double d = db(H(i, i));
      sum2 += d * d;
      ++n;
      // A NaN deviation (a singular loop) is the worst there is.
      if (!(std::abs(d) <= out.worst_db)) {
        out.worst_db = std::isnan(d) ? std::numeric_limits<double>::infinity() : std::abs(d);
        out.worst_f_hz = f;
        out.worst_table = i;
      }
    }
  }
  out.rms_db = std::sqrt(sum2 / n);
  if (std::isnan(out.rms_db)) out.rms_db = std::numeric_limits<double>::infinity();
  return out;
}

Interaction interaction(const BandResponse& loaded, const BandResponse& bare) {
  if (loaded.n_tables != bare.n_tables || loaded.f_hz != bare.f_hz)
    throw std::invalid_argument("interaction: the loaded and bare responses differ in tables or grid");
  Interaction out;
  for (std::size_t k = 0; k < loaded.f_hz.size(); ++k) {
    const double f = loaded.f_hz[k];
    const Eigen::MatrixXcd &H = loaded.h[k], &H0 = bare.h[k];
    for (int i = 0; i < loaded.n_tables; ++i)
      for (int j = 0; j < loaded.n_tables; ++j) {
        if (i == j) {
          const double d = std::abs(db(H(i, i)) - db(H0(i, i)));
          if (!(d <= out.h11_deviation_db)) {
            out.h11_deviation_db = std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
            out.h11_deviation_f_hz = f;
          }
        } else {
          const double p = db(H(i, j));
          if (!(p <= out.h12_peak_db)) {
            out.h12_peak_db = std::isnan(p) ? std::numeric_limits<double>::infinity() : p;
            out.h12_peak_f_hz = f;
          }
        }
      }
  }
  return out;
}

double Damping::constraint_value() const noexcept {
  if (least_ratio > -1.0 || !(spectral_abscissa > 0.0)) return least_ratio;
  return -1.0 - std::log1p(spectral_abscissa / (2.0 * std::numbers::pi));
}

Damping least_damping(const Eigen::VectorXcd& poles) {
  Damping out;
  for (const auto& p : poles) {
    out.spectral_abscissa = std::max(out.spectral_abscissa, std::isfinite(p.real()) ? p.real() : HUGE_VAL);
    // A pole at 0 is marginal; one at -infinity (a digital pole at z = 0, a pure delay, as
    // log(z) fs maps it) is damped beyond any mode: ratio 1.
    const double r = p.real() == -HUGE_VAL ? 1.0 : std::abs(p) > 0.0 ? -p.real() / std::abs(p) : 0.0;
    const double z = std::isfinite(r) ? r : -std::numeric_limits<double>::infinity();
    if (z < out.least_ratio) out.least_ratio = z, out.pole = p;
  }
  return out;
}

namespace {

// The return ratio, modal where it agrees with the exact evaluator.
struct ReturnRatio {
  ModalEvaluator modal;
  FrequencyEvaluator exact;  // built only if the modal form does not agree
  bool use_modal = false;
  void operator()(double f, Eigen::MatrixXcd& l) const {
    if (use_modal)
      modal.response(f, l);
    else
      l = exact(f);
  }
};

// The loop-at-a-time gains T_i(f) = -(1 - 1/S_ii), S = (I - L)^-1.
Eigen::VectorXcd loop_gains(const ReturnRatio& L, double f) {
  Eigen::MatrixXcd l;
  L(f, l);
  const Eigen::Index n = l.rows();
  const Eigen::MatrixXcd S = (Eigen::MatrixXcd::Identity(n, n) - l).partialPivLu().inverse();
  Eigen::VectorXcd T(n);
  for (Eigen::Index i = 0; i < n; ++i) T(i) = -(1.0 - 1.0 / S(i, i));
  return T;
}

// Bisection on log f between fa and fb for the root of g(T_i(f)), g changing sign there.
template <class G>
double refine(const ReturnRatio& L, Eigen::Index i, double fa, double fb, G g) {
  double ga = g(loop_gains(L, fa)(i));
  for (int k = 0; k < 20; ++k) {
    const double fm = std::sqrt(fa * fb);
    const double gm = g(loop_gains(L, fm)(i));
    if ((gm > 0.0) == (ga > 0.0))
      fa = fm, ga = gm;
    else
      fb = fm;
  }
  return std::sqrt(fa * fb);
}

}  // namespace

Margins valve_margins(const StateSpace& sys, double f_lo_hz, double f_hi_hz, int points) {
  ReturnRatio L{ModalEvaluator(sys), FrequencyEvaluator(), false};
  const double checks[] = {f_lo_hz, std::sqrt(f_lo_hz * f_hi_hz), f_hi_hz};
  L.use_modal = L.modal.agrees(checks);
  if (!L.use_modal) L.exact = FrequencyEvaluator(sys);
  const std::vector<double> f = log_frequencies(f_lo_hz, f_hi_hz, points);
  std::vector<Eigen::VectorXcd> T;
  T.reserve(f.size());
  for (double fk : f) T.push_back(loop_gains(L, fk));
  Margins m;
  auto magnitude_minus_one = [](std::complex<double> t) { return std::log(std::abs(t)); };
  auto imag_part = [](std::complex<double> t) { return t.imag(); };
  for (Eigen::Index i = 0; i < sys.nu(); ++i)
    for (std::size_t k = 0; k + 1 < f.size(); ++k) {
      const std::complex<double> a = T[k](i), b = T[k + 1](i);
      // Gain crossover: |T| passes 1.
      if ((std::abs(a) - 1.0) * (std::abs(b) - 1.0) <= 0.0 && std::abs(a) != std::abs(b)) {
        const double fc = refine(L, i, f[k], f[k + 1], magnitude_minus_one);
        const double pm = 180.0 - std::abs(std::arg(loop_gains(L, fc)(i))) * 180.0 / std::numbers::pi;
        if (pm < m.phase_margin_deg)
          m.phase_margin_deg = pm, m.phase_margin_f_hz = fc, m.phase_margin_table = static_cast<int>(i);
      }
      // Phase crossover: T crosses the negative real axis.
      if (a.imag() * b.imag() <= 0.0 && a.imag() != b.imag() && (a.real() < 0.0 || b.real() < 0.0)) {
        const double fc = refine(L, i, f[k], f[k + 1], imag_part);
        const std::complex<double> t = loop_gains(L, fc)(i);
        if (t.real() >= 0.0) continue;
        const double gm = std::abs(20.0 * std::log10(std::abs(t)));
        if (gm < m.gain_margin_db)
          m.gain_margin_db = gm, m.gain_margin_f_hz = fc, m.gain_margin_table = static_cast<int>(i);
      }
    }
  return m;
}

}  // namespace shakearray::tune
