#include "shakearray/core/simulation_options.hpp"

#include <string>

#include "shakearray/core/validate.hpp"

namespace shakearray {

void SimulationOptions::validate() const {
  const std::string w = "simulate";
  check::finite(w, "sample_rate_hz", sample_rate_hz);
  if (sample_rate_hz < 1024.0 || sample_rate_hz > 8192.0)
    check::fail(w, "sample_rate_hz", sample_rate_hz, "must be in [1024, 8192]");
  if (delay_samples < 0 || delay_samples > 64) check::fail(w, "delay_samples", delay_samples, "must be in [0, 64]");
  check::positive(w, "supply_pressure_pa", supply_pressure_pa);
  check::positive(w, "drive_limit", drive_limit);
  check::positive("table", "stroke_m", stroke_m);
  check::non_negative(w, "noise_displacement_m", noise_displacement_m);
  check::non_negative(w, "noise_velocity_m_s", noise_velocity_m_s);
  check::non_negative(w, "noise_acceleration_m_s2", noise_acceleration_m_s2);
  check::non_negative(w, "noise_delta_p_pa", noise_delta_p_pa);
  check::positive(w, "adc_range_delta_p_pa", adc_range_delta_p_pa);
  if (adc_bits < 0 || adc_bits > 32) check::fail(w, "adc_bits", adc_bits, "must be in [0, 32] (0 = off)");
  check::positive(w, "adc_range_displacement_m", adc_range_displacement_m);
  check::positive(w, "adc_range_velocity_m_s", adc_range_velocity_m_s);
  check::positive(w, "adc_range_acceleration_m_s2", adc_range_acceleration_m_s2);
  if (rk4_substeps < 1 || rk4_substeps > 64) check::fail(w, "rk4_substeps", rk4_substeps, "must be in [1, 64]");
  safety.fallback.validate(sample_rate_hz);
}

}  // namespace shakearray
