#include "shakearray/core/params.hpp"

#include <cmath>

#include "shakearray/core/validate.hpp"

namespace shakearray {

std::complex<double> SecondOrderParams::at(std::complex<double> s) const noexcept {
  const double w = 2.0 * 3.14159265358979323846 * natural_frequency_hz;
  return w * w / (s * s + 2.0 * damping_ratio * w * s + w * w);
}

double TableParams::oil_column_frequency_rad_s() const noexcept {
  return std::sqrt(4.0 * bulk_modulus_pa * piston_area_m2 * piston_area_m2 / (oil_volume_m3 * mass_kg));
}

// Plausibility bounds, far outside any shaking table but well inside what the loop's
// arithmetic can hold (beyond them its matrices overflow, and the poles come out NaN).
static void validate_second_order(const std::string& where, const SecondOrderParams& p) {
  check::in_range(where, "natural_frequency_hz", p.natural_frequency_hz, 0.0, 1e9);  // 1e7 Hz: "ideal" sensors
  check::in_range(where, "damping_ratio", p.damping_ratio, 0.0, 100.0);
}

void TableParams::validate(const std::string& where) const {
  check::in_range(where, "mass_kg", mass_kg, 0.0, 1e9);
  check::in_range(where, "piston_area_m2", piston_area_m2, 0.0, 1e3);
  check::in_range(where, "oil_volume_m3", oil_volume_m3, 0.0, 1e3);
  check::in_range(where, "bulk_modulus_pa", bulk_modulus_pa, 0.0, 1e12);
  check::in_closed(where, "flow_pressure_coefficient_m5_per_n_s", flow_pressure_coefficient_m5_per_n_s, 0.0, 1e-3);
  check::in_closed(where, "leakage_coefficient_m5_per_n_s", leakage_coefficient_m5_per_n_s, 0.0, 1e-3);
  check::in_range(where, "flow_gain_m3_per_s", flow_gain_m3_per_s, 0.0, 1e3);
  check::in_range(where, "stroke_m", stroke_m, 0.0, 1e3);
  // The valve and sensor sections are shared by all tables in the config file.
  validate_second_order("valve", valve);
  validate_second_order("sensor", sensor);
}

void TvcGains::validate(const std::string& where) const {
  check::finite(where, "ka_ref_s2_per_m", ka_ref_s2_per_m);
  check::finite(where, "kv_ref_s_per_m", kv_ref_s_per_m);
  check::finite(where, "kd_ref_per_m", kd_ref_per_m);
  check::finite(where, "ka_fb_s2_per_m", ka_fb_s2_per_m);
  check::finite(where, "kv_fb_s_per_m", kv_fb_s_per_m);
  check::finite(where, "kd_fb_per_m", kd_fb_per_m);
}

void CompensatorSensorErrors::validate(const std::string& where) const {
  check::half_open(where, "compensator_acceleration_error", acceleration, -0.99, 0.99);
  check::half_open(where, "compensator_force_error", force, -0.99, 0.99);
}

}  // namespace shakearray
