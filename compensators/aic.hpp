#pragma once
// Online adaptive inverse control ("aic"): a FIR filter per table pair, adapted during the
// run by filtered-x normalized LMS on the measured tracking error, so that every table's
// motion follows its reference with the interaction of the others included.
//
// The correction of table i's drive, at tick n:
//   c_i[n] = sum_j sum_l w_ijl phi_j[n - l D],  l = 0 .. taps - 1,  D = round(tap_spacing_s fs) ticks,
// phi_j = ka_ref a_r,j: TVC's acceleration reference term of table j, so that w acts as a
// correction of the acceleration command, as a drive iteration does offline (the whole
// reference term, with the velocity and displacement ones, would be dominated by the
// displacement at low frequency, where a weight's jitter becomes drive noise); with
// cross = false only w_iil (each table on its own reference). The span, (taps - 1) D,
// must cover the loop's memory: the specimen mode (9 Hz, 3 %) rings for about 0.6 s, and
// a span of 0.5 s (the default) halves the default run's error in one pass where 0.13 s
// takes off a fifth (measured on the default El Centro run).
//
// The error of table k is e_k = G_sen(a_r,k) - a_m,k: the measured acceleration against
// the reference seen through the model's sensor (Tustin), so that the true table motion,
// not the sensor's lagging signal, is what follows the reference (sensor_reference = false:
// e_k = a_r,k - a_m,k). The gradient of e_k with respect to w_ijl is the filtered regressor
//   x_kij[n - l D] = (S_ki * phi_j)[n - l D],
// S_ki the loop's path from a correction of table i's drive to table k's measured
// acceleration: the digital loop under TVC (Simulator::digital_loop) of the model (a
// fit's: `model`), run as a state space per (i, j) pair. The loop's memory (hundreds of
// ticks) lies between a weight and its effect, which makes plain filtered-x LMS unstable at
// any useful step; the modified filtered-x form takes it out: the error the weights now
// would give,
//   e'_k = e_k + (S * c)_k - sum_ijl w_ijl x_kij[n - l D],
// (S * c the model's response to the corrections actually applied), is a linear regression
// in w, and the normalized LMS update on it,
//   w_ijl += mu e'_k x_kij[n - l D] / (eps + P),
// is stable for mu < 2. P is the running power of all filtered regressors over the filter's
// span (times the taps), eps = taps N^2 (1e-3 m/s^2)^2 so that nothing adapts while the
// references rest.
//
// Cost per tick: N^2 + 1 state-space steps of the loop's size plus 2 N^3 taps multiply-adds,
// or, where the loop's modes are well conditioned (modal()), one dense step and N diagonal
// ones, N^3 modal sums and the taps;
// nothing is allocated in step(). The loop model's error is what limits it: the
// filtered-x gradient is right while the phase error of S stays below 90 degrees.

#include <memory>

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/registry.hpp"
#include "shakearray/core/compensator.hpp"
#include "shakearray/core/dense_kernel.hpp"
#include "shakearray/core/model.hpp"

namespace shakearray {

struct AicParams {
  double taps = 64.0;            // FIR taps per table pair
  double tap_spacing_s = 0.008;  // between taps, rounded to whole ticks
  double step_size = 0.01;       // mu, normalized
  bool cross = true;             // filters between tables (the interaction)
  bool sensor_reference = true;  // the error against G_sen(a_r)
  std::string model;             // a fit.toml for the loop model; "" = the configured one
  [[nodiscard]] static const ParamTable<AicParams>& table();
  void validate(double sample_rate_hz) const;
};

class AdaptiveInverseControl final : public Compensator {
 public:
  AdaptiveInverseControl(const ModelParams& model, const AicParams& p, double sample_rate_hz, int delay_samples = 0);
  [[nodiscard]] std::string_view name() const noexcept override { return "aic"; }
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override;
  /// The weights, w(i, j, l) at [(i N + j) taps + l].
  [[nodiscard]] std::vector<double> weights() const;
  /// Starting weights for the next reset() (a warm start, e.g. from an earlier run's
  /// weights()); std::invalid_argument for another size.
  void set_initial_weights(std::vector<double> w);
  /// Whether the filtered regressors run in the loop's modal coordinates (N state vectors)
  /// rather than as N^2 dense state steps: see set_up_modal.
  [[nodiscard]] bool modal() const noexcept { return modal_; }
  /// The dense form instead (the modal form's check in the tests); call before reset() and
  /// the first step.
  void use_dense_form() noexcept { modal_ = false; }

 private:
  void set_up_modal(const StateSpace& S);
  // The taps, this tick (aic.cpp): kN the table count if the compiler knows it, else 0.
  template <std::size_t kN>
  void taps(double mu) noexcept;
  AicParams p_;
  int N_ = 0;
  std::size_t L_ = 0, D_ = 1, span_ = 1;  // taps, spacing, history length (L - 1) D + 1
  double ka_ref_ = 0.0;                   // the loop's acceleration reference gain (TVC's)
  double kd_ref_ = 0.0;                   // a black-box table's displacement command gain (lti_table.hpp)
  // The correction path S, one tick a step: its step [A B] and output C as SIMD products
  // (core/dense_kernel.hpp), one column of the states at a time: the N^2 filtered-x states
  // and the corrections' state, each a product of the same A.
  DenseKernel step_, out_;
  Eigen::VectorXd bin_;                   // N: the input of one state column's step
  Eigen::MatrixXd Z_, Zn_;                // its state per (i, j) pair: nz x N^2
  // The same filtered regressors in the loop's modal coordinates (where they pass set_up_modal's
  // check of the impulse response against the dense form), with A = V diag(lambda)
  // V^-1 (modal_): the pair (i, j)'s state is V diag(V^-1 B e_i) r_j,
  // with r_j[n+1] = diag(lambda) r_j[n] + phi_j[n] for all modes at once, so N state
  // vectors replace N^2, and x_kij = Re sum_m G(k N + i, m) r_jm, G(kN+i, m) = (C V)(k, m)
  // (V^-1 B)(m, i), times 2 for a complex pair (of which one mode is kept). Real and
  // imaginary parts apart, mode-major: lr_, li_ (M), rr_, ri_ (N x M), gr_, gi_ (N^2 x M).
  bool modal_ = false;
  std::size_t M_ = 0;
  std::vector<double> lr_, li_, rr_, ri_, gr_, gi_;
  Eigen::MatrixXd F_;                     // this tick's filtered regressors: N x N^2, (k, i N + j)
  Eigen::VectorXd zc_, zcn_, yc_, cvec_;  // the path's state under the corrections applied, its output
  std::vector<double> phi_;               // span x N ring of phi_j
  std::vector<double> x_;                 // span x (N N^2) ring of the filtered regressors
  std::size_t head_ = 0;
  std::vector<std::size_t> slot_;  // this tick's ring slot of each tap
  std::vector<double> w_, w0_;  // tap-major: w(i, j, l) at [l N^2 + i N + j]
  struct Pair {
    std::size_t c, i, j;  // c = i N + j
  };
  std::vector<Pair> pairs_;  // the pairs with a filter (all, or i = j without cross)
  std::vector<double> acc_;  // N^3: the taps' sums
  std::vector<TustinFilter> sensor_;  // G_sen per table, for the error
  Eigen::VectorXd one_;
  std::vector<double> e_;
  double power_ = 0.0, eps_ = 0.0;
};

void register_aic(CompensatorRegistry& r);

}  // namespace shakearray
