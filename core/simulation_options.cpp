#include "shakearray/core/simulation_options.hpp"

#include <string>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<SimulationOptions>& SimulationOptions::table() {
  using O = SimulationOptions;
  const Range positive = Range::above(0.0), non_negative = Range::at_least(0.0);
  static const ParamTable<O> t{
      number("sample_rate_hz", &O::sample_rate_hz, "Hz", Range::closed(100.0, 65536.0), "the controller's rate fs"),
      integer("delay_samples", &O::delay_samples, 0, 64, "computational delay of whole samples"),
      flag("valve_flow_nonlinearity", &O::valve_flow_nonlinearity, "the valve's sqrt(P_s - sign(x_v) p_L) law"),
      number("supply_pressure_pa", &O::supply_pressure_pa, "Pa", positive, "P_s, for the nonlinearity"),
      integer("rk4_substeps", &O::rk4_substeps, 1, 64, "RK4 steps per tick (nonlinear plant)"),
      flag("drive_saturation", &O::drive_saturation, "|u_v| held within drive_limit"),
      number("drive_limit", &O::drive_limit, "1", positive, "1 = full opening"),
      flag("stroke_limit", &O::stroke_limit, "stop the run at the stroke (table.stroke_m)"),
      flag("sensor_noise", &O::sensor_noise, "seeded white noise on the sensors"),
      number("noise_displacement_m", &O::noise_displacement_m, "m", non_negative, "standard deviation"),
      number("noise_velocity_m_s", &O::noise_velocity_m_s, "m/s", non_negative, "standard deviation"),
      number("noise_acceleration_m_s2", &O::noise_acceleration_m_s2, "m/s^2", non_negative, "standard deviation"),
      rng_seed("seed", &O::seed, "the noise's generator"),
      integer("adc_bits", &O::adc_bits, 0, 32, "quantization (0 = off)"),
      number("adc_range_displacement_m", &O::adc_range_displacement_m, "m", positive, "+- full scale"),
      number("adc_range_velocity_m_s", &O::adc_range_velocity_m_s, "m/s", positive, "+- full scale"),
      number("adc_range_acceleration_m_s2", &O::adc_range_acceleration_m_s2, "m/s^2", positive, "+- full scale"),
  };
  return t;
}

void SimulationOptions::validate() const {
  const std::string w = "simulate";
  check_params(table(), *this, w);
  check::positive("table", "stroke_m", stroke_m);
  check::non_negative(w, "noise_delta_p_pa", noise_delta_p_pa);
  check::positive(w, "adc_range_delta_p_pa", adc_range_delta_p_pa);
  safety.fallback.validate(sample_rate_hz);
}

}  // namespace shakearray
