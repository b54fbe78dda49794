#include "shakearray/compensators/framework/lti.hpp"

#include <stdexcept>

namespace shakearray {

TustinFilter::TustinFilter(const StateSpace& sys, double fs) {
  const double T = 1.0 / fs;
  const Eigen::Index n = sys.nx();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd sc = balancing_scale(sys.A);
  const Eigen::MatrixXd A = sc.cwiseInverse().asDiagonal() * sys.A * sc.asDiagonal();
  const Eigen::MatrixXd B = sc.cwiseInverse().asDiagonal() * sys.B;
  const Eigen::MatrixXd C = sys.C * sc.asDiagonal();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu((I - 0.5 * T * A).eval());
  Ad_ = lu.solve(I + 0.5 * T * A);
  Bd_ = lu.solve(B) * T;
  Cd_ = C * lu.solve(I);
  Dd_ = sys.D + Cd_ * B * (0.5 * T);
  x_.setZero(n);
  y_.setZero(sys.ny());
  // [y; x'] = [Cd Dd; Ad Bd] [x; u]: one SIMD product a sample (core/dense_kernel.hpp).
  // (A comma initializer only for a matrix with entries: blocks placed in one without
  // any, a gain's or a system's without inputs, would offset its null data.)
  Eigen::MatrixXd left(sys.ny() + n, n), right(sys.ny() + n, Bd_.cols());
  if (left.size() > 0) left << Cd_, Ad_;
  if (right.size() > 0) right << Dd_, Bd_;
  step_ = DenseKernel(left, right);
  out_.setZero(sys.ny() + n);
}

const Eigen::VectorXd& TustinFilter::step(const Eigen::VectorXd& u) noexcept {
  step_.apply(x_, u, &out_);
  y_ = out_.head(y_.size());
  x_ = out_.tail(x_.size());
  return y_;
}

StateSpace continuous_from_tustin(const StateSpace& d, double fs) {
  d.check_dimensions();
  const double T = 1.0 / fs;
  const Eigen::Index n = d.nx();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::FullPivLU<Eigen::MatrixXd> lu((d.A + I).eval());
  if (n > 0 && !lu.isInvertible())
    throw std::invalid_argument("a discrete compensator with a pole at z = -1 has no continuous realization");
  StateSpace c = d;
  if (n == 0) return c;
  const Eigen::MatrixXd inv = lu.inverse();
  c.A = (2.0 / T) * (d.A - I) * inv;
  c.B = (2.0 / T) * inv * d.B;
  c.C = 2.0 * d.C * inv;
  c.D = d.D - d.C * inv * d.B;
  return c;
}

LtiCompensator::LtiCompensator(StateSpace sys, double fs) : continuous_(std::move(sys)) {
  continuous_.check_dimensions();
  for (const Signal& s : continuous_.inputs) {
    input_index_.push_back(loop_signal_index(s.name));
  }
  for (const Signal& s : continuous_.outputs) {
    const auto [t, sig] = split_table_signal(s.name);
    const int port = output_port(sig);
    if (port < 0)
      throw std::invalid_argument("compensator output '" + s.name +
                                  "' must be table<N>.drive_correction, or table<N>.command_acceleration, "
                                  "_velocity or _displacement (the command port)");
    output_table_.push_back(static_cast<std::size_t>(t));
    output_port_.push_back(port);
    if (port > 0) ports_ |= kCommandPort;
  }
  filter_ = TustinFilter(continuous_, fs);
  u_.setZero(continuous_.nu());
}

void LtiCompensator::reset() noexcept { filter_.reset(); }

void LtiCompensator::step(const LoopSignals& in, std::span<double> out) noexcept {
  run_tick({}, out, in);
}

void LtiCompensator::step_with_command(const LoopSignals& in, std::span<double> command,
                                       std::span<double> drive) noexcept {
  if ((ports_ & kCommandPort) == 0) {
    // Drive port only: through step(), which a derived class may override.
    for (double& v : command) v = 0.0;
    step(in, drive);
    return;
  }
  run_tick(command, drive, in);
}

void LtiCompensator::run_tick(std::span<double> command, std::span<double> drive, const LoopSignals& in) noexcept {
  for (std::size_t k = 0; k < input_index_.size(); ++k) u_(static_cast<Eigen::Index>(k)) = in.values[input_index_[k]];
  const Eigen::VectorXd& y = filter_.step(u_);
  for (double& v : drive) v = 0.0;
  for (double& v : command) v = 0.0;
  for (std::size_t j = 0; j < output_table_.size(); ++j) {
    const std::size_t t = output_table_[j];
    const double v = y(static_cast<Eigen::Index>(j));
    if (output_port_[j] == 0) {
      if (t < drive.size()) drive[t] += v;
    } else {
      // Without a command span (step()), the command outputs have nowhere to go: the
      // loop always steps a compensator with the command port through step_with_command.
      const std::size_t at = t * kCommandPerTable + static_cast<std::size_t>(output_port_[j] - 1);
      if (at < command.size()) command[at] += v;
    }
  }
}

std::vector<std::string> LtiCompensator::required_signals() const {
  std::vector<std::string> out;
  for (const Signal& s : continuous_.inputs) {
    const std::string sig = split_table_signal(s.name).signal;
    if (std::find(out.begin(), out.end(), sig) == out.end()) out.push_back(sig);
  }
  return out;
}

}  // namespace shakearray
