#include "shakearray/compensators/mcs.hpp"

#include <cmath>
#include <numbers>

#include "shakearray/core/state_space.hpp"
#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<McsParams>& McsParams::table() {
  static const ParamTable<McsParams> t{
      number("model_frequency_hz", &McsParams::model_frequency_hz, "Hz", Range::above(0.0),
             "natural frequency of the reference model the table is made to follow"),
      number("model_damping_ratio", &McsParams::model_damping_ratio, "1", Range::above(0.0),
             "damping ratio of the reference model"),
      number("error_weight_per_s", &McsParams::error_weight_per_s, "1/s", Range::at_least(0.0),
             "w_e in the error output y_e = w_e e_d + e_v"),
      number("alpha", &McsParams::alpha, "1/(m^2 s)", Range::at_least(0.0), "integral adaptive gain (0: no adaptation)"),
      number("beta_ratio", &McsParams::beta_ratio, "s", Range::at_least(0.0), "proportional adaptive gain over alpha"),
  };
  return t;
}

void McsParams::validate(double fs) const {
  check_params(table(), *this, "compensator");
  check::below_nyquist("compensator", "model_frequency_hz", model_frequency_hz, fs);
}

MinimalControlSynthesis::MinimalControlSynthesis(int N, const McsParams& p, double fs)
    : p_(p), N_(N), T_(1.0 / fs), beta_(p.beta_ratio * p.alpha), t_(static_cast<std::size_t>(N)) {
  p_.validate(fs);
  const double w = 2.0 * std::numbers::pi * p_.model_frequency_hz, z = p_.model_damping_ratio;
  StateSpace m;
  m.A.resize(2, 2);
  m.A << 0.0, 1.0, -w * w, -2.0 * z * w;
  m.B.resize(2, 1);
  m.B << 0.0, w * w;
  m.C = Eigen::MatrixXd::Identity(2, 2);
  m.D = Eigen::MatrixXd::Zero(2, 1);
  m.states = {{"d", "m"}, {"v", "m/s"}};
  m.inputs = {{"d_r", "m"}};
  m.outputs = {{"d", "m"}, {"v", "m/s"}};
  const DiscreteSystem d = discretize_zoh(m, T_);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) phi_[i][j] = d.Phi(i, j);
    gamma_[i] = d.Gamma(i, 0);
  }
}

void MinimalControlSynthesis::reset() noexcept {
  for (Table& t : t_) t = Table{};
}

void MinimalControlSynthesis::step(const LoopSignals& in, std::span<double> drive) noexcept {
  for (int i = 0; i < N_; ++i) {
    Table& t = t_[static_cast<std::size_t>(i)];
    const double r = in.get(i, LoopSignal::kReferenceDisplacement);
    const double xp[2] = {in.get(i, LoopSignal::kMeasuredDisplacement), in.get(i, LoopSignal::kMeasuredVelocity)};
    const double ye = p_.error_weight_per_s * (t.xm[0] - xp[0]) + (t.xm[1] - xp[1]);
    // The gains: their integral parts advance, the proportional parts are this tick's.
    const double in_vec[3] = {xp[0], xp[1], r};
    double u = 0.0;
    for (int k = 0; k < 3; ++k) {
      t.ki[k] += p_.alpha * ye * in_vec[k] * T_;
      u += (t.ki[k] + beta_ * ye * in_vec[k]) * in_vec[k];
    }
    drive[static_cast<std::size_t>(i)] = std::isfinite(u) ? u : 0.0;
    // The reference model to the next tick.
    const double m0 = phi_[0][0] * t.xm[0] + phi_[0][1] * t.xm[1] + gamma_[0] * r;
    const double m1 = phi_[1][0] * t.xm[0] + phi_[1][1] * t.xm[1] + gamma_[1] * r;
    t.xm[0] = m0;
    t.xm[1] = m1;
  }
}

void register_mcs(CompensatorRegistry& r) {
  r.add(compensator_entry<McsParams>(
      "mcs",
      "minimal control synthesis (Stoten and Gomez 2001): each table made to follow a reference model by gains "
      "adapted online from the model's error, on the drive",
      McsParams::table(), [](const McsParams& p, const CompensatorContext& ctx) {
        return std::make_unique<MinimalControlSynthesis>(ctx.model->n_tables(), p, ctx.sample_rate_hz);
      }));
}

}  // namespace shakearray
