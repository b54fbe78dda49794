#include "shakearray/compensators/ats.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "shakearray/core/validate.hpp"

namespace shakearray {

const ParamTable<AtsParams>& AtsParams::table() {
  static const ParamTable<AtsParams> t{
      number("delay_s", &AtsParams::delay_s, "s", Range::closed(0.0, 0.1),
             "the initial estimate of the table's delay: a0 = 1, a1 = delay_s, a2 = delay_s^2 / 2"),
      number("window_s", &AtsParams::window_s, "s", Range::closed(0.01, 100.0),
             "the least squares' forgetting time (the paper's moving window)"),
      number("max_delay_s", &AtsParams::max_delay_s, "s", Range::closed(0.001, 0.5),
             "the bound on a1, and sqrt of the bound on |a2|"),
      number("fit_band_hz", &AtsParams::fit_band_hz, "Hz", Range::closed(0.1, 1e4),
             "the corner of the second-order low-pass that the command and the response go through before the fit"),
      flag("fit_amplitude", &AtsParams::fit_amplitude,
           "fit a0 as well (the paper's three coefficients); false holds a0 = 1, the table's DC gain under TVC"),
      flag("adapt", &AtsParams::adapt, "adapt a0, a1, a2 by least squares (false: the fixed advance of delay_s)"),
      text("track", &AtsParams::track,
           "the pair fitted: \"displacement\" (the paper's: command against the measured displacement, velocity "
           "and acceleration) or \"acceleration\""),
  };
  return t;
}

void AtsParams::validate(double) const {
  check_params(table(), *this, "compensator");
  if (track != "acceleration" && track != "displacement")
    throw std::invalid_argument("compensator.track = \"" + track + "\" must be \"acceleration\" or \"displacement\"");
  if (delay_s > max_delay_s)
    throw std::invalid_argument("compensator.delay_s = " + std::to_string(delay_s) +
                                " s is beyond compensator.max_delay_s = " + std::to_string(max_delay_s) + " s");
}

AdaptiveTimeSeries::AdaptiveTimeSeries(int N, const AtsParams& p, double fs) : p_(p), N_(N), fs_(fs) {
  p_.validate(fs);
  forget_ = 1.0 - 1.0 / (p_.window_s * fs);
  smooth_ = 1.0 / (p_.window_s * fs);
  if (p_.fit_band_hz >= 0.45 * fs)
    throw std::invalid_argument("compensator.fit_band_hz = " + std::to_string(p_.fit_band_hz) +
                                " Hz must be below 0.45 of the sample rate " + std::to_string(fs) + " Hz");
  {
    const double k = std::tan(M_PI * p_.fit_band_hz / fs), q = std::sqrt(2.0);
    const double n = 1.0 / (1.0 + q * k + k * k);
    lp_ = {k * k * n, 2.0 * k * k * n, k * k * n, 2.0 * (k * k - 1.0) * n, (1.0 - q * k + k * k) * n};
  }
  a_init_ = {1.0, p_.delay_s, 0.5 * p_.delay_s * p_.delay_s};
  state_.resize(static_cast<std::size_t>(N));
  reset();
}

std::vector<std::string> AdaptiveTimeSeries::required_signals() const {
  std::vector<std::string> s{"reference_acceleration", "reference_velocity", "reference_displacement",
                             "measured_acceleration"};
  if (p_.adapt && p_.track == "displacement") {
    s.emplace_back("measured_displacement");
    s.emplace_back("measured_velocity");
  }
  return s;
}

void AdaptiveTimeSeries::reset() noexcept {
  for (Table& t : state_) {
    t = Table{};
    t.a = t.fit = a_init_;
  }
}

namespace {

/// S x = r, with S scaled by its diagonal first ((D S D) (D^-1 x) = D r); false while S is
/// singular or ill-conditioned (reciprocal condition below 1e-9), and x is then untouched.
template <int K>
bool scaled_solve(const Eigen::Matrix<double, K, K>& S, const Eigen::Matrix<double, K, 1>& r,
                  Eigen::Matrix<double, K, 1>& x) noexcept {
  const Eigen::Matrix<double, K, 1> diag = S.diagonal();
  if (!(diag.minCoeff() > 0.0) || !diag.allFinite()) return false;
  const Eigen::Matrix<double, K, 1> d = diag.cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, K, K> Ss = d.asDiagonal() * S * d.asDiagonal();
  const Eigen::LDLT<Eigen::Matrix<double, K, K>> ldlt(Ss);
  if (ldlt.info() != Eigen::Success) return false;
  // rcond() estimates 1 / (|S|_1 |S^-1|_1) with a lower bound of |S^-1|_1, so it is never
  // below the exact value: where the exact one, from the K x K inverse, is twice the
  // threshold, the estimate passes too, and its gradient iterations are not needed (a
  // tick's fit is mostly this check). The decision is the estimate's in every case.
  const double norm = Ss.cwiseAbs().colwise().sum().maxCoeff();
  const double inverse_norm = ldlt.solve(Eigen::Matrix<double, K, K>::Identity()).cwiseAbs().colwise().sum().maxCoeff();
  const bool clearly = norm > 0.0 && std::isfinite(inverse_norm) && 1.0 / (norm * inverse_norm) > 2e-9;
  if (!clearly && !(ldlt.rcond() > 1e-9)) return false;
  const Eigen::Matrix<double, K, 1> sol = d.asDiagonal() * ldlt.solve(d.asDiagonal() * r);
  if (!sol.allFinite()) return false;
  x = sol;
  return true;
}

}  // namespace

void AdaptiveTimeSeries::fit(Table& t) const noexcept {
  Eigen::Matrix3d S;
  S << t.normal[0], t.normal[1], t.normal[2], t.normal[1], t.normal[3], t.normal[4], t.normal[2], t.normal[4],
      t.normal[5];
  const Eigen::Vector3d r(t.rhs[0], t.rhs[1], t.rhs[2]);
  Eigen::Vector3d a;
  if (p_.fit_amplitude) {
    if (!scaled_solve<3>(S, r, a)) return;
  } else {  // a0 = 1: u - y fitted on y', y''
    Eigen::Vector2d x;
    if (!scaled_solve<2>(S.bottomRightCorner<2, 2>(), r.tail<2>() - S.block<2, 1>(1, 0), x)) return;
    a = {1.0, x[0], x[1]};
  }
  const double m = p_.max_delay_s;
  t.fit = {std::clamp(a[0], 0.5, 2.0), std::clamp(a[1], 0.0, m), std::clamp(a[2], -m * m, m * m)};
}

void AdaptiveTimeSeries::step_with_command(const LoopSignals& in, std::span<double> command,
                                           std::span<double> drive) noexcept {
  for (double& x : drive) x = 0.0;
  const bool by_acc = p_.track == "acceleration";
  for (int i = 0; i < N_; ++i) {
    Table& t = state_[static_cast<std::size_t>(i)];
    const double acc = in.get(i, LoopSignal::kReferenceAcceleration);
    const double vel = in.get(i, LoopSignal::kReferenceVelocity);
    const double dis = in.get(i, LoopSignal::kReferenceDisplacement);
    // Backward differences of the reference acceleration (at rest before the run).
    const double jerk = (acc - t.ref_acc[0]) * fs_;
    const double snap = (acc - 2.0 * t.ref_acc[0] + t.ref_acc[1]) * fs_ * fs_;
    t.ref_acc[1] = t.ref_acc[0];
    t.ref_acc[0] = acc;
    const auto [a0, a1, a2] = t.a;
    const auto at = static_cast<std::size_t>(i) * kCommandPerTable;
    command[at + 0] = (a0 - 1.0) * acc + a1 * jerk + a2 * snap;
    command[at + 1] = (a0 - 1.0) * vel + a1 * acc + a2 * jerk;
    command[at + 2] = (a0 - 1.0) * dis + a1 * vel + a2 * acc;
    if (!p_.adapt) continue;
    // The pair of this tick: the command sent now against the response measured now, both
    // through the same low-pass (which leaves the relation between them as it is).
    const double ma = t.lp[0].step(in.get(i, LoopSignal::kMeasuredAcceleration), lp_);
    double phi[3], u = 0.0;
    if (by_acc) {
      phi[0] = ma;
      phi[1] = (ma - t.meas_acc[0]) * fs_;
      phi[2] = (ma - 2.0 * t.meas_acc[0] + t.meas_acc[1]) * fs_ * fs_;
      u = t.lp[1].step(acc + command[at + 0], lp_);
    } else {
      phi[0] = t.lp[2].step(in.get(i, LoopSignal::kMeasuredDisplacement), lp_);
      phi[1] = t.lp[3].step(in.get(i, LoopSignal::kMeasuredVelocity), lp_);
      phi[2] = ma;
      u = t.lp[1].step(dis + command[at + 2], lp_);
    }
    t.meas_acc[1] = t.meas_acc[0];
    t.meas_acc[0] = ma;
    if (!(std::isfinite(phi[0]) && std::isfinite(phi[1]) && std::isfinite(phi[2]) && std::isfinite(u))) continue;
    if (++t.ticks < 3) continue;  // the differences need two ticks behind them
    int k = 0;
    for (int r = 0; r < 3; ++r) {
      for (int c = r; c < 3; ++c, ++k) t.normal[k] = forget_ * t.normal[k] + phi[r] * phi[c];
      t.rhs[r] = forget_ * t.rhs[r] + phi[r] * u;
    }
    if (t.ticks > static_cast<int>(p_.window_s * fs_)) fit(t);
    for (int j = 0; j < 3; ++j) t.a[j] += smooth_ * (t.fit[j] - t.a[j]);
  }
}

void register_ats(CompensatorRegistry& r) {
  r.add(compensator_entry<AtsParams>(
      "ats",
      "the adaptive time series compensator (Chae, Kazemibidokhti and Ricles 2013): the command through "
      "a0 + a1 s + a2 s^2, its coefficients fitted online by least squares to the table's response, on the "
      "command port",
      AtsParams::table(), [](const AtsParams& p, const CompensatorContext& ctx) {
        return std::make_unique<AdaptiveTimeSeries>(ctx.model->n_tables(), p, ctx.sample_rate_hz);
      }));
}

}  // namespace shakearray
