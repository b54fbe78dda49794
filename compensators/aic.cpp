#include "shakearray/compensators/aic.hpp"

#include <cmath>

#include "shakearray/core/simulator.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray {

const ParamTable<AicParams>& AicParams::table() {
  static const ParamTable<AicParams> t{
      number("taps", &AicParams::taps, "1", Range::closed(1.0, 512.0), "FIR taps per table pair"),
      number("tap_spacing_s", &AicParams::tap_spacing_s, "s", Range::above(0.0),
             "time between taps, rounded to whole controller ticks (the span is (taps - 1) times it)"),
      number("step_size", &AicParams::step_size, "1", Range::closed(0.0, 1.0),
             "mu of the normalized filtered-x LMS update (0 = no adaptation)"),
      flag("cross", &AicParams::cross, "filters between tables, which compensate the interaction"),
      flag("sensor_reference", &AicParams::sensor_reference,
           "compare the measured acceleration with the reference through the model's sensor, so the true motion "
           "follows"),
      text("model", &AicParams::model,
           "a model file (the fit.toml of shakearray identify) overlaid on the configuration for the loop model; "
           "\"\" = the configured model"),
  };
  return t;
}

void AicParams::validate(double fs) const {
  check_params(table(), *this, "compensator");
  if (taps != std::floor(taps))
    throw std::invalid_argument("compensator.taps = " + check::format_value(taps) + " must be a whole number");
  if (std::round(tap_spacing_s * fs) < 1.0)
    throw std::invalid_argument("compensator.tap_spacing_s = " + check::format_value(tap_spacing_s) +
                                " s is less than half a controller tick (1 / " + check::format_value(fs) + " Hz)");
}

AdaptiveInverseControl::AdaptiveInverseControl(const ModelParams& model, const AicParams& p, double fs,
                                               int delay_samples)
    : p_(p),
      N_(model.n_tables()),
      ka_ref_(model.control_gains().ka_ref_s2_per_m),
      kd_ref_(model.lti ? model.control_gains().kd_ref_per_m : 0.0) {
  p_.validate(fs);
  L_ = static_cast<std::size_t>(p_.taps);
  D_ = static_cast<std::size_t>(std::llround(p_.tap_spacing_s * fs));
  span_ = (L_ - 1) * D_ + 1;
  // The correction path: the digital loop under TVC alone, noise-free.
  SimulationOptions o;
  o.sample_rate_hz = fs;
  o.delay_samples = delay_samples;
  const StateSpace S = Simulator(model, o).digital_loop();
  step_ = DenseKernel(S.A, S.B);
  out_ = DenseKernel(S.C);
  bin_ = Eigen::VectorXd::Zero(S.B.cols());
  const auto N = static_cast<Eigen::Index>(N_);
  Z_ = Eigen::MatrixXd::Zero(S.A.rows(), N * N);
  zc_ = Eigen::VectorXd::Zero(S.A.rows());
  zcn_ = zc_;
  yc_ = Eigen::VectorXd::Zero(N);
  cvec_ = Eigen::VectorXd::Zero(N);
  Zn_ = Z_;
  F_ = Eigen::MatrixXd::Zero(N, N * N);
  phi_.assign(span_ * static_cast<std::size_t>(N_), 0.0);
  slot_.assign(L_, 0);
  x_.assign(span_ * static_cast<std::size_t>(N_ * N_ * N_), 0.0);
  w_.assign(static_cast<std::size_t>(N_ * N_) * L_, 0.0);
  // A black-box table's measured motion is its model's own (lti_table.hpp): no sensor.
  for (int i = 0; i < N_; ++i)
    sensor_.emplace_back(model.lti ? gain(1.0) : second_order(model.tables[static_cast<std::size_t>(i)].sensor), fs);
  one_ = Eigen::VectorXd::Zero(1);
  e_.assign(static_cast<std::size_t>(N_), 0.0);
  eps_ = static_cast<double>(L_) * static_cast<double>(N_ * N_) * 1e-6;
}

void AdaptiveInverseControl::set_initial_weights(std::vector<double> w) {
  if (w.size() != w_.size())
    throw std::invalid_argument("aic: " + std::to_string(w.size()) + " initial weights for " +
                                std::to_string(w_.size()));
  w0_ = std::move(w);
  w_ = w0_;
}

void AdaptiveInverseControl::reset() noexcept {
  Z_.setZero();
  F_.setZero();
  zc_.setZero();
  std::fill(phi_.begin(), phi_.end(), 0.0);
  std::fill(x_.begin(), x_.end(), 0.0);
  if (w0_.empty())
    std::fill(w_.begin(), w_.end(), 0.0);
  else
    w_ = w0_;  // same size: no allocation
  for (TustinFilter& f : sensor_) f.reset();
  head_ = 0;
  power_ = 0.0;
}

std::vector<std::string> AdaptiveInverseControl::required_signals() const {
  return {"reference_acceleration", "reference_displacement", "measured_acceleration"};
}

void AdaptiveInverseControl::step(const LoopSignals& in, std::span<double> drive) noexcept {
  const std::size_t N = static_cast<std::size_t>(N_), NN = N * N, X = N * NN;
  // This tick's ring slot of each tap, (head - l D) mod span (l D < span).
  for (std::size_t l = 0; l < L_; ++l) slot_[l] = head_ >= l * D_ ? head_ - l * D_ : head_ + span_ - l * D_;
  // This tick's regressors and the filtered ones (the path's output from the inputs so far).
  double* phi = &phi_[head_ * N];
  for (std::size_t j = 0; j < N; ++j) {
    phi[j] = ka_ref_ * in.get(static_cast<int>(j), LoopSignal::kReferenceAcceleration) +
             kd_ref_ * in.get(static_cast<int>(j), LoopSignal::kReferenceDisplacement);
  }
  for (Eigen::Index c = 0; c < Z_.cols(); ++c) out_.apply(Z_.col(c).data(), nullptr, F_.col(c).data());
  double* x = &x_[head_ * X];
  double p_now = 0.0;
  for (std::size_t c = 0; c < NN; ++c)
    for (std::size_t k = 0; k < N; ++k) {
      const double v = F_(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(c));
      x[c * N + k] = v;
      p_now += v * v;
    }
  power_ += (p_now - power_) / static_cast<double>(span_);
  // The error each table would have with the weights now (modified filtered-x): the
  // measured error with the model's share of the corrections so far taken out, less what
  // the weights now would add.
  out_.apply(zc_, &yc_);
  for (std::size_t k = 0; k < N; ++k) {
    const int t = static_cast<int>(k);
    double want = in.get(t, LoopSignal::kReferenceAcceleration);
    if (p_.sensor_reference) {
      one_(0) = want;
      want = sensor_[k].step(one_)(0);
    }
    e_[k] = want - in.get(t, LoopSignal::kMeasuredAcceleration) + yc_(static_cast<Eigen::Index>(k));
  }
  // Each sum over the taps in four chains, held in registers (a sum kept in e_ itself would
  // wait on its own store at every tap).
  const auto tap_sum = [&](const double* w, std::size_t stride, const double* base) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    std::size_t l = 0;
    for (; l + 4 <= L_; l += 4) {
      s0 += w[l] * base[slot_[l] * stride];
      s1 += w[l + 1] * base[slot_[l + 1] * stride];
      s2 += w[l + 2] * base[slot_[l + 2] * stride];
      s3 += w[l + 3] * base[slot_[l + 3] * stride];
    }
    for (; l < L_; ++l) s0 += w[l] * base[slot_[l] * stride];
    return (s0 + s1) + (s2 + s3);
  };
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = 0; j < N; ++j) {
      if (!p_.cross && i != j) continue;
      const std::size_t c = i * N + j;
      for (std::size_t k = 0; k < N; ++k) e_[k] -= tap_sum(&w_[c * L_], X, &x_[c * N + k]);
    }
  // The normalized LMS update, then the correction with the new weights.
  const double mu = p_.step_size / (eps_ + static_cast<double>(L_) * power_);
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = 0; j < N; ++j) {
      if (!p_.cross && i != j) continue;
      const std::size_t c = i * N + j;
      for (std::size_t l = 0; l < L_; ++l) {
        const double* xs = &x_[slot_[l] * X + c * N];
        double g = 0.0;
        for (std::size_t k = 0; k < N; ++k) g += e_[k] * xs[k];
        w_[c * L_ + l] += mu * g;
      }
    }
  for (std::size_t i = 0; i < N; ++i) {
    double c = 0.0;
    for (std::size_t j = 0; j < N; ++j) {
      if (!p_.cross && i != j) continue;
      c += tap_sum(&w_[(i * N + j) * L_], N, &phi_[j]);
    }
    drive[i] = c;
    cvec_(static_cast<Eigen::Index>(i)) = c;
  }
  // The model's share of the corrections to the next tick.
  step_.apply(zc_, cvec_, &zcn_);
  zc_.swap(zcn_);
  // The filtered-x state to the next tick: Z(:, i N + j) <- A Z(:, i N + j) + B(:, i) phi_j.
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = 0; j < N; ++j) {
      const auto c = static_cast<Eigen::Index>(i * N + j);
      bin_(static_cast<Eigen::Index>(i)) = phi[j];
      step_.apply(Z_.col(c).data(), bin_.data(), Zn_.col(c).data());
      bin_(static_cast<Eigen::Index>(i)) = 0.0;
    }
  Z_.swap(Zn_);
  head_ = (head_ + 1) % span_;
}

void register_aic(CompensatorRegistry& r) {
  r.add(compensator_entry<AicParams>(
      "aic",
      "online adaptive inverse control: a FIR filter per table pair on TVC's reference drive, adapted by filtered-x "
      "normalized LMS on the measured error (the loop model's path from the correction), the interaction included",
      AicParams::table(), [](const AicParams& p, const CompensatorContext& ctx) {
        return std::make_unique<AdaptiveInverseControl>(*ctx.model, p, ctx.sample_rate_hz, ctx.delay_samples);
      }));
}

}  // namespace shakearray
