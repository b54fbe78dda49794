#pragma once
// Base of every linear time-invariant compensator: it is given as a continuous-time state
// space (the frequency view uses it exactly) and runs in the time view as its bilinear
// (Tustin) discretization at the controller rate:
//   Ad = (I - A T/2)^-1 (I + A T/2),  Bd = (I - A T/2)^-1 B T,
//   Cd = C (I - A T/2)^-1,            Dd = D + C (I - A T/2)^-1 B T/2,
// whose response at z = e^{jwT} equals the continuous one at w_a = (2/T) tan(w T/2).

#include <Eigen/Dense>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/dense_kernel.hpp"

namespace shakearray {

/// A continuous state space run as its Tustin discretization (above), one sample at a time.
class TustinFilter {
 public:
  TustinFilter() = default;
  TustinFilter(const StateSpace& sys, double sample_rate_hz);
  void reset() noexcept { x_.setZero(); }
  /// Output for input `u` at this sample, then the state to the next; allocates nothing.
  const Eigen::VectorXd& step(const Eigen::VectorXd& u) noexcept;
  [[nodiscard]] const Eigen::MatrixXd& Ad() const noexcept { return Ad_; }
  [[nodiscard]] const Eigen::MatrixXd& Bd() const noexcept { return Bd_; }
  [[nodiscard]] const Eigen::MatrixXd& Cd() const noexcept { return Cd_; }
  [[nodiscard]] const Eigen::MatrixXd& Dd() const noexcept { return Dd_; }

 private:
  Eigen::MatrixXd Ad_, Bd_, Cd_, Dd_;
  DenseKernel step_;  // [Cd Dd; Ad Bd]
  Eigen::VectorXd x_, y_, out_;
};

/// The continuous state space whose Tustin discretization (above) at `sample_rate_hz` is
/// the discrete `discrete` (z[k+1] = A z + B u, y = C z + D u): for a compensator defined in
/// discrete time (a FIR filter), so that LtiCompensator runs it as given and the frequency
/// views take it exactly: A = (2/T)(Ad - I)(Ad + I)^-1, B = (2/T)(Ad + I)^-1 Bd,
/// C = 2 Cd (Ad + I)^-1, D = Dd - Cd (Ad + I)^-1 Bd. Throws std::invalid_argument for a
/// pole at z = -1 (no continuous system has it).
[[nodiscard]] StateSpace continuous_from_tustin(const StateSpace& discrete, double sample_rate_hz);

class LtiCompensator : public Compensator {
 public:
  void reset() noexcept override;
  void step(const LoopSignals& in, std::span<double> drive_correction) noexcept override;
  void step_with_command(const LoopSignals& in, std::span<double> command_correction,
                         std::span<double> drive_correction) noexcept override;
  /// The drive port, and the command port if an output is a command_* one.
  [[nodiscard]] unsigned ports() const noexcept override { return ports_; }
  [[nodiscard]] std::vector<std::string> required_signals() const override;
  [[nodiscard]] const StateSpace* realization() const noexcept override { return &continuous_; }
  [[nodiscard]] DiscreteRealization discrete_realization() const noexcept override {
    return {&filter_.Ad(), &filter_.Bd(), &filter_.Cd(), &filter_.Dd(), input_index_, output_table_, output_port_};
  }
  /// The discretization used in the time view.
  [[nodiscard]] const Eigen::MatrixXd& Ad() const noexcept { return filter_.Ad(); }
  [[nodiscard]] const Eigen::MatrixXd& Bd() const noexcept { return filter_.Bd(); }
  [[nodiscard]] const Eigen::MatrixXd& Cd() const noexcept { return filter_.Cd(); }
  [[nodiscard]] const Eigen::MatrixXd& Dd() const noexcept { return filter_.Dd(); }
  /// Where each input comes from in LoopSignals::values, and which table each output drives.
  [[nodiscard]] const std::vector<std::size_t>& input_indices() const noexcept { return input_index_; }
  [[nodiscard]] const std::vector<std::size_t>& output_tables() const noexcept { return output_table_; }

 protected:
  /// `sys` inputs "table{i}.{signal}", outputs "table{i}.drive_correction" or, for the
  /// command port, "table{i}.command_acceleration" (_velocity, _displacement); throws
  /// std::invalid_argument on a name that is none of these.
  LtiCompensator(StateSpace sys, double sample_rate_hz);

 private:
  StateSpace continuous_;
  TustinFilter filter_;
  std::vector<std::size_t> input_index_;  // into LoopSignals::values
  std::vector<std::size_t> output_table_;
  std::vector<int> output_port_;  // 0 the drive, 1 + k command value k
  unsigned ports_ = kDrivePort;
  Eigen::VectorXd u_;
  void run_tick(std::span<double> command, std::span<double> drive, const LoopSignals& in) noexcept;
};

}  // namespace shakearray
