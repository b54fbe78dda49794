#pragma once
// Three-variable control (TVC), default structure (paper eq. 11, docs/architecture.md).
//
// Reference generator, per table: from the reference acceleration u [m/s^2] it forms the
// consistent references a_r = u, v_r = integral of u, d_r = integral of v_r. In the time
// view these come from the baseline-corrected record instead.
//   inputs  table{i}.reference_acceleration [m/s^2]
//   states  table{i}.reference_velocity [m/s], table{i}.reference_displacement [m]
//   outputs table{i}.reference_{acceleration,velocity,displacement}
//
// Feedback law, per table (static, no states):
//   u_v = ka_ref a_r + kv_ref v_r + kd_ref d_r - (ka_fb a_m + kv_fb v_m + kd_fb x_m)
// where a_m, v_m, x_m are the sensor outputs (G_sen applied to the true signals), so
// that in the Laplace domain u_v = G_3(s) u - G_4(s) a with
//   G_3 = ka_ref + kv_ref/s + kd_ref/s^2,  G_4 = G_sen (ka_fb + kv_fb/s + kd_fb/s^2).
//   inputs  [3N references (a_r, v_r, d_r per table); 3N measurements (x_m, v_m, a_m per table)]
//   outputs table{i}.valve_drive [1]
//
// Gain design (design_tvc): pole placement on the bare table's characteristic polynomial
// *with* the servo-valve and sensor dynamics,
//   chi(s) = D_v(s) D_s(s) [ (V M_T / 4 beta A_p^2) s^3 + (K_ce M_T / A_p^2) s^2 + s ]
//            + (k_q / A_p) w_v^2 w_s^2 (ka_fb s^2 + kv_fb s + kd_fb),
// with D_v = s^2 + 2 z_v w_v s + w_v^2 and D_s likewise. chi is linear in the three
// feedback gains, so requiring chi(lambda) = 0 at one real pole lambda_1 = -2 pi f_d and
// at one complex pair (w_c, z_c) gives three linear equations with an exact solution.
// The other four roots (valve and sensor modes) fall where they fall; the design is
// accepted only after the whole loop is checked (see README: the TVC design).
// The reference gains invert the rigid-table dynamics so that a = u at low frequency:
//   kd_ref = kd_fb,  kv_ref = kv_fb + A_p/k_q,  ka_ref = ka_fb + K_ce M_T / (A_p k_q).

#include <array>
#include <complex>

#include "shakearray/core/table_params.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray {

/// The references TVC is fed, from the reference accelerations a_j: per table
/// [a_r, v_r, d_r] with v_r' = a_r and d_r' = v_r (two integrators, feed-forward only).
[[nodiscard]] StateSpace reference_generator(int n_tables);
/// Its transfer matrix at f > 0 [Hz], exactly: 3N x N, column j holding 1, 1/s and 1/s^2
/// (s = j 2 pi f) in the rows of table j's a_r, v_r and d_r.
[[nodiscard]] Eigen::MatrixXcd reference_generator_response(int n_tables, double f_hz);
/// The same as W0 + W1/s + W2/s^2: the three constant 3N x N matrices {W0, W1, W2}.
[[nodiscard]] std::array<Eigen::MatrixXd, 3> reference_generator_coefficients(int n_tables);
[[nodiscard]] StateSpace tvc_feedback(int n_tables, const TvcGains& gains);

/// Target closed-loop poles of the bare table (see the header comment).
struct TvcDesignTargets {
  double displacement_pole_hz = 2.0;  // real pole at -2 pi f_d
  double pair_frequency_hz = 40.0;    // complex pair: natural frequency w_c = 2 pi f_c
  double pair_damping_ratio = 0.9;    // and damping ratio z_c, 0 < z_c < 1
  /// tune's tvc_design.* variables.
  [[nodiscard]] static const ParamTable<TvcDesignTargets>& table();
  void validate() const;
};

[[nodiscard]] TvcGains design_tvc(const TableParams& table, const TvcDesignTargets& targets);

/// chi(s) of the header comment for one bare table under the given feedback gains.
[[nodiscard]] std::complex<double> tvc_characteristic(const TableParams& table, const TvcGains& gains,
                                                      std::complex<double> s);

}  // namespace shakearray
