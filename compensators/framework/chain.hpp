#pragma once
// Compensators in series: an ordered chain ([[compensators]] in a configuration,
// docs/compensators.md, "Ports and chains"), itself a compensator.
//
// Each tick the members run in order. Member k sees the loop signals as the members before
// it left them: each table's reference acceleration, velocity and displacement plus their
// command corrections so far (dr), and TVC's drive plus what those corrections and the drive
// corrections so far (du) add to it, K_ref dr + du (K_ref TVC's reference gains, or a
// black-box table's command selection: ModelParams::control_gains). Every other signal is the
// loop's own. The chain's output is the sum of the members' command corrections and the sum
// of their drive corrections, which the loop applies as it applies one compensator's.
//
// A chain of LTI members is LTI: realization() is the series interconnection of the
// members' continuous realizations with exactly these ties, and discrete_realization() the
// same of their discretizations, which is what step() runs (so the frequency views take a
// chain as they take one compensator). With a member that is not LTI the chain is not.

#include <memory>
#include <string>
#include <vector>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/model.hpp"

namespace shakearray {

class CompensatorChain final : public Compensator {
 public:
  /// `members` in order, none null, at least one. Throws std::invalid_argument otherwise.
  CompensatorChain(std::vector<std::unique_ptr<Compensator>> members, const ModelParams& model);

  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  void reset() noexcept override;
  [[nodiscard]] unsigned ports() const noexcept override { return ports_; }
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  void step_with_command(const LoopSignals& in, std::span<double> command_correction,
                         std::span<double> drive_correction) noexcept override;
  [[nodiscard]] std::vector<std::string> required_signals() const override;
  [[nodiscard]] const StateSpace* realization() const noexcept override { return lti_ ? &continuous_ : nullptr; }
  [[nodiscard]] DiscreteRealization discrete_realization() const noexcept override;
  [[nodiscard]] std::vector<EstimateTrack> estimates() const override;
  [[nodiscard]] std::vector<CompensatorEvent> events() const override;

  [[nodiscard]] std::size_t size() const noexcept { return members_.size(); }
  [[nodiscard]] const Compensator& member(std::size_t k) const { return *members_.at(k); }

 private:
  std::vector<std::unique_ptr<Compensator>> members_;
  std::string name_;
  int N_ = 0;
  unsigned ports_ = 0;
  Eigen::MatrixXd K_ref_;  // N x 3N
  // Per tick, allocated once: the members' signals, each member's outputs, their sums.
  std::vector<double> signals_, cmd_, drv_, acc_cmd_, acc_drv_;
  // The composed realizations (LTI chains).
  bool lti_ = false;
  StateSpace continuous_;
  Eigen::MatrixXd Ad_, Bd_, Cd_, Dd_;
  std::vector<std::size_t> input_index_, output_table_;
  std::vector<int> output_port_;
};

}  // namespace shakearray
