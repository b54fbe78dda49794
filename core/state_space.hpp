#pragma once
// Continuous-time linear state space with named, unit-carrying signals:
//   x' = A x + B u,   y = C x + D u.
// Frequency response convention (used everywhere in ShakeArray): H(j 2 pi f) =
// C (j 2 pi f I - A)^-1 B + D with f in Hz; magnitudes are reported in dB
// (20 log10 |H|) and phases in degrees, unwrapped.

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <complex>
#include <span>
#include <string>
#include <vector>

#include "shakearray/core/table_params.hpp"

namespace shakearray {

struct Signal {
  std::string name;  // e.g. "table1.acceleration"
  std::string unit;  // e.g. "m/s^2"; "1" for dimensionless
};

struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  std::vector<Signal> states, inputs, outputs;

  [[nodiscard]] Eigen::Index nx() const noexcept { return A.rows(); }
  [[nodiscard]] Eigen::Index nu() const noexcept { return B.cols(); }
  [[nodiscard]] Eigen::Index ny() const noexcept { return C.rows(); }
  /// Throws std::logic_error if matrix sizes and signal lists disagree.
  void check_dimensions() const;
  /// Index of the named input/output; throws std::out_of_range naming the signal.
  [[nodiscard]] Eigen::Index input_index(const std::string& name) const;
  [[nodiscard]] Eigen::Index output_index(const std::string& name) const;
};

/// `second` driven by `first`: first.outputs feed second.inputs one to one.
[[nodiscard]] StateSpace series(const StateSpace& first, const StateSpace& second);

/// Generic LTI blocks. Transfer-function building blocks as state spaces (one input, one
/// output), to assemble realizations by `series`:
///   first_order(b1, b0, a0)            = (b1 s + b0) / (s + a0)
///   second_order(b2, b1, b0, a1, a0)   = (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0)
///   gain(k)
[[nodiscard]] StateSpace first_order(double b1, double b0, double a0);
[[nodiscard]] StateSpace second_order(double b2, double b1, double b0, double a1, double a0);
[[nodiscard]] StateSpace gain(double k);
/// A valve's or a sensor's low pass, SecondOrderParams::at, as a state space.
[[nodiscard]] StateSpace second_order(const SecondOrderParams& p);
/// Block diagonal: each system on its own inputs and outputs.
[[nodiscard]] StateSpace append(const std::vector<StateSpace>& systems);
/// Renames the inputs and outputs (sizes must match).
[[nodiscard]] StateSpace named(StateSpace s, std::vector<Signal> inputs, std::vector<Signal> outputs);

/// The same system keeping only the listed outputs (in that order).
[[nodiscard]] StateSpace select_outputs(const StateSpace& sys, std::span<const Eigen::Index> rows);

/// Evaluates H(j 2 pi f) = C (j 2 pi f I - A)^-1 B + D at many frequencies. In SI units
/// the loop's A has entries from 1e-6 to 1e10, so the system is first balanced by a
/// diagonal similarity (LAPACK dgebal, scaling only); the response is unchanged by it, the
/// rounding is not. Each frequency then solves (sI - A) X = B by a sparse LU with partial
/// pivoting (Eigen::SparseLU, COLAMD column order): an N-table loop is N per-table blocks
/// tied through the specimen, so the work per frequency grows with the nonzeros and their
/// fill, not with n^3, and the pivoting is that of a dense LU.
///
/// Why not one Hessenberg reduction, O(n^2) per frequency (Laub, IEEE Trans. Automatic
/// Control 26(2), 1981): its orthogonal similarity mixes the loop's graded rows. Measured
/// against a dense LU on the balanced system, the Table 1 loop at 0.1 Hz lost three digits
/// (3e-8 relative), and with 1e7 Hz sensors every digit, where the sparse LU agrees with
/// the dense one to 1e-12 and 1e-3. Calls are const and thread-safe.
class FrequencyEvaluator {
 public:
  FrequencyEvaluator() = default;
  explicit FrequencyEvaluator(const StateSpace& sys);
  /// An ny x nu complex matrix.
  [[nodiscard]] Eigen::MatrixXcd operator()(double f_hz) const;
  /// H(j 2 pi f) W for an nu x k input weighting W (that may depend on f): the response to
  /// the k combined inputs u = W v, at the cost of k input columns.
  [[nodiscard]] Eigen::MatrixXcd weighted(double f_hz, const Eigen::MatrixXcd& W) const;
  [[nodiscard]] Eigen::Index nu() const noexcept { return D_.cols(); }
  [[nodiscard]] Eigen::Index ny() const noexcept { return D_.rows(); }

 private:
  Eigen::Index n_ = 0;
  std::vector<Eigen::Triplet<double>> minus_a_;          // -A (balanced), nonzeros and the whole diagonal
  Eigen::SparseMatrix<std::complex<double>> B_, C_, D_;  // inv(T) B, C T, D
};

/// H(j 2 pi f) from the eigendecomposition of the balanced A (Eigen::EigenSolver): with
/// A = V diag(lambda) V^-1, H = (C T V) diag(1 / (s - lambda)) (V^-1 inv(T) B) + D, so a
/// frequency costs O(n nu ny) after one O(n^3) decomposition: the fast evaluator of a
/// tuning's objectives (hundreds of frequencies per candidate). Its rounding grows with the
/// condition number of V, which is large near repeated (defective) poles; FrequencyEvaluator
/// is the accurate one, and a caller that needs digits checks the two against each other
/// (tune/loop_measures.hpp does, at three frequencies, and falls back).
class ModalEvaluator {
 public:
  ModalEvaluator() = default;
  explicit ModalEvaluator(const StateSpace& sys);
  [[nodiscard]] Eigen::MatrixXcd operator()(double f_hz) const;
  /// operator() into H (resized if it is not ny x nu; no allocation when it is).
  void response(double f_hz, Eigen::MatrixXcd& H) const;
  /// The modal factors: H = left() diag(1 / (s - poles())) right() + D.
  [[nodiscard]] const Eigen::MatrixXcd& left() const noexcept { return CV_; }
  [[nodiscard]] const Eigen::MatrixXcd& right() const noexcept { return VB_; }
  /// The eigenvalues [rad/s].
  [[nodiscard]] const Eigen::VectorXcd& poles() const noexcept { return lambda_; }
  /// H(j 2 pi f) by a dense LU with partial pivoting of (sI - A) on the balanced system
  /// (what FrequencyEvaluator agrees with to 1e-12 on the Table 1 loop): the check.
  [[nodiscard]] Eigen::MatrixXcd direct(double f_hz) const;
  /// Whether the modal form agrees with direct() at every f, to `tol` times the largest
  /// |H_ij| seen at those frequencies (so that a response that falls to 1e-7 of its
  /// low-frequency size, where its modal terms cancel, is judged on the scale that matters).
  [[nodiscard]] bool agrees(std::span<const double> f_hz, double tol = 1e-6) const;

 private:
  Eigen::VectorXcd lambda_;
  Eigen::MatrixXcd CV_, VB_, D_;
  Eigen::MatrixXd A_, B_, C_;  // balanced, for direct()
};

/// Diagonal similarity T = diag(scale) that balances A (LAPACK dgebal, job 'S'):
/// inv(T) A T has rows and columns of comparable norm.
[[nodiscard]] Eigen::VectorXd balancing_scale(const Eigen::MatrixXd& A);

/// Zero-order-hold discretization with period T [s]: x[k+1] = Phi x[k] + Gamma u[k],
/// Phi = e^{A T}, Gamma = int_0^T e^{A t} dt B, from the exponential of the augmented
/// matrix [[A, B], [0, 0]] T (computed on the balanced system).
struct DiscreteSystem {
  Eigen::MatrixXd Phi, Gamma;
};
[[nodiscard]] DiscreteSystem discretize_zoh(const StateSpace& sys, double T_s);

/// Frequency response at one frequency [Hz] (balances on every call; use
/// FrequencyEvaluator for many frequencies).
[[nodiscard]] Eigen::MatrixXcd frequency_response(const StateSpace& sys, double f_hz);

/// Eigenvalues of A [rad/s], by LAPACK dgeev (which balances first: without it the
/// eigenvalues of the loop matrices are wrong in the second digit).
[[nodiscard]] Eigen::VectorXcd poles(const StateSpace& sys);

/// n frequencies from f_lo to f_hi [Hz], evenly spaced on a log axis.
[[nodiscard]] std::vector<double> log_frequencies(double f_lo_hz, double f_hi_hz, int n);

}  // namespace shakearray

namespace shakearray {

/// Negative or positive feedback is the controller's business: it is wired as
///   u = Cc xc + Dc [r; y_m],   xc' = Ac xc + Bc [r; y_m],   y_m = plant outputs `measured`.
/// The controller's inputs are the external references r (its first nu_c - |measured|
/// inputs) followed by the measurements. The result has inputs r, the plant's outputs,
/// and states [plant..., controller...]. A measured output that feeds through (a row of
/// plant.D not zero: a linear table's acceleration) makes the loop algebraic, solved through
/// (I - D_c D_p)^-1; std::invalid_argument when that is singular.
[[nodiscard]] StateSpace close_loop(const StateSpace& plant, const StateSpace& controller,
                                    std::span<const Eigen::Index> measured);

}  // namespace shakearray
