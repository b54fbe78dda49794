#include "shakearray/compensators/rfc_adaptive.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace shakearray {

namespace {
constexpr std::size_t kWidth = 2;        // per sample: S, A
constexpr std::size_t kEstimate = 14;    // k, c, Ad (4), Bd (4), Cd (2), Dd (2)

// The model specimen for k and c, Tustin at T, into e[0..13]: states [q, q'], inputs
// [sum x_b, sum v_b], output k q + c q' (each attachment's force is that less k x_b + c v_b).
void specimen_model(double k, double c, double M, int n, double T, std::span<double> e) {
  Eigen::Matrix2d A, I = Eigen::Matrix2d::Identity();
  A << 0.0, 1.0, -n * k / M, -n * c / M;
  Eigen::Matrix2d B;
  B << 0.0, 0.0, k / M, c / M;
  const Eigen::RowVector2d C(k, c);
  const Eigen::Matrix2d inv = (I - 0.5 * T * A).inverse();
  const Eigen::Matrix2d Ad = inv * (I + 0.5 * T * A), Bd = inv * B * T;
  const Eigen::RowVector2d Cd = C * inv, Dd = Cd * B * (0.5 * T);
  e[0] = k;
  e[1] = c;
  for (int i = 0; i < 4; ++i) {
    e[2 + static_cast<std::size_t>(i)] = Ad(i / 2, i % 2);
    e[6 + static_cast<std::size_t>(i)] = Bd(i / 2, i % 2);
  }
  e[10] = Cd(0);
  e[11] = Cd(1);
  e[12] = Dd(0);
  e[13] = Dd(1);
}
}  // namespace

const ParamTable<AdaptiveRfcParams>& AdaptiveRfcParams::table() {
  static const ParamTable<AdaptiveRfcParams> t = [] {
    ParamTable<AdaptiveRfcParams> own = inherited<AdaptiveRfcParams>(RfcParams::table());
    for (auto& f : inherited<AdaptiveRfcParams>(OnlineParams::table())) own.push_back(std::move(f));
    return own;
  }();
  return t;
}

void AdaptiveRfcParams::validate(double fs) const {
  RfcParams::validate(fs);
  OnlineParams::validate(fs);
}

AdaptiveReactionForce::AdaptiveReactionForce(const ModelParams& model, const AdaptiveRfcParams& p, double fs,
                                             int delay_samples)
    : p_(p), fs_(fs), n_tables_(model.n_tables()) {
  p_.validate(fs);
  const Specimen& sp = model.specimen;
  attached_ = sp.boundary_dofs();
  if (sp.interior_dofs() != 1 || attached_ == 0)
    throw std::invalid_argument(
        "compensator 'rfc_adaptive' needs one specimen mass on springs to its tables (specimen.model = \"lumped\")");
  mass_ = (1.0 + p_.mass_error) * sp.mass_kg(0, 0);
  k0_ = -(1.0 + p_.stiffness_error) * sp.stiffness_n_per_m(0, 1);
  c0_ = -sp.damping_n_s_per_m(0, 1);
  for (int b = 0; b < attached_; ++b)
    if (std::abs(sp.stiffness_n_per_m(0, 1 + b) - sp.stiffness_n_per_m(0, 1)) > 1e-9 * k0_ ||
        std::abs(sp.damping_n_s_per_m(0, 1 + b) - sp.damping_n_s_per_m(0, 1)) > 1e-9 * std::abs(c0_) + 1e-300)
      throw std::invalid_argument("compensator 'rfc_adaptive' needs equal springs and dampers to every attached table");
  tables_ = sp.attachment_tables;
  for (int b = 0; b < attached_; ++b) {
    const int t = tables_[static_cast<std::size_t>(b)];
    x_.push_back(loop_signal_index(t, LoopSignal::kMeasuredDisplacement));
    v_.push_back(loop_signal_index(t, LoopSignal::kMeasuredVelocity));
  }
  std::vector<StateSpace> chains;
  const InverseRealization how = inverse_realization(p_, delay_samples, fs);
  for (int i = 0; i < n_tables_; ++i) {
    const TableParams& t = model.tables[static_cast<std::size_t>(i)];
    table_mass_.push_back(t.mass_kg);
    area_.push_back(t.piston_area_m2);
    a_.push_back(loop_signal_index(i, LoopSignal::kMeasuredAcceleration));
    p_idx_.push_back(loop_signal_index(i, LoopSignal::kMeasuredDeltaP));
    chains.push_back(inverse_chain(t, how));
  }
  chains_ = TustinFilter(append(chains), fs);
  force_.setZero(n_tables_);
  const double wf = 2.0 * std::numbers::pi * p_.filter_hz;
  sf_ = TustinFilter(state_variable_filter(wf, 3), fs);
  af_ = TustinFilter(state_variable_filter(wf, 2), fs);
  rls_ = EquationErrorRls(Eigen::Vector2d(c0_, k0_), p_.forgetting(fs));
  std::vector<double> initial(kEstimate);
  specimen_model(k0_, c0_, mass_, attached_, 1.0 / fs, initial);
  adopt(initial);
  z_.setZero();
  worker_ = std::make_unique<BlockWorker>(
      static_cast<std::size_t>(p_.block_samples), kWidth, fs, initial,
      [this](std::span<const double> block, std::span<double> estimate, double t, EstimateHistory& h) {
        process(block, estimate, t, h);
      },
      [this] { reset_worker(); }, p_.wait_for_estimate);
  worker_->history().add_track("specimen.stiffness_n_per_m", "N/m");
  worker_->history().add_track("specimen.damping_n_s_per_m", "N s/m");
  worker_->history().add_track("specimen.natural_frequency_hz", "Hz");
}

AdaptiveReactionForce::~AdaptiveReactionForce() { worker_.reset(); }

void AdaptiveReactionForce::adopt(std::span<const double> e) noexcept {
  k_ = e[0];
  c_ = e[1];
  Ad_ << e[2], e[3], e[4], e[5];
  Bd_ << e[6], e[7], e[8], e[9];
  Cd_ << e[10], e[11];
  Dd_ << e[12], e[13];
}

void AdaptiveReactionForce::reset() noexcept {
  worker_->reset();
  adopt(worker_->estimate());
  z_.setZero();
  chains_.reset();
}

void AdaptiveReactionForce::step(const LoopSignals& in, std::span<double> out) noexcept {
  // The model specimen on the measured motion of its attachments.
  xv_.setZero();
  for (std::size_t b = 0; b < x_.size(); ++b) {
    xv_(0) += in.values[x_[b]];
    xv_(1) += in.values[v_[b]];
  }
  const double g = Cd_.dot(z_) + Dd_.dot(xv_);
  zn_.noalias() = Ad_ * z_;
  zn_.noalias() += Bd_ * xv_;
  z_ = zn_;
  force_.setZero();
  for (std::size_t b = 0; b < x_.size(); ++b)
    force_(tables_[b]) += g - k_ * in.values[x_[b]] - c_ * in.values[v_[b]];
  const Eigen::VectorXd& y = chains_.step(force_);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = i < static_cast<std::size_t>(n_tables_) ? y(static_cast<Eigen::Index>(i)) : 0.0;
  // The estimator's sample: the specimen's force on its tables, and their acceleration.
  double S = 0.0, A = 0.0;
  for (std::size_t b = 0; b < tables_.size(); ++b) {
    const auto t = static_cast<std::size_t>(tables_[b]);
    S += table_mass_[t] * in.values[a_[t]] - area_[t] * in.values[p_idx_[t]];
    A += in.values[a_[t]];
  }
  const std::span<double> row = worker_->sample();
  row[0] = S;
  row[1] = A;
  if (worker_->commit()) adopt(worker_->estimate());
}

void AdaptiveReactionForce::process(std::span<const double> block, std::span<double> estimate, double t_use,
                                    EstimateHistory& history) {
  const double n = attached_, M = mass_;
  for (std::size_t s = 0; s + kWidth <= block.size(); s += kWidth) {
    in_(0) = block[s];
    const Eigen::VectorXd& fs = sf_.step(in_);  // F S, sF S, s^2 F S
    in_(0) = block[s + 1];
    const Eigen::VectorXd& fa = af_.step(in_);  // F A, sF A
    phi_ << -(n * fs(1) + M * fa(1)), -(n * fs(0) + M * fa(0));
    rls_.update(phi_, M * fs(2));
  }
  const double k = std::min(std::max(rls_.theta(1), 0.1 * k0_), 10.0 * k0_), c = std::max(rls_.theta(0), 0.0);
  specimen_model(k, c, M, attached_, 1.0 / fs_, estimate);
  const double values[3] = {k, c, std::sqrt(n * k / M) / (2.0 * std::numbers::pi)};
  history.append(t_use, values);
}

void AdaptiveReactionForce::reset_worker() {
  sf_.reset();
  af_.reset();
  rls_.reset();
}

std::vector<std::string> AdaptiveReactionForce::required_signals() const {
  return {"measured_displacement", "measured_velocity", "measured_acceleration", "measured_delta_p"};
}

std::vector<EstimateTrack> AdaptiveReactionForce::estimates() const {
  return worker_->estimates();
}

void register_adaptive_rfc(CompensatorRegistry& r) {
  r.add(needs_hydraulic_model(
      "it estimates the table's hydraulic parameters online",
      compensator_entry<AdaptiveRfcParams>(
      "rfc_adaptive",
      "RFC whose specimen model is kept current online: recursive least squares on the specimen's equation from the "
      "measured interaction force, on a worker thread, the model swapped in between ticks",
      AdaptiveRfcParams::table(), [](const AdaptiveRfcParams& p, const CompensatorContext& ctx) {
        return std::make_unique<AdaptiveReactionForce>(*ctx.model, p, ctx.sample_rate_hz, ctx.delay_samples);
      })));
}

}  // namespace shakearray
