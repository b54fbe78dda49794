#include "shakearray/compensators/framework/online_estimator.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "shakearray/core/validate.hpp"

namespace shakearray {

Rls::Rls(Eigen::VectorXd theta0, double p0, double lambda, double trace_limit)
    : theta0_(std::move(theta0)), p0_(p0), lambda_(lambda), trace_limit_(trace_limit) {
  const Eigen::Index n = theta0_.size();
  g_.setZero(n);
  Pphi_.setZero(n);
  P_.setZero(n, n);
  reset();
}

void Rls::reset() noexcept {
  theta_ = theta0_;
  P_.setIdentity();
  P_ *= p0_;
}

void Rls::update(const Eigen::VectorXd& phi, double y) noexcept {
  Pphi_.noalias() = P_ * phi;
  const double denom = lambda_ + phi.dot(Pphi_);
  if (!(denom > 0.0) || !std::isfinite(denom) || !std::isfinite(y)) return;
  g_ = Pphi_ / denom;
  theta_ += g_ * (y - phi.dot(theta_));
  P_.noalias() -= g_ * Pphi_.transpose();
  for (Eigen::Index i = 0; i < P_.rows(); ++i)  // kept symmetric against round-off, in place
    for (Eigen::Index j = i + 1; j < P_.cols(); ++j) P_(i, j) = P_(j, i) = 0.5 * (P_(i, j) + P_(j, i));
  if (P_.trace() < trace_limit_) P_ /= lambda_;
}

namespace {
constexpr double kPrior = 1e-2;      // on theta / theta0
constexpr double kTraceLimit = 1.0;  // forgetting suspended above this trace of P
constexpr double kQuiet = 1e-8;      // no update below this share of the largest mean square
}  // namespace

const ParamTable<OnlineParams>& OnlineParams::table() {
  static const ParamTable<OnlineParams> t{
      number("memory_s", &OnlineParams::memory_s, "s", Range::above(0.0),
             "memory of the recursive least squares (its forgetting)"),
      number("block_samples", &OnlineParams::block_samples, "1", Range::closed(16.0, 65536.0),
             "samples per hand-over to the estimator thread (a whole number)"),
      number("filter_hz", &OnlineParams::filter_hz, "Hz", Range::above(0.0),
             "corner of the state-variable filter of the equation error"),
      flag("wait_for_estimate", &OnlineParams::wait_for_estimate,
           "true: the tick waits for a late estimate (deterministic runs); false: it keeps the old one"),
  };
  return t;
}

void OnlineParams::validate(double fs) const {
  check_params(table(), *this, "compensator");
  if (block_samples != std::floor(block_samples))
    throw std::invalid_argument("compensator.block_samples = " + check::format_value(block_samples) +
                                " must be a whole number");
  if (filter_hz >= 0.25 * fs)
    throw std::invalid_argument("compensator.filter_hz = " + check::format_value(filter_hz) +
                                " must be below a quarter of the sample rate (" + check::format_value(0.25 * fs) + " Hz)");
}

EquationErrorRls::EquationErrorRls(const Eigen::VectorXd& theta0, double lambda)
    : rls_(Eigen::VectorXd::Ones(theta0.size()), kPrior, lambda, kTraceLimit),
      theta0_(theta0),
      row_(Eigen::VectorXd::Zero(theta0.size())),
      lambda_(lambda) {}

void EquationErrorRls::reset() noexcept {
  rls_.reset();
  ms_ = ms_max_ = weight_ = 0.0;
}

void EquationErrorRls::update(const Eigen::VectorXd& phi, double y) noexcept {
  weight_ = lambda_ * weight_ + 1.0;
  ms_ += (y * y - ms_) / weight_;
  ms_max_ = std::max(ms_max_, ms_);
  if (!(ms_ > kQuiet * ms_max_) || !(ms_ > 0.0)) return;
  const double scale = 1.0 / std::sqrt(ms_);
  row_ = phi.cwiseProduct(theta0_) * scale;
  rls_.update(row_, y * scale);
}

StateSpace state_variable_filter(double w, int outputs) {
  constexpr double z = 0.7;
  // x'' = w^2 (u - x) - 2 z w x': x = F u, x' = s F u, x'' = s^2 F u.
  StateSpace f = second_order(0.0, 0.0, w * w, 2.0 * z * w, w * w);
  f.B << 0.0, w * w;
  Eigen::MatrixXd C(3, 2), D = Eigen::MatrixXd::Zero(3, 1);
  C << 1.0, 0.0, 0.0, 1.0, -w * w, -2.0 * z * w;
  D(2, 0) = w * w;
  f.C = C.topRows(outputs);
  f.D = D.topRows(outputs);
  const char* names[] = {"F", "sF", "s2F"};
  f.outputs.clear();
  for (int i = 0; i < outputs; ++i) f.outputs.push_back({names[i], ""});
  return f;
}

void EstimateHistory::add_track(std::string name, std::string unit) {
  const std::lock_guard<std::mutex> lock(mutex_);
  tracks_.push_back({std::move(name), std::move(unit), {}, {}});
}

void EstimateHistory::append(double t, std::span<const double> values) {
  const std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < tracks_.size() && i < values.size(); ++i) {
    tracks_[i].t_s.push_back(t);
    tracks_[i].value.push_back(values[i]);
  }
}

void EstimateHistory::clear() {
  const std::lock_guard<std::mutex> lock(mutex_);
  for (EstimateTrack& t : tracks_) {
    t.t_s.clear();
    t.value.clear();
  }
}

std::vector<EstimateTrack> EstimateHistory::snapshot() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return tracks_;
}

namespace {
thread_local bool estimators_inline = false;
}  // namespace

bool run_estimators_inline(bool on) noexcept {
  const bool was = estimators_inline;
  estimators_inline = on;
  return was;
}

BlockWorker::BlockWorker(std::size_t block_samples, std::size_t sample_width, double sample_rate_hz,
                         std::vector<double> initial, Process process, std::function<void()> reset_worker_state,
                         bool wait)
    : block_(block_samples),
      width_(sample_width),
      fs_(sample_rate_hz),
      process_(std::move(process)),
      reset_state_(std::move(reset_worker_state)),
      wait_(wait),
      initial_(std::move(initial)) {
  for (auto& b : buffers_) b.assign(block_ * width_, 0.0);
  for (auto& e : estimates_) e = initial_;
  adopted_ = initial_;
  inline_ = wait_ && estimators_inline;
  if (!inline_) thread_ = std::thread([this] { run(); });
}

BlockWorker::~BlockWorker() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

bool BlockWorker::commit() noexcept {
  if (++filled_ < block_) return false;
  filled_ = 0;
  bool adopted = false;
  if (block_index_ >= 1) {
    const std::int64_t previous = block_index_ - 1;
    if (done_.load(std::memory_order_acquire) < previous) {
      if (!wait_) {
        ++dropped_;  // the worker is still on the previous block: refill this one
        return false;
      }
      while (done_.load(std::memory_order_acquire) < previous) std::this_thread::yield();
    }
    const std::vector<double>& e = estimates_[static_cast<std::size_t>(previous % 2)];
    for (std::size_t i = 0; i < adopted_.size(); ++i) adopted_[i] = e[i];
    adopted = true;
  }
  handed_.store(block_index_, std::memory_order_release);
  if (inline_) {
    // The worker's step, here: block k into the estimate adopted at the end of block k+1.
    const auto slot = static_cast<std::size_t>(block_index_ % 2);
    process_(buffers_[slot], estimates_[slot],
             static_cast<double>(block_index_ + 2) * static_cast<double>(block_) / fs_, history_);
    done_.store(block_index_, std::memory_order_release);
  }
  ++block_index_;
  fill_ = &buffers_[static_cast<std::size_t>(block_index_ % 2)];
  return adopted;
}

void BlockWorker::drain() noexcept {
  while (done_.load(std::memory_order_acquire) < handed_.load(std::memory_order_acquire))
    std::this_thread::yield();
}

std::vector<EstimateTrack> BlockWorker::estimates() noexcept {
  drain();
  return history_.snapshot();
}

void BlockWorker::reset() noexcept {
  handed_.store(-1, std::memory_order_release);
  if (inline_) {
    reset_state_();
    history_.clear();
    for (auto& e : estimates_) e = initial_;
    done_.store(-1, std::memory_order_release);
  } else {
    const std::uint64_t request = reset_request_.load(std::memory_order_relaxed) + 1;
    reset_request_.store(request, std::memory_order_release);
    while (reset_ack_.load(std::memory_order_acquire) != request) std::this_thread::yield();
  }
  block_index_ = 0;
  filled_ = 0;
  dropped_ = 0;
  fill_ = &buffers_[0];
  adopted_ = initial_;
}

void BlockWorker::run() {
  std::int64_t next = 0;
  std::uint64_t seen_reset = 0;
  int idle = 0;
  while (!stop_.load(std::memory_order_acquire)) {
    if (const std::uint64_t r = reset_request_.load(std::memory_order_acquire); r != seen_reset) {
      reset_state_();
      history_.clear();
      for (auto& e : estimates_) e = initial_;
      next = 0;
      done_.store(-1, std::memory_order_release);
      seen_reset = r;
      reset_ack_.store(r, std::memory_order_release);
      continue;
    }
    if (handed_.load(std::memory_order_acquire) >= next) {
      const auto slot = static_cast<std::size_t>(next % 2);
      // The estimate after block `next` comes into use at the end of block next + 1.
      process_(buffers_[slot], estimates_[slot],
               static_cast<double>(next + 2) * static_cast<double>(block_) / fs_, history_);
      done_.store(next, std::memory_order_release);
      ++next;
      idle = 0;
      continue;
    }
    // Idle: poll, slower after a while (a finished run's worker costs next to nothing).
    std::this_thread::sleep_for(std::chrono::microseconds(++idle < 2000 ? 20 : 500));
  }
}

}  // namespace shakearray
