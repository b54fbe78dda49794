#include "shakearray/compensators/lti.hpp"

#include <stdexcept>

namespace shakearray {

LtiCompensator::LtiCompensator(StateSpace sys, double fs) : continuous_(std::move(sys)) {
  continuous_.check_dimensions();
  for (const Signal& s : continuous_.inputs) {
    input_index_.push_back(loop_signal_index(s.name));
  }
  for (const Signal& s : continuous_.outputs) {
    const auto [t, sig] = split_table_signal(s.name);
    if (sig != "drive_correction")
      throw std::invalid_argument("compensator output '" + s.name + "' must be table<N>.drive_correction");
    output_table_.push_back(static_cast<std::size_t>(t));
  }
  const double T = 1.0 / fs;
  const Eigen::Index n = continuous_.nx();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd sc = balancing_scale(continuous_.A);
  const Eigen::MatrixXd A = sc.cwiseInverse().asDiagonal() * continuous_.A * sc.asDiagonal();
  const Eigen::MatrixXd B = sc.cwiseInverse().asDiagonal() * continuous_.B;
  const Eigen::MatrixXd C = continuous_.C * sc.asDiagonal();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu((I - 0.5 * T * A).eval());
  Ad_ = lu.solve(I + 0.5 * T * A);
  Bd_ = lu.solve(B) * T;
  Cd_ = C * lu.solve(I);
  Dd_ = continuous_.D + Cd_ * B * (0.5 * T);
  x_.setZero(n);
  xn_.setZero(n);
  u_.setZero(continuous_.nu());
  y_.setZero(continuous_.ny());
}

void LtiCompensator::reset() noexcept { x_.setZero(); }

void LtiCompensator::step(const LoopSignals& in, std::span<double> out) noexcept {
  for (std::size_t k = 0; k < input_index_.size(); ++k) u_(static_cast<Eigen::Index>(k)) = in.values[input_index_[k]];
  y_.noalias() = Cd_ * x_;
  y_.noalias() += Dd_ * u_;
  xn_.noalias() = Ad_ * x_;
  xn_.noalias() += Bd_ * u_;
  x_.swap(xn_);
  for (double& v : out) v = 0.0;
  for (std::size_t j = 0; j < output_table_.size(); ++j)
    if (output_table_[j] < out.size()) out[output_table_[j]] += y_(static_cast<Eigen::Index>(j));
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
