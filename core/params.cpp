#include "shakearray/core/params.hpp"

#include <cmath>

#include "shakearray/core/validate.hpp"

namespace shakearray {

double TableParams::oil_column_frequency_rad_s() const noexcept {
  return std::sqrt(4.0 * bulk_modulus_pa * piston_area_m2 * piston_area_m2 / (oil_volume_m3 * mass_kg));
}

static void validate_second_order(const std::string& where, const SecondOrderParams& p) {
  check::positive(where, "natural_frequency_hz", p.natural_frequency_hz);
  check::positive(where, "damping_ratio", p.damping_ratio);
}

void TableParams::validate(const std::string& where) const {
  check::positive(where, "mass_kg", mass_kg);
  check::positive(where, "piston_area_m2", piston_area_m2);
  check::positive(where, "oil_volume_m3", oil_volume_m3);
  check::positive(where, "bulk_modulus_pa", bulk_modulus_pa);
  check::non_negative(where, "flow_pressure_coefficient_m5_per_n_s", flow_pressure_coefficient_m5_per_n_s);
  check::non_negative(where, "leakage_coefficient_m5_per_n_s", leakage_coefficient_m5_per_n_s);
  check::positive(where, "flow_gain_m3_per_s", flow_gain_m3_per_s);
  check::positive(where, "stroke_m", stroke_m);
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

}  // namespace shakearray
