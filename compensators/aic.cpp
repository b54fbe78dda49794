#include "shakearray/compensators/aic.hpp"

#include <cmath>
#include <complex>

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
  set_up_modal(S);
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
  acc_.assign(static_cast<std::size_t>(N_ * N_ * N_), 0.0);
  for (std::size_t i = 0; i < static_cast<std::size_t>(N_); ++i)
    for (std::size_t j = 0; j < static_cast<std::size_t>(N_); ++j)
      if (p_.cross || i == j) pairs_.push_back({i * static_cast<std::size_t>(N_) + j, i, j});
  // A black-box table's measured motion is its model's own (lti_table.hpp): no sensor.
  for (int i = 0; i < N_; ++i)
    sensor_.emplace_back(model.lti ? gain(1.0) : second_order(model.tables[static_cast<std::size_t>(i)].sensor), fs);
  one_ = Eigen::VectorXd::Zero(1);
  e_.assign(static_cast<std::size_t>(N_), 0.0);
  eps_ = static_cast<double>(L_) * static_cast<double>(N_ * N_) * 1e-6;
}

void AdaptiveInverseControl::set_up_modal(const StateSpace& S) {
  // The modal factors of the balanced A (ModalEvaluator: S.A = V diag(lambda) V^-1, left =
  // C V, right = V^-1 B, with the balancing folded in). Used only where they lose no more than
  // rounding: the path's impulse response C A^(n-1) B over its first kModalCheckTicks
  // ticks, from both forms, agrees to kModalTolerance of its largest entry (near-defective
  // modes, such as a delay chain's Jordan block, fail this: the dense form then).
  constexpr std::size_t kModalCheckTicks = 4096;
  constexpr double kModalTolerance = 1e-10;
  const Eigen::Index nz = S.A.rows(), N = S.B.cols();
  if (nz == 0) return;
  ModalEvaluator me;
  try {
    me = ModalEvaluator(S);
  } catch (const std::exception&) {
    return;
  }
  const Eigen::VectorXcd& lam = me.poles();
  if (!lam.allFinite() || !me.left().allFinite() || !me.right().allFinite()) return;
  // EigenSolver gives a complex pair as two conjugate modes and a real mode with an
  // imaginary part of exactly zero: keep each real mode and the upper mode of each pair,
  // the pair's sum being twice the real part of that one's.
  std::vector<Eigen::Index> keep;
  for (Eigen::Index m = 0; m < nz; ++m)
    if (lam(m).imag() >= 0.0) keep.push_back(m);
  const std::size_t M = keep.size();
  const auto n = static_cast<std::size_t>(N);
  std::vector<double> lr(M), li(M), gr(n * n * M), gi(n * n * M);
  for (std::size_t q = 0; q < M; ++q) {
    const Eigen::Index m = keep[q];
    lr[q] = lam(m).real();
    li[q] = lam(m).imag();
    const double twice = lam(m).imag() > 0.0 ? 2.0 : 1.0;
    for (Eigen::Index k = 0; k < N; ++k)
      for (Eigen::Index i = 0; i < N; ++i) {
        const std::complex<double> g = twice * me.left()(k, m) * me.right()(m, i);
        const auto row = static_cast<std::size_t>(k * N + i);
        gr[row * M + q] = g.real();
        gi[row * M + q] = g.imag();
      }
  }
  // The check: h[n] = C A^(n-1) B against Re sum_m G(., m) lambda_m^(n-1).
  Eigen::MatrixXd X = S.B;
  std::vector<double> pr(M, 1.0), pi(M, 0.0);
  double largest = 0.0, worst = 0.0;
  for (std::size_t t = 0; t < kModalCheckTicks; ++t) {
    const Eigen::MatrixXd h = S.C * X;
    for (std::size_t row = 0; row < n * n; ++row) {
      double v = 0.0;
      for (std::size_t q = 0; q < M; ++q) v += gr[row * M + q] * pr[q] - gi[row * M + q] * pi[q];
      const double d = h(static_cast<Eigen::Index>(row / n), static_cast<Eigen::Index>(row % n));
      largest = std::max(largest, std::abs(d));
      worst = std::max(worst, std::abs(v - d));
    }
    X = S.A * X;
    for (std::size_t q = 0; q < M; ++q) {
      const double a = pr[q], b = pi[q];
      pr[q] = lr[q] * a - li[q] * b;
      pi[q] = lr[q] * b + li[q] * a;
    }
  }
  if (!(worst <= kModalTolerance * largest)) return;
  M_ = M;
  lr_ = std::move(lr);
  li_ = std::move(li);
  gr_ = std::move(gr);
  gi_ = std::move(gi);
  rr_.assign(n * M_, 0.0);
  ri_.assign(n * M_, 0.0);
  modal_ = true;
}

// The taps: the error the weights now would add (into e_), the normalized LMS update of the
// weights, and the corrections with the new weights (into acc_[0 .. N)). kN is the table
// count where the compiler knows it (2 or 3, every pair's filter: the sums then stay in
// registers), else 0: N_ tables, the pairs of pairs_. A tap's filtered regressors of every
// pair and table fill one slot of x_ (N^3 values: a cache line at two tables) and its
// weights one row of w_ (tap-major).
template <std::size_t kN>
void AdaptiveInverseControl::taps(double mu) noexcept {
  const std::size_t N = kN > 0 ? kN : static_cast<std::size_t>(N_), NN = N * N, X = N * NN;
  const auto for_pairs = [&](auto&& f) {
    if constexpr (kN > 0) {
      for (std::size_t c = 0; c < kN * kN; ++c) f(c, c / kN, c % kN);
    } else {
      for (const Pair& q : pairs_) f(q.c, q.i, q.j);
    }
  };
  double fixed[kN > 0 ? kN * kN * kN : 1] = {};
  double* const acc = kN > 0 ? fixed : acc_.data();
  if constexpr (kN == 0) std::fill(acc_.begin(), acc_.end(), 0.0);
  for (std::size_t l = 0; l < L_; ++l) {
    const double* xs = &x_[slot_[l] * X];
    const double* w = &w_[l * NN];
    for_pairs([&](std::size_t c, std::size_t, std::size_t) {
      for (std::size_t k = 0; k < N; ++k) acc[c * N + k] += w[c] * xs[c * N + k];
    });
  }
  for_pairs([&](std::size_t c, std::size_t, std::size_t) {
    for (std::size_t k = 0; k < N; ++k) e_[k] -= acc[c * N + k];
  });
  for (std::size_t l = 0; l < L_; ++l) {
    const double* xs = &x_[slot_[l] * X];
    double* w = &w_[l * NN];
    for_pairs([&](std::size_t c, std::size_t, std::size_t) {
      double g = 0.0;
      for (std::size_t k = 0; k < N; ++k) g += e_[k] * xs[c * N + k];
      w[c] += mu * g;
    });
  }
  std::fill(acc, acc + N, 0.0);
  for (std::size_t l = 0; l < L_; ++l) {
    const double* ps = &phi_[slot_[l] * N];
    const double* w = &w_[l * NN];
    for_pairs([&](std::size_t c, std::size_t i, std::size_t j) { acc[i] += w[c] * ps[j]; });
  }
  if constexpr (kN > 0) std::copy(acc, acc + N, acc_.begin());
}

std::vector<double> AdaptiveInverseControl::weights() const {
  const std::size_t NN = static_cast<std::size_t>(N_ * N_);
  std::vector<double> w(w_.size());
  for (std::size_t c = 0; c < NN; ++c)
    for (std::size_t l = 0; l < L_; ++l) w[c * L_ + l] = w_[l * NN + c];
  return w;
}

void AdaptiveInverseControl::set_initial_weights(std::vector<double> w) {
  if (w.size() != w_.size())
    throw std::invalid_argument("aic: " + std::to_string(w.size()) + " initial weights for " +
                                std::to_string(w_.size()));
  // from (i N + j) taps + l to the tap-major l N^2 + (i N + j)
  const std::size_t NN = static_cast<std::size_t>(N_ * N_);
  w0_.assign(w.size(), 0.0);
  for (std::size_t c = 0; c < NN; ++c)
    for (std::size_t l = 0; l < L_; ++l) w0_[l * NN + c] = w[c * L_ + l];
  w_ = w0_;
}

void AdaptiveInverseControl::reset() noexcept {
  Z_.setZero();
  std::fill(rr_.begin(), rr_.end(), 0.0);
  std::fill(ri_.begin(), ri_.end(), 0.0);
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
  if (modal_) {
    // x_kij = Re sum_m G(k N + i, m) r_jm
    for (std::size_t j = 0; j < N; ++j) {
      const double* rr = &rr_[j * M_];
      const double* ri = &ri_[j * M_];
      for (std::size_t k = 0; k < N; ++k)
        for (std::size_t i = 0; i < N; ++i) {
          const double* gr = &gr_[(k * N + i) * M_];
          const double* gi = &gi_[(k * N + i) * M_];
          double s0 = 0.0, s1 = 0.0;
          for (std::size_t m = 0; m < M_; ++m) {
            s0 += gr[m] * rr[m];
            s1 += gi[m] * ri[m];
          }
          F_(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i * N + j)) = s0 - s1;
        }
    }
  } else {
    for (Eigen::Index c = 0; c < Z_.cols(); ++c) out_.apply(Z_.col(c).data(), nullptr, F_.col(c).data());
  }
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
  // The normalized LMS step, then the taps (taps_of below): the error the weights now
  // would add, their update, and the correction with the new weights.
  const double mu = p_.step_size / (eps_ + static_cast<double>(L_) * power_);
  if (p_.cross && N == 2)
    taps<2>(mu);
  else if (p_.cross && N == 3)
    taps<3>(mu);
  else
    taps<0>(mu);
  for (std::size_t i = 0; i < N; ++i) {
    drive[i] = acc_[i];
    cvec_(static_cast<Eigen::Index>(i)) = acc_[i];
  }
  // The model's share of the corrections to the next tick.
  step_.apply(zc_, cvec_, &zcn_);
  zc_.swap(zcn_);
  // The filtered-x state to the next tick: Z(:, i N + j) <- A Z(:, i N + j) + B(:, i) phi_j,
  // in the modal form r_j <- diag(lambda) r_j + phi_j.
  if (modal_) {
    for (std::size_t j = 0; j < N; ++j) {
      double* rr = &rr_[j * M_];
      double* ri = &ri_[j * M_];
      for (std::size_t m = 0; m < M_; ++m) {
        const double a = rr[m], b = ri[m];
        rr[m] = lr_[m] * a - li_[m] * b + phi[j];
        ri[m] = lr_[m] * b + li_[m] * a;
      }
    }
    head_ = (head_ + 1) % span_;
    return;
  }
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
