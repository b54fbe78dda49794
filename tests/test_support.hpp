#pragma once
// Shared helpers of the test suite.
#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray::testing {

/// The built-in default with "key=value" overrides.
inline ModelParams model_with(const std::vector<std::string>& sets = {}) {
  Config c;
  for (const auto& s : sets) c.set(s);
  return c.model();
}

inline std::complex<double> jw(double f_hz) { return {0.0, 2.0 * std::numbers::pi * f_hz}; }

/// |a - b| / |b|, the relative error of a against the reference b.
inline double rel_err(std::complex<double> a, std::complex<double> b) { return std::abs(a - b) / std::abs(b); }

// Steady-state sine references: a = sin(wt), v = -cos(wt)/w, d = -sin(wt)/w^2.
inline Reference sine_reference(double f, double fs, std::size_t n, double amplitude = 1.0) {
  Reference r;
  r.fs_hz = fs;
  const double w = 2.0 * std::numbers::pi * f;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    r.acceleration_m_s2.push_back(amplitude * std::sin(w * t));
    r.velocity_m_s.push_back(-amplitude * std::cos(w * t) / w);
    r.displacement_m.push_back(-amplitude * std::sin(w * t) / (w * w));
  }
  return r;
}

/// 20 log10 |h|.
inline double db(std::complex<double> h) { return 20.0 * std::log10(std::abs(h)); }

inline Reference at_rest(double fs, std::size_t n) {
  Reference r;
  r.fs_hz = fs;
  r.acceleration_m_s2.assign(n, 0.0);
  r.velocity_m_s.assign(n, 0.0);
  r.displacement_m.assign(n, 0.0);
  return r;
}

}  // namespace shakearray::testing
