#include "shakearray/compensators/ffc_adaptive.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "shakearray/core/validate.hpp"

namespace shakearray {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr std::size_t kWidth = 3;  // per table and sample: u, p_m, v_m

}  // namespace

const ParamTable<AdaptiveFfcParams>& AdaptiveFfcParams::table() {
  static const ParamTable<AdaptiveFfcParams> t = [] {
    ParamTable<AdaptiveFfcParams> own = inherited<AdaptiveFfcParams>(FfcParams::table());
    for (auto& f : inherited<AdaptiveFfcParams>(OnlineParams::table())) own.push_back(std::move(f));
    return own;
  }();
  return t;
}

void AdaptiveFfcParams::validate(double fs) const {
  FfcParams::validate(fs);
  OnlineParams::validate(fs);
  if (inverse != "given_motion")
    throw std::invalid_argument("compensator.inverse = \"" + inverse +
                                "\": ffc_adaptive adapts the given_motion inverse only");
}

struct AdaptiveForceFeedback::Estimator {
  Eigen::MatrixXd Phi, Gamma;  // zero-order hold of G_sen G_sv F, from the drive
  Eigen::RowVectorXd C;
  Eigen::VectorXd x, xn;
  TustinFilter pf, vf;  // [F, sF] of p_m and of v_m
  EquationErrorRls rls;  // theta = [a, b, c]
  std::vector<double> delay;  // the drive of the last delay_samples ticks
  std::size_t head = 0;
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(3), in = Eigen::VectorXd::Zero(1);
  void reset() {
    x.setZero();
    pf.reset();
    vf.reset();
    rls.reset();
    std::fill(delay.begin(), delay.end(), 0.0);
    head = 0;
  }
};

AdaptiveForceFeedback::AdaptiveForceFeedback(const ModelParams& model, const AdaptiveFfcParams& p, double fs,
                                             int delay_samples)
    : p_(p), n_(model.n_tables()) {
  p_.validate(fs);
  load_cell_ = p_.force_signal == "force";
  const InverseRealization how = inverse_realization(p_, delay_samples, fs);
  const double T = 1.0 / fs, wf = kTwoPi * p_.filter_hz;
  std::vector<StateSpace> per_table;
  for (int i = 0; i < n_; ++i) {
    const TableParams& t = model.tables[static_cast<std::size_t>(i)];
    a0_.push_back(inverse_a(t));
    b0_.push_back(inverse_b(t));
    c0_.push_back(t.piston_area_m2 / t.flow_gain_m3_per_s);
    volume_.push_back(t.oil_volume_m3);
    area_.push_back(t.piston_area_m2);
    StateSpace chain = series(force_estimate(t, i, p_), inverse_basis(t, how));
    const std::string tn = "table" + std::to_string(i + 1);
    for (auto& st : chain.states) st.name = tn + ".ffc_adaptive." + st.name;
    per_table.push_back(std::move(chain));
    acc_.push_back(loop_signal_index(i, LoopSignal::kMeasuredAcceleration));
    force_.push_back(loop_signal_index(i, load_cell_ ? LoopSignal::kMeasuredForce : LoopSignal::kMeasuredDeltaP));
    vel_.push_back(loop_signal_index(i, LoopSignal::kMeasuredVelocity));
    tvc_.push_back(loop_signal_index(i, LoopSignal::kTvcDrive));

    auto e = std::make_unique<Estimator>();
    const StateSpace drive =
        series(series(second_order(t.valve), second_order(t.sensor)),
               state_variable_filter(wf, 1));
    const DiscreteSystem d = discretize_zoh(drive, T);
    e->Phi = d.Phi;
    e->Gamma = d.Gamma;
    e->C = drive.C;
    e->x.setZero(drive.nx());
    e->xn.setZero(drive.nx());
    e->pf = TustinFilter(state_variable_filter(wf, 2), fs);
    e->vf = TustinFilter(state_variable_filter(wf, 2), fs);
    e->rls = EquationErrorRls(Eigen::Vector3d(a0_.back(), b0_.back(), c0_.back()), p_.forgetting(fs));
    e->delay.assign(static_cast<std::size_t>(delay_samples), 0.0);
    estimators_.push_back(std::move(e));
  }
  basis_ = TustinFilter(append(per_table), fs);
  u_.setZero(2 * n_);
  a_ = a0_;
  b_ = b0_;
  const std::pair<const char*, const char*> tracked[] = {
      {"bulk_modulus_pa", "Pa"}, {"flow_pressure_coefficient_m5_per_n_s", "m^5/(N s)"}, {"flow_gain_m3_per_s", "m^3/s"}};
  worker_ = std::make_unique<BlockWorker>(
      static_cast<std::size_t>(p_.block_samples), kWidth * static_cast<std::size_t>(n_), fs,
      std::vector<double>(3 * static_cast<std::size_t>(n_), 1.0),
      [this](std::span<const double> block, std::span<double> estimate, double t, EstimateHistory& h) {
        process(block, estimate, t, h);
      },
      [this] { reset_estimators(); }, p_.wait_for_estimate);
  for (int i = 0; i < n_; ++i)
    for (const auto& [q, unit] : tracked) worker_->history().add_track("table" + std::to_string(i + 1) + "." + q, unit);
}

AdaptiveForceFeedback::~AdaptiveForceFeedback() { worker_.reset(); }

void AdaptiveForceFeedback::reset() noexcept {
  worker_->reset();
  basis_.reset();
  a_ = a0_;
  b_ = b0_;
}

void AdaptiveForceFeedback::step(const LoopSignals& in, std::span<double> out) noexcept {
  for (int i = 0; i < n_; ++i) {
    u_(2 * i) = in.values[acc_[static_cast<std::size_t>(i)]];
    u_(2 * i + 1) = in.values[force_[static_cast<std::size_t>(i)]];
  }
  const Eigen::VectorXd& y = basis_.step(u_);
  const std::span<double> row = worker_->sample();
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double c = -(a_[k] * y(2 * i) + b_[k] * y(2 * i + 1));
    if (k < out.size()) out[k] = c;
    row[kWidth * k] = in.values[tvc_[k]] + c;
    row[kWidth * k + 1] = load_cell_ ? in.values[force_[k]] / area_[k] : in.values[force_[k]];
    row[kWidth * k + 2] = in.values[vel_[k]];
  }
  for (std::size_t k = static_cast<std::size_t>(n_); k < out.size(); ++k) out[k] = 0.0;
  if (worker_->commit()) {
    const std::span<const double> e = worker_->estimate();
    for (std::size_t k = 0; k < static_cast<std::size_t>(n_); ++k) {
      a_[k] = e[3 * k] * a0_[k];
      b_[k] = e[3 * k + 1] * b0_[k];
    }
  }
}

void AdaptiveForceFeedback::process(std::span<const double> block, std::span<double> estimate, double t_use,
                                    EstimateHistory& history) {
  const std::size_t B = block.size() / (kWidth * static_cast<std::size_t>(n_));
  for (std::size_t s = 0; s < B; ++s) {
    const double* row = block.data() + s * kWidth * static_cast<std::size_t>(n_);
    for (std::size_t k = 0; k < static_cast<std::size_t>(n_); ++k) {
      Estimator& e = *estimators_[k];
      double u = row[kWidth * k];
      if (!e.delay.empty()) {  // the drive reaches the valve delay_samples later
        std::swap(u, e.delay[e.head]);
        e.head = (e.head + 1) % e.delay.size();
      }
      const double yk = e.C.dot(e.x);  // G_sen G_sv F u at this sample (strictly proper)
      e.xn.noalias() = e.Phi * e.x;
      e.xn += e.Gamma.col(0) * u;
      e.x = e.xn;
      e.in(0) = row[kWidth * k + 1];
      const Eigen::VectorXd& fp = e.pf.step(e.in);
      e.in(0) = row[kWidth * k + 2];
      const Eigen::VectorXd& fv = e.vf.step(e.in);
      e.phi << fp(1), fp(0), fv(0);
      e.rls.update(e.phi, yk);
    }
  }
  std::vector<double> values;
  for (std::size_t k = 0; k < static_cast<std::size_t>(n_); ++k) {
    const EquationErrorRls& r = estimators_[k]->rls;
    const double a = r.theta(0), b = r.theta(1), c = r.theta(2);
    estimate[3 * k] = a / a0_[k];
    estimate[3 * k + 1] = b / b0_[k];
    estimate[3 * k + 2] = c / c0_[k];
    values.insert(values.end(), {volume_[k] * c / (4.0 * a * area_[k]), b * area_[k] / c, area_[k] / c});
  }
  history.append(t_use, values);
}

void AdaptiveForceFeedback::reset_estimators() {
  for (auto& e : estimators_) e->reset();
}

std::vector<std::string> AdaptiveForceFeedback::required_signals() const {
  return {"measured_acceleration", load_cell_ ? "measured_force" : "measured_delta_p", "measured_velocity",
          "tvc_drive"};
}

std::vector<EstimateTrack> AdaptiveForceFeedback::estimates() const {
  return worker_->estimates();
}

void register_adaptive_ffc(CompensatorRegistry& r) {
  r.add(needs_hydraulic_model(
      "it estimates the table's hydraulic parameters online",
      compensator_entry<AdaptiveFfcParams>(
      "ffc_adaptive",
      "FFC whose hydraulic inverse is kept current online: recursive least squares on the pressure equation, on a "
      "worker thread, the estimate swapped in between ticks",
      AdaptiveFfcParams::table(), [](const AdaptiveFfcParams& p, const CompensatorContext& ctx) {
        return std::make_unique<AdaptiveForceFeedback>(*ctx.model, p, ctx.sample_rate_hz, ctx.delay_samples);
      })));
}

}  // namespace shakearray
