#pragma once
// Adaptive FFC: the given_motion inverse of ffc.hpp kept current by recursive least squares
// while the test runs, for an oil whose bulk modulus drifts (air, temperature).
//
// The inverse is C = (a s + b) / (A_p G_sv), a = V / (4 beta k_q), b = K_ce / k_q
// (ffc.hpp). The tick runs the fixed filter H of ffc.hpp's inverse_basis on the force
// estimate F_T and forms the correction -(a y_1 + b y_2) with the a and b in use; a and b
// change between ticks, never the filter, so an update causes no transient.
//
// The estimator, on the worker thread (framework/online_estimator.hpp), per table: the pressure equation
//   k_q x_v = (V / 4 beta) p_L' + K_ce p_L + A_p v          (paper eqs. 2-3)
// divided by k_q, with x_v = G_sv u the valve's response to the drive u that reaches it,
// and every signal through the sensors G_sen (the measured p_m = G_sen p_L, v_m = G_sen v)
// and a state-variable filter F(s) = w_f^2 / (s^2 + 2 0.7 w_f s + w_f^2), all linear and so
// commuting:
//   G_sen G_sv F u = a (s F p_m) + b (F p_m) + c (F v_m),     c = A_p / k_q,
// an equation error linear in theta = [a, b, c] (Rls, online.hpp, on theta scaled by its
// starting value and the rows by a running RMS, updated only while the test moves). The
// drive side is the exact zero-order-hold discretization (the drive is held); the measured
// side is Tustin's (sampled continuous signals). The drive u is TVC's plus this
// compensator's own correction, delayed by the loop's delay_samples; drive saturation is
// not seen (keep the drive unsaturated, or the estimate is biased while it saturates).
// The valve and the sensors are the model's (a fit's: `model`), not adapted. Reported
// as estimates(): beta = V c / (4 a A_p), K_ce = b A_p / c, k_q = A_p / c per table, with V and
// A_p the model's geometry.

#include <memory>

#include "shakearray/compensators/ffc.hpp"
#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/online_estimator.hpp"

namespace shakearray {

struct AdaptiveFfcParams : FfcParams, OnlineParams {
  [[nodiscard]] static const ParamTable<AdaptiveFfcParams>& table();
  /// FFC's checks, the estimator's (framework/online_estimator.hpp), and the given_motion inverse.
  void validate(double sample_rate_hz) const;
};

class AdaptiveForceFeedback final : public Compensator {
 public:
  AdaptiveForceFeedback(const ModelParams& model, const AdaptiveFfcParams& p, double sample_rate_hz,
                        int delay_samples = 0);
  ~AdaptiveForceFeedback() override;
  [[nodiscard]] std::string_view name() const noexcept override { return "ffc_adaptive"; }
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override;
  [[nodiscard]] std::vector<EstimateTrack> estimates() const override;
  /// Blocks the estimator could not take in time (wait_for_estimate = false only).
  [[nodiscard]] std::uint64_t dropped_blocks() const noexcept { return worker_->dropped_blocks(); }

 private:
  struct Estimator;  // one table's filters and RLS, on the worker
  void process(std::span<const double> block, std::span<double> estimate, double in_use_at_s,
               EstimateHistory& history);
  void reset_estimators();

  AdaptiveFfcParams p_;
  int n_ = 0;
  std::vector<double> a0_, b0_, c0_, volume_, area_;
  // The tick's.
  TustinFilter basis_;  // [a_m, p_m] per table -> [s H F_T, H F_T] per table
  Eigen::VectorXd u_;
  std::vector<double> a_, b_;
  std::vector<std::size_t> acc_, force_, vel_, tvc_;
  bool load_cell_ = false;
  // The worker's.
  std::vector<std::unique_ptr<Estimator>> estimators_;
  std::unique_ptr<BlockWorker> worker_;  // last: stopped first
};

void register_adaptive_ffc(CompensatorRegistry& r);

}  // namespace shakearray
