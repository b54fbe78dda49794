#include "shakearray/core/motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "shakearray/core/signal.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray {

void MotionProcessing::validate() const {
  check::in_range("simulate", "amplitude_scale", amplitude_scale, 0.0, 1e6);
  check::in_closed("simulate", "time_scale", time_scale, 1e-3, 1e3);
  check::in_closed("simulate", "taper_s", taper_s, 0.0, 1e4);
  check::in_closed("simulate", "pad_s", pad_s, 0.0, 1e4);
}

void check_record_step(const GroundMotion& g, const MotionProcessing& p) {
  const double dt = g.dt_s * p.time_scale;
  if (!(dt >= kMinRecordStepS && dt <= kMaxRecordStepS))
    throw std::invalid_argument(
        "record '" + g.source + "': its time step " + check::format_value(g.dt_s) + " s" +
        (p.time_scale != 1.0 ? " times simulate.time_scale = " + check::format_value(p.time_scale) : std::string()) +
        " is outside [" + check::format_value(kMinRecordStepS) + ", " + check::format_value(kMaxRecordStepS) +
        "] s (simulate.record_dt_s, or the file's own)");
  const double dur = dt * static_cast<double>(g.acceleration_m_s2.size() - 1);
  if (2.0 * p.taper_s > dur)
    check::fail("simulate", "taper_s", p.taper_s,
                "must be at most half the record's " + check::format_value(dur) + " s, or its two ramps overlap");
}

std::size_t reference_samples(const GroundMotion& g, const MotionProcessing& p, double fs) {
  const double dt = g.dt_s * p.time_scale;
  const double n_rec = static_cast<double>(g.acceleration_m_s2.size());
  const double span = dt * std::max(0.0, n_rec - 1.0) + 2.0 * p.pad_s;
  return static_cast<std::size_t>(std::floor(span * fs)) + 1;
}

namespace {
double peak(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m = std::max(m, std::abs(v));
  return m;
}

// Final velocity and displacement of the exact piecewise-linear integration.
std::pair<double, double> final_state(const std::vector<double>& a, double T) {
  double v = 0.0, d = 0.0;
  for (std::size_t k = 0; k + 1 < a.size(); ++k) {
    d += T * v + T * T * (2.0 * a[k] + a[k + 1]) / 6.0;
    v += T * (a[k] + a[k + 1]) / 2.0;
  }
  return {v, d};
}

std::vector<double> taper_window(std::size_t n, double fs, double pad_s, double taper_s) {
  std::vector<double> w(n, 0.0);
  const double t_end = static_cast<double>(n - 1) / fs;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    const double from_start = t - pad_s, to_end = (t_end - pad_s) - t;
    if (from_start < 0.0 || to_end < 0.0) continue;
    double x = 1.0;
    if (taper_s > 0.0) {
      const double r = std::min({from_start / taper_s, to_end / taper_s, 1.0});
      x = 0.5 * (1.0 - std::cos(std::numbers::pi * r));
    }
    w[k] = x;
  }
  return w;
}
}  // namespace

double Reference::peak_displacement_m() const noexcept { return peak(displacement_m); }
double Reference::peak_velocity_m_s() const noexcept { return peak(velocity_m_s); }
double Reference::peak_acceleration_m_s2() const noexcept { return peak(acceleration_m_s2); }

Reference integrate_reference(std::vector<double> a, double fs) {
  Reference r;
  r.fs_hz = fs;
  const double T = 1.0 / fs;
  r.velocity_m_s.assign(a.size(), 0.0);
  r.displacement_m.assign(a.size(), 0.0);
  for (std::size_t k = 0; k + 1 < a.size(); ++k) {
    r.displacement_m[k + 1] = r.displacement_m[k] + T * r.velocity_m_s[k] + T * T * (2.0 * a[k] + a[k + 1]) / 6.0;
    r.velocity_m_s[k + 1] = r.velocity_m_s[k] + T * (a[k] + a[k + 1]) / 2.0;
  }
  r.acceleration_m_s2 = std::move(a);
  return r;
}

Reference prepare_reference(const GroundMotion& g, const MotionProcessing& p, double fs) {
  p.validate();
  check_record_step(g, p);
  const double dt = g.dt_s * p.time_scale;
  const double fs_rec = 1.0 / dt;
  // 1-3: scale, taper at the record rate, pad.
  const auto pad_n = static_cast<std::size_t>(std::llround(p.pad_s * fs_rec));
  std::vector<double> a(pad_n, 0.0);
  const std::size_t n = g.acceleration_m_s2.size();
  const double dur = dt * static_cast<double>(n - 1);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = dt * static_cast<double>(k);
    double w = 1.0;
    if (p.taper_s > 0.0) {
      const double r = std::min({t / p.taper_s, (dur - t) / p.taper_s, 1.0});
      w = 0.5 * (1.0 - std::cos(std::numbers::pi * r));
    }
    a.push_back(p.amplitude_scale * w * g.acceleration_m_s2[k]);
  }
  a.resize(a.size() + pad_n, 0.0);
  for (double v : a)
    if (!std::isfinite(v))
      throw std::invalid_argument("record '" + g.source + "' times simulate.amplitude_scale = " +
                                  check::format_value(p.amplitude_scale) + " is not finite");
  // 4: to the controller rate.
  std::vector<double> af = resample(a, fs_rec, fs);
  // 5: baseline correction against the taper window.
  if (p.baseline_correction && af.size() > 2) {
    const double T = 1.0 / fs;
    const std::vector<double> w = taper_window(af.size(), fs, static_cast<double>(pad_n) / fs_rec, p.taper_s);
    const double t_total = static_cast<double>(af.size() - 1) * T;
    std::vector<double> w1(af.size());
    for (std::size_t k = 0; k < af.size(); ++k) w1[k] = w[k] * static_cast<double>(k) * T / t_total;
    const auto [va, da] = final_state(af, T);
    const auto [v0, d0] = final_state(w, T);
    const auto [v1, d1] = final_state(w1, T);
    const double det = v0 * d1 - v1 * d0;
    if (std::abs(det) > 0.0) {
      const double c0 = (va * d1 - v1 * da) / det, c1 = (v0 * da - va * d0) / det;
      for (std::size_t k = 0; k < af.size(); ++k) af[k] -= c0 * w[k] + c1 * w1[k];
    }
  }
  // 6: consistent velocity and displacement.
  return integrate_reference(std::move(af), fs);
}

void check_table_limits(const Reference& ref, double stroke_m, double max_velocity_m_s) {
  char buf[256];
  const double d = ref.peak_displacement_m(), v = ref.peak_velocity_m_s();
  if (!(d <= stroke_m)) {  // NaN-safe
    std::snprintf(buf, sizeof buf,
                  "the record needs %.4g m of stroke: %.4g m (%.3g %%) beyond table.stroke_m = %.4g m; scale "
                  "simulate.amplitude_scale down by a factor of %.3g or more",
                  d, d - stroke_m, 100.0 * (d - stroke_m) / stroke_m, stroke_m, d / stroke_m);
    throw LimitError(buf);
  }
  if (!(v <= max_velocity_m_s)) {
    std::snprintf(buf, sizeof buf,
                  "the record needs %.4g m/s of table velocity: %.4g m/s (%.3g %%) beyond the valve's %.4g m/s "
                  "(k_q / A_p)",
                  v, v - max_velocity_m_s, 100.0 * (v - max_velocity_m_s) / max_velocity_m_s, max_velocity_m_s);
    throw LimitError(buf);
  }
}

}  // namespace shakearray
