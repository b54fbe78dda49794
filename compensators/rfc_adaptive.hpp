#pragma once
// Adaptive RFC: the reaction force compensation of rfc.hpp with its specimen model kept
// current online, for a specimen whose stiffness changes during the test (damage).
//
// The specimen is the lumped one (one mass M on springs k and dampers c to its n attached
// tables). With S the sum of its forces on the tables and A the sum of the attached tables'
// accelerations, Newton (M q'' = -S) and the specimen's equation give
//   M s^2 S = -c (n s S + M s A) - k (n S + M A),
// an equation error linear in theta = [c, k], with M as modelled. Both sides are measured:
// S from the tables' own balance, S = sum (M_T a_m - A_p p_m) (FFC's force estimate, eq. 12),
// A = sum a_m, both through the sensors, which commute with the linear equation; a
// state-variable filter F (ffc_adaptive.hpp) makes every term proper. EquationErrorRls
// (framework/online_estimator.hpp) estimates theta on the worker thread, which also discretizes the model
// specimen (Tustin) for the new k and c; the tick swaps the model's matrices in between
// ticks and keeps its state, and the inverse chains after it (rfc.hpp) stay fixed.
// Estimates: specimen.stiffness_n_per_m (k), specimen.damping_n_s_per_m (c) and
// specimen.natural_frequency_hz (sqrt(n k / M) / 2 pi, with the tables held still).
// k is kept within [0.1, 10] times its starting value and c >= 0. Needs the delta-P (or
// force) sensor besides what RFC reads.

#include <memory>

#include "shakearray/compensators/framework/lti.hpp"
#include "shakearray/compensators/framework/online_estimator.hpp"
#include "shakearray/compensators/rfc.hpp"

namespace shakearray {

struct AdaptiveRfcParams : RfcParams, OnlineParams {
  [[nodiscard]] static const ParamTable<AdaptiveRfcParams>& table();
  /// RFC's checks and the estimator's (framework/online_estimator.hpp).
  void validate(double sample_rate_hz) const;
};

class AdaptiveReactionForce final : public Compensator {
 public:
  /// Throws std::invalid_argument if the specimen is not one mass on springs to its tables.
  AdaptiveReactionForce(const ModelParams& model, const AdaptiveRfcParams& p, double sample_rate_hz,
                        int delay_samples = 0);
  ~AdaptiveReactionForce() override;
  [[nodiscard]] std::string_view name() const noexcept override { return "rfc_adaptive"; }
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override;
  [[nodiscard]] std::vector<EstimateTrack> estimates() const override;
  /// Blocks the estimator could not take in time (wait_for_estimate = false only).
  [[nodiscard]] std::uint64_t dropped_blocks() const noexcept { return worker_->dropped_blocks(); }

 private:
  void process(std::span<const double> block, std::span<double> estimate, double in_use_at_s,
               EstimateHistory& history);
  void reset_worker();
  void adopt(std::span<const double> e) noexcept;

  AdaptiveRfcParams p_;
  double fs_ = 0.0, mass_ = 0.0, k0_ = 0.0, c0_ = 0.0;
  int n_tables_ = 0, attached_ = 0;
  std::vector<int> tables_;  // of each attachment
  std::vector<double> table_mass_, area_;
  // The tick's: the model specimen (Tustin, state z), then the fixed inverse chains.
  double k_ = 0.0, c_ = 0.0;
  Eigen::Matrix2d Ad_, Bd_;
  Eigen::RowVector2d Cd_, Dd_;
  Eigen::Vector2d z_, zn_, xv_;
  TustinFilter chains_;  // table i's force -> its drive correction
  Eigen::VectorXd force_;
  std::vector<std::size_t> x_, v_, a_, p_idx_;  // per attachment: x_m, v_m; per table: a_m, p_m
  // The worker's.
  TustinFilter sf_, af_;  // [F, sF, s^2 F] of S, [F, sF] of A
  EquationErrorRls rls_;  // theta = [c, k]
  Eigen::VectorXd in_ = Eigen::VectorXd::Zero(1), phi_ = Eigen::VectorXd::Zero(2);
  std::unique_ptr<BlockWorker> worker_;  // last: stopped first
};

void register_adaptive_rfc(CompensatorRegistry& r);

}  // namespace shakearray
