#pragma once
// The N-table loop under three-variable control, assembled from its blocks:
//
//   reference accelerations u ─► reference generator ─► [a_r v_r d_r] ─► TVC law ─► u_v ─► plant
//                                                                          ▲                │
//                                                                          └── x_m v_m a_m ◄┘
//
// `feedback_loop` is the plant closed by the TVC law, with the 3N references as inputs;
// its eigenvalues are the closed-loop poles checked for stability. `system` is the
// reference generator in series with it, inputs the N reference accelerations: its
// transfer matrix from reference j to table i's acceleration is the paper's H_ij (eq. 10).
// The reference generator's integrators (poles at s = 0) are feed-forward only, outside
// every feedback path, and are not loop poles.

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "shakearray/core/model.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray {

struct ClosedLoop {
  StateSpace feedback_loop;
  StateSpace system;
  Eigen::VectorXcd loop_poles;  // [rad/s]
  // The table accelerations of `feedback_loop`, balanced and Hessenberg-reduced once;
  // acceleration_frf weights its inputs by reference_generator_response (the same
  // transfer as `system`, without the generator's integrators in the solve).
  FrequencyEvaluator acceleration_response;
  int n_tables = 0;
  /// An acceleration-commanded table model's own integrators (poles at s = 0, |s| <= 1e-9,
  /// outside every loop) are not counted unstable.
  bool integrators_allowed = false;

  /// Unstable poles: real part >= -1e-9 |lambda| (marginal poles count as unstable).
  [[nodiscard]] std::vector<std::complex<double>> unstable_poles() const;
  [[nodiscard]] bool stable() const { return unstable_poles().empty(); }
  /// H_ij(f): acceleration of table i [m/s^2] per reference acceleration of table j [m/s^2].
  [[nodiscard]] Eigen::MatrixXcd acceleration_frf(double f_hz) const;
};

class UnstableLoopError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A loop's N x N transfer matrix H_ij(f) (as ClosedLoop::acceleration_frf) from its
/// feedback loop, at any frequency: in the modal form (ModalEvaluator: one eigendecomposition,
/// then a few hundred operations a point) if it agrees with a direct solve to `tol` of the
/// largest entry at `check_hz`, by the exact evaluator otherwise (tune's band_checks for a
/// band; loop_frequency_response's own for freq). Not thread-safe
/// (one scratch matrix); copy it for another thread.
class LoopResponse {
 public:
  LoopResponse(const StateSpace& feedback_loop, int n_tables, std::span<const double> check_hz, double tol = 1e-6);
  [[nodiscard]] Eigen::MatrixXcd operator()(double f_hz, bool diagonal_only = false) const;
  [[nodiscard]] const Eigen::VectorXcd& poles() const noexcept { return poles_; }
  [[nodiscard]] bool modal() const noexcept { return modal_; }
  [[nodiscard]] int n_tables() const noexcept { return n_; }

 private:
  int n_ = 0;
  bool modal_ = false;
  Eigen::VectorXcd poles_;
  Eigen::MatrixXcd CV_, VB_;
  Eigen::MatrixXd D_;
  mutable Eigen::MatrixXcd G_;
  FrequencyEvaluator exact_;
};
/// ClosedLoop::feedback_loop alone (no poles, no evaluator): the plant closed by the TVC law
/// and the compensator, inputs the 3N references. `params` is validated first.
[[nodiscard]] StateSpace feedback_loop(const ModelParams& params, const StateSpace* compensator = nullptr);

/// Builds the loop; `params` is validated first (std::invalid_argument on bad input).
/// `compensator`, if given, is an LTI compensator's continuous realization (inputs
/// "table{i}.{loop signal}", outputs "table{i}.drive_correction"), added to the TVC drive.
[[nodiscard]] ClosedLoop build_closed_loop(const ModelParams& params, const StateSpace* compensator = nullptr);

/// The loop broken at every valve input: the N x N return ratio L(s) from the valve drives
/// u_v to the drive the controller sends back (TVC's feedback law, and the LTI compensator
/// if given) through the plant and its sensors, with the references at zero. The closed
/// loop is u_v = d + L u_v for a drive disturbance d, so the negative-feedback loop gain of
/// the usual margins is -L; the loop-at-a-time gain of table i with the other loops closed
/// is 1 - 1/S_ii with S = (I - L)^-1. Inputs table{i}.valve_drive, outputs
/// table{i}.valve_drive_return. `params` is validated first.
[[nodiscard]] StateSpace valve_return_ratio(const ModelParams& params, const StateSpace* compensator = nullptr);

/// Throws UnstableLoopError with a one-line message naming every unstable pole.
void require_stable(const ClosedLoop& loop);

/// "+0.52 ± 73.1j rad/s (11.6 Hz)" style description of a pole.
[[nodiscard]] std::string describe_pole(std::complex<double> p);

/// H(f) of the loop at each frequency [Hz]: N x N, H(i, j) the acceleration of table i per
/// reference acceleration of table j. Throws std::runtime_error naming the first frequency
/// whose response is not finite. On more than kModalMinPoints frequencies, by the modal form
/// (LoopResponse) where it agrees with the exact evaluator to kModalTolerance of the largest
/// entry at kModalChecks frequencies log-spaced over the grid; by the exact evaluator at
/// every frequency otherwise (a defective or ill-conditioned eigenbasis).
inline constexpr std::size_t kModalMinPoints = 50;
inline constexpr int kModalChecks = 9;
inline constexpr double kModalTolerance = 1e-9;
[[nodiscard]] std::vector<Eigen::MatrixXcd> loop_frequency_response(const ClosedLoop& loop,
                                                                    std::span<const double> f_hz);

/// Poles as JSON: re_rad_s, im_rad_s, natural_frequency_hz, damping_ratio.
[[nodiscard]] nlohmann::json poles_json(const Eigen::VectorXcd& poles);

/// The loop's state space as `freq --export-state-space` writes it: A, B, C, D, the named
/// states, inputs and outputs with their units, the loop poles, and the conventions.
[[nodiscard]] nlohmann::json state_space_json(const ClosedLoop& loop);

}  // namespace shakearray
