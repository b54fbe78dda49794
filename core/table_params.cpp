#include "shakearray/core/table_params.hpp"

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
const ParamTable<SecondOrderParams>& SecondOrderParams::table() {
  using P = SecondOrderParams;
  static const ParamTable<P> t{
      number("natural_frequency_hz", &P::natural_frequency_hz, "Hz", Range::plausible(0.0, 1e9),
             "natural frequency (1e7 Hz: \"ideal\")"),
      number("damping_ratio", &P::damping_ratio, "1", Range::plausible(0.0, 100.0), "damping ratio"),
  };
  return t;
}

const ParamTable<TableParams>& TableParams::table() {
  using P = TableParams;
  static const ParamTable<P> t{
      number("mass_kg", &P::mass_kg, "kg", Range::plausible(0.0, 1e9), "M_T, the moving mass (Table 1)"),
      number("piston_area_m2", &P::piston_area_m2, "m^2", Range::plausible(0.0, 1e3), "A_p (Table 1)"),
      number("oil_volume_m3", &P::oil_volume_m3, "m^3", Range::plausible(0.0, 1e3), "V (Table 1)"),
      number("bulk_modulus_pa", &P::bulk_modulus_pa, "Pa", Range::plausible(0.0, 1e12), "beta (Table 1)"),
      number("flow_pressure_coefficient_m5_per_n_s", &P::flow_pressure_coefficient_m5_per_n_s, "m^5/(N s)",
             Range::plausible(0.0, 1e-3, true), "K_c (Table 1)"),
      number("leakage_coefficient_m5_per_n_s", &P::leakage_coefficient_m5_per_n_s, "m^5/(N s)",
             Range::plausible(0.0, 1e-3, true), "C_c (not in the paper)"),
      number("flow_gain_m3_per_s", &P::flow_gain_m3_per_s, "m^3/s", Range::plausible(0.0, 1e3),
             "k_q, the flow at full valve opening (not in the paper)"),
      number("stroke_m", &P::stroke_m, "m", Range::plausible(0.0, 1e3), "+- actuator stroke (not in the paper)"),
  };
  return t;
}

void TableParams::validate(const std::string& where) const {
  check_params(table(), *this, where);
  // The valve and sensor sections are shared by all tables in the config file.
  check_params(SecondOrderParams::table(), valve, "valve");
  check_params(SecondOrderParams::table(), sensor, "sensor");
}

const ParamTable<TvcGains>& TvcGains::table() {
  using P = TvcGains;
  const Range any = Range::any();
  static const ParamTable<P> t{
      number("ka_ref_s2_per_m", &P::ka_ref_s2_per_m, "s^2/m", any, "K_a^r, reference acceleration gain"),
      number("kv_ref_s_per_m", &P::kv_ref_s_per_m, "s/m", any, "K_v^r, reference velocity gain"),
      number("kd_ref_per_m", &P::kd_ref_per_m, "1/m", any, "K_d^r, reference displacement gain"),
      number("ka_fb_s2_per_m", &P::ka_fb_s2_per_m, "s^2/m", any, "K_a^f, acceleration feedback gain"),
      number("kv_fb_s_per_m", &P::kv_fb_s_per_m, "s/m", any, "K_v^f, velocity feedback gain"),
      number("kd_fb_per_m", &P::kd_fb_per_m, "1/m", any, "K_d^f, displacement feedback gain"),
  };
  return t;
}

void TvcGains::validate(const std::string& where) const { check_params(table(), *this, where); }

void CompensatorSensorErrors::validate(const std::string& where) const {
  check::half_open(where, "compensator_acceleration_error", acceleration, -0.99, 0.99);
  check::half_open(where, "compensator_force_error", force, -0.99, 0.99);
}

}  // namespace shakearray
