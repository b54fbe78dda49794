#pragma once
// Analytic transfer matrices of the TVC loop with the paper's lumped specimen, written
// from the paper's equations and independent of the state-space assembly (plant.hpp),
// so that each checks the other.
//
// Paper eq. (11), N = 2, tables identical, specimen tied to both:
//   H11 = H22 = (k_q G_sv / A_p) G_3 (G_p G_Ta s^2 - G_2 G_p1^2) / (G_p G_Ta^2 s^2 - 2 G_2 G_p1^2 G_Ta)
//   H12 = H21 = (k_q G_sv / A_p) G_3  G_2 G_p1^2                 / (G_p G_Ta^2 s^2 - 2 G_2 G_p1^2 G_Ta)
//   G_p = M_p s^2 + 2cs + 2k,  G_p1 = cs + k,  G_2 = (V s / 4 beta + K_c + C_c) / A_p^2   (eq. 9)
//   G_Ta = G_2 (M_T s^2 + cs + k)/s^2 + 1/s + (k_q G_sv / A_p) G_4
// Note on G_Ta: the paper prints the last term as (k_q/A_p) G_4, without G_sv. Deriving
// eq. (11) from eqs. (8)-(9) and the block diagram (Figure 2), where the feedback enters
// before the servo-valve, gives (k_q G_sv / A_p) G_4; we use the derived form (with
// G_4 = G_sen (ka_fb + kv_fb/s + kd_fb/s^2), docs/architecture.md). The printed form would be the
// same only for an ideal valve, G_sv = 1.
//
// Any N, specimen tied to a subset S of the tables (the same derivation, one row per table):
//   Z a = diag(K_i) u,   K_i = (k_q G_sv G_3 / A_p)_i,
//   Z_ii = G_2,i (M_T,i + [i in S] G_p1 / s^2) + 1/s + (k_q G_sv G_4 / A_p)_i,
//   Z_ij -= G_2,i G_p1^2 / (s^2 G_p)  for i, j in S,   G_p = M_p s^2 + n_S (cs + k).
// For N = 2, S = {1, 2} this is eq. (11).

#include <Eigen/Dense>
#include <complex>

#include "shakearray/core/model.hpp"

namespace shakearray::analytic {

struct DualTableResponse {
  std::complex<double> h11, h12;
};

/// Paper eq. (11) at s [rad/s] (use s = j 2 pi f).
[[nodiscard]] DualTableResponse paper_eq11(const TableParams& table, const LumpedSpecimen& specimen,
                                           const TvcGains& gains, std::complex<double> s);

/// Force feedback compensation at one s, for the analytic view (compensators/ffc.hpp):
/// the drive gets -compensator * F_T, F_T = G_sen [(1 - alpha) M_T a - (1 - gamma) A_p p_L],
/// `compensator` = C(s) (the ideal inverse) or C(s) L(s) (the realized one).
struct ForceFeedbackAt {
  std::complex<double> compensator;
  double acceleration_error = 0.0;  // alpha
  double force_error = 0.0;         // gamma
};

/// The N-table transfer matrix H (N x N) at s, for params with a lumped specimen
/// (params.lumped set), optionally with force feedback compensation on every table
/// (identical tables). With A_p p_L,i = M_T a_i + E_i (E_i the specimen's pull, eq. 5),
/// each row becomes
///   K_i u_i = [1/s + G_2 M_T + k_q G_sv G_4 / A_p + k_q G_sv C G_sen (gamma - alpha) M_T / A_p] a_i
///             + [G_2 - k_q G_sv C G_sen (1 - gamma) / A_p] E_i.
/// Throws std::invalid_argument without a lumped specimen.
[[nodiscard]] Eigen::MatrixXcd lumped_transfer_matrix(const ModelParams& params, std::complex<double> s,
                                                      const ForceFeedbackAt* ffc = nullptr);

}  // namespace shakearray::analytic
