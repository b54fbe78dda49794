#pragma once
// Options of the time view (core/simulator.hpp): the controller rate, the computational
// delay, the nonlinearities and limits, sensor noise and quantization. All off by default
// but the rate; units in the field names.

#include <cstdint>

#include "shakearray/core/param_table.hpp"
#include "shakearray/core/safety.hpp"

namespace shakearray {

struct SimulationOptions {
  double sample_rate_hz = 4096.0;  // fs, 1024 to 8192
  int delay_samples = 0;           // computational delay of whole samples
  bool valve_flow_nonlinearity = false;
  double supply_pressure_pa = 21.0e6;  // P_s, for the nonlinearity
  bool drive_saturation = false;
  double drive_limit = 1.0;  // |u_v| <= drive_limit (1 = full opening)
  bool stroke_limit = false;
  double stroke_m = 0.25;  // +- stroke of every actuator
  bool sensor_noise = false;
  double noise_displacement_m = 1e-5;  // standard deviations
  double noise_velocity_m_s = 1e-4;
  double noise_acceleration_m_s2 = 1e-2;
  double noise_delta_p_pa = 1e3;
  std::uint64_t seed = 1;
  int adc_bits = 0;                        // 0 = no quantization
  double adc_range_displacement_m = 0.25;  // +- full scale
  double adc_range_velocity_m_s = 1.0;
  double adc_range_acceleration_m_s2 = 20.0;
  double adc_range_delta_p_pa = 21.0e6;
  int rk4_substeps = 4;
  SafetyOptions safety;  // interlocks and sensor faults (safety.hpp); checked against the tables by Simulator
  /// The [simulate] keys of these fields, with their units, limits and help (the delta-P
  /// sensor's noise and range, stroke_m and safety are set by their owners).
  [[nodiscard]] static const ParamTable<SimulationOptions>& table();
  void validate() const;
};

}  // namespace shakearray
