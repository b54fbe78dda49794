#pragma once
// Physical parameters of one electrohydraulic shaking table and its three-variable
// controller. SI units everywhere; the unit is the suffix of every field name.
//
// Defaults are the paper's Table 1 (Li et al., "Effects of Interaction between Dual
// Shaking Tables and Specimen and Force Feedback Compensation Control"), except where
// marked "not in the paper": those values are ShakeArray's documented choices.
//
// Hydraulics (paper eqs. 1-3), per table, with K_ce = K_c + C_c:
//   M_T s^2 x = A_p p_L + f_specimen                      (1, plus the specimen's force)
//   Q_L = A_p s x + V/(4 beta) s p_L + C_c p_L               (2)
//   Q_L = k_q x_v - K_c p_L                                  (3)
// Servo-valve:  x_v = G_sv(s) u_v,  G_sv = w_v^2 / (s^2 + 2 z_v w_v s + w_v^2).
// Sensors:      measured = G_sen(s) * true, same second-order form (w_s, z_s).
// The valve drive u_v and the spool opening x_v are normalized (dimensionless, 1 = full
// opening), so k_q is the flow at full opening in m^3/s. Only k_q times a gain enters the
// linear loop.

#include <complex>
#include <string>

#include "shakearray/core/param_table.hpp"

namespace shakearray {

/// A unit-DC-gain second-order low pass, w^2 / (s^2 + 2 zeta w s + w^2).
struct SecondOrderParams {
  double natural_frequency_hz = 100.0;
  double damping_ratio = 0.7;
  /// Its transfer function at s [rad/s].
  [[nodiscard]] std::complex<double> at(std::complex<double> s) const noexcept;
  /// [valve] and [sensor]: natural_frequency_hz, damping_ratio, with their limits.
  [[nodiscard]] static const ParamTable<SecondOrderParams>& table();
};

struct TableParams {
  double mass_kg = 6000.0;                                // M_T, Table 1
  double piston_area_m2 = 0.011;                          // A_p, Table 1
  double oil_volume_m3 = 2.662e-3;                        // V, Table 1
  double bulk_modulus_pa = 7.0e8;                         // beta, Table 1
  double flow_pressure_coefficient_m5_per_n_s = 2.5e-11;  // K_c, Table 1
  double leakage_coefficient_m5_per_n_s = 0.0;            // C_c, not in the paper (see configs/default.toml)
  double flow_gain_m3_per_s = 0.01;                       // k_q, not in the paper (see configs/default.toml)
  double stroke_m = 0.25;                                 // +- actuator stroke, not in the paper
  SecondOrderParams valve{100.0, 0.7};                    // Table 1
  SecondOrderParams sensor{150.0, 0.7};                   // Table 1

  /// K_ce = K_c + C_c [m^5/(N s)].
  [[nodiscard]] double total_flow_pressure_coefficient() const noexcept {
    return flow_pressure_coefficient_m5_per_n_s + leakage_coefficient_m5_per_n_s;
  }
  /// Oil-column natural frequency of the bare table, sqrt(4 beta A_p^2 / (V M_T)) [rad/s].
  [[nodiscard]] double oil_column_frequency_rad_s() const noexcept;
  /// Table velocity at full valve opening and no load, k_q / A_p [m/s].
  [[nodiscard]] double max_velocity_m_s() const noexcept { return flow_gain_m3_per_s / piston_area_m2; }
  /// [table]: the fields above but valve and sensor, with their units, limits and help.
  [[nodiscard]] static const ParamTable<TableParams>& table();
  /// Throws std::invalid_argument naming the field (prefixed by `where`), its value and the
  /// limit (table()'s, and the valve's and sensor's, named "valve" and "sensor").
  void validate(const std::string& where) const;
};

/// Three-variable control gains (paper eq. 11, default structure of docs/architecture.md):
///   reference generator  G_3(s) = ka_ref + kv_ref/s + kd_ref/s^2   on the reference acceleration,
///   feedback             G_4(s) = G_sen(s) (ka_fb + kv_fb/s + kd_fb/s^2) on the table acceleration,
///   drive                u_v = G_3 u - G_4 a.
/// The drive is normalized, so an acceleration gain is in s^2/m, velocity in s/m, displacement in 1/m.
struct TvcGains {
  double ka_ref_s2_per_m = 0.0;
  double kv_ref_s_per_m = 0.0;
  double kd_ref_per_m = 0.0;
  double ka_fb_s2_per_m = 0.0;
  double kv_fb_s_per_m = 0.0;
  double kd_fb_per_m = 0.0;
  /// [tvc]: the six gains (any finite value).
  [[nodiscard]] static const ParamTable<TvcGains>& table();
  void validate(const std::string& where) const;
  bool operator==(const TvcGains&) const = default;
};

/// Relative gain errors of the measured signals a compensator reads (ModelParams):
/// alpha of the acceleration, gamma of delta-P and force; each in [-0.99, 0.99).
struct CompensatorSensorErrors {
  double acceleration = 0.0;
  double force = 0.0;
  void validate(const std::string& where) const;
};

}  // namespace shakearray
