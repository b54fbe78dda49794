#pragma once
// Online identification beside the control tick, for adaptive compensators
// (ffc_adaptive.hpp, rfc_adaptive.hpp). Two pieces:
//
// Rls          recursive least squares with exponential forgetting on an equation-error
//              regression y = phi^T theta:
//                e = y - phi^T theta,  g = P phi / (lambda + phi^T P phi),
//                theta += g e,         P = (P - g phi^T P) / lambda,
//              with the forgetting suspended while trace(P) exceeds trace_limit (no
//              wind-up when the test is at rest: the regressors vanish and P would grow as
//              lambda^-k). lambda = 1 - 1 / (fs memory_s).
//
// BlockWorker  the estimator's thread. The tick only copies its samples into the block
//              being filled and, at a block's end, hands it over and adopts an estimate;
//              everything else (filters, the RLS, rebuilding a model) runs on the worker.
//              Timing, deterministic by default: at the end of block k the tick
//                1. waits until the worker has finished block k-1 (a simulation runs much
//                   faster than real time, so the worker may lag the tick's clock),
//                2. adopts the estimate after block k-1,
//                3. hands block k to the worker,
//              so the estimate from the samples up to the end of block k-1 acts from the
//              first tick of block k+1 on: a latency of one to two blocks, the same in every
//              run (byte-identical results). With `wait = false` (a real-time controller)
//              step 1 never waits: if the worker has not finished, the tick keeps the
//              estimate it has and drops block k (dropped_blocks() counts them).
//              The hand-over is two buffers and three atomics; the tick never locks, never
//              allocates and never makes a system call.
//              Inline (deterministic timing only, where the thread that builds the worker
//              has called run_estimators_inline(true), as a suite's workers do: they keep
//              every core busy already): no thread; at the end of block k the tick
//              processes block k itself, and adopts the estimate at the end of block k+1
//              as above, so the results are the threaded ones, bit for bit (the tick then
//              does the worker's work, its allocations included).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

#include <Eigen/Dense>

#include "shakearray/core/compensator.hpp"
#include "shakearray/core/param_table.hpp"
#include "shakearray/core/state_space.hpp"

namespace shakearray {

/// The online estimator's parameters, shared by the adaptive compensators.
struct OnlineParams {
  double memory_s = 1.0;          // the RLS forgetting: lambda = 1 - 1 / (fs memory_s)
  double block_samples = 256;     // samples per hand-over to the estimator (whole number)
  double filter_hz = 40.0;        // corner of the state-variable filter of the equation error
  bool wait_for_estimate = true;  // deterministic hand-over (below); false: real-time
  [[nodiscard]] static const ParamTable<OnlineParams>& table();
  /// The table's limits, block_samples a whole number, filter_hz below a quarter of the rate.
  void validate(double sample_rate_hz) const;
  [[nodiscard]] double forgetting(double sample_rate_hz) const noexcept { return 1.0 - 1.0 / (sample_rate_hz * memory_s); }
};

class Rls {
 public:
  Rls() = default;
  /// `n` parameters starting at `theta0` with covariance p0 I.
  Rls(Eigen::VectorXd theta0, double p0, double lambda, double trace_limit);
  void reset() noexcept;
  /// One regression row; allocates nothing.
  void update(const Eigen::VectorXd& phi, double y) noexcept;
  [[nodiscard]] const Eigen::VectorXd& theta() const noexcept { return theta_; }
  [[nodiscard]] const Eigen::MatrixXd& covariance() const noexcept { return P_; }

 private:
  Eigen::VectorXd theta0_, theta_, g_, Pphi_;
  Eigen::MatrixXd P_;
  double p0_ = 1.0, lambda_ = 1.0, trace_limit_ = 1.0;
};

/// Rls on an equation error y = phi^T theta in physical units: theta is estimated as
/// theta0 .* t (t near 1, prior covariance 1e-2 I: a 10 % standard deviation), each row
/// divided by the running RMS of y over the memory (a weighted mean from the start on), and
/// no update while that mean square is below 1e-8 of its largest (the test at rest).
class EquationErrorRls {
 public:
  EquationErrorRls() = default;
  EquationErrorRls(const Eigen::VectorXd& theta0, double lambda);
  void reset() noexcept;
  /// One row; allocates nothing.
  void update(const Eigen::VectorXd& phi, double y) noexcept;
  /// The estimate, in physical units.
  [[nodiscard]] double theta(Eigen::Index i) const noexcept { return rls_.theta()(i) * theta0_(i); }

 private:
  Rls rls_;
  Eigen::VectorXd theta0_, row_;
  double lambda_ = 1.0, ms_ = 0.0, ms_max_ = 0.0, weight_ = 0.0;
};

/// The state-variable filter F(s) = w^2 / (s^2 + 2 0.7 w s + w^2) with outputs
/// [F, s F, s^2 F] (the first `outputs` of them, 1 to 3).
[[nodiscard]] StateSpace state_variable_filter(double w_rad_s, int outputs);

/// Estimates against time, written by the worker and read after a run.
class EstimateHistory {
 public:
  void add_track(std::string name, std::string unit);
  /// One value per track, in their order, coming into use at `t_s`.
  void append(double t_s, std::span<const double> values);
  void clear();
  [[nodiscard]] std::vector<EstimateTrack> snapshot() const;

 private:
  mutable std::mutex mutex_;
  std::vector<EstimateTrack> tracks_;
};

/// For BlockWorkers built on the calling thread from now on: with deterministic timing,
/// process the blocks on the tick's thread instead of a worker's (above). Returns the
/// previous setting.
bool run_estimators_inline(bool on) noexcept;

class BlockWorker {
 public:
  /// Processes one block of `block_samples` samples of `sample_width` doubles each (row
  /// per sample), writes the estimate (as many doubles as `initial`) and may record it in
  /// `history` (this worker's history()) at `in_use_at_s`, the time the tick adopts it (the
  /// end of the next block). Runs on the worker; it must not reach the worker through its
  /// owner, which may be destroying it.
  using Process = std::function<void(std::span<const double> block, std::span<double> estimate, double in_use_at_s,
                                     EstimateHistory& history)>;
  /// Starts the thread. `initial` is the estimate before the first adoption; the rate gives
  /// the blocks' times.
  BlockWorker(std::size_t block_samples, std::size_t sample_width, double sample_rate_hz, std::vector<double> initial,
              Process process, std::function<void()> reset_worker_state, bool wait);
  ~BlockWorker();
  BlockWorker(const BlockWorker&) = delete;
  BlockWorker& operator=(const BlockWorker&) = delete;

  /// The row of the current sample, to be filled by the tick.
  [[nodiscard]] std::span<double> sample() noexcept {
    return {fill_->data() + filled_ * width_, width_};
  }
  /// After the row is filled: counts it, and at a block's end hands over and adopts
  /// (above). Returns true when a new estimate was adopted.
  bool commit() noexcept;
  /// The estimate in use.
  [[nodiscard]] std::span<const double> estimate() const noexcept { return adopted_; }
  /// Back to the start: waits for the worker to go idle, then clears both sides (the
  /// worker's state through reset_worker_state).
  void reset() noexcept;
  [[nodiscard]] std::uint64_t dropped_blocks() const noexcept { return dropped_; }
  [[nodiscard]] std::size_t block_samples() const noexcept { return block_; }
  /// Blocks handed over and not yet processed: waits for them (not for the tick).
  void drain() noexcept;
  /// The estimates recorded by the process, cleared by reset().
  [[nodiscard]] EstimateHistory& history() noexcept { return history_; }
  /// drain(), then the history.
  [[nodiscard]] std::vector<EstimateTrack> estimates() noexcept;

 private:
  void run();
  std::size_t block_, width_;
  double fs_;
  Process process_;
  std::function<void()> reset_state_;
  bool wait_;
  bool inline_ = false;  // no thread: the tick processes each block (above)
  std::vector<double> buffers_[2], estimates_[2], initial_, adopted_;
  std::vector<double>* fill_ = &buffers_[0];
  std::size_t filled_ = 0;
  std::int64_t block_index_ = 0;  // of the block being filled
  std::uint64_t dropped_ = 0;
  EstimateHistory history_;
  std::atomic<std::int64_t> handed_{-1}, done_{-1};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> reset_request_{0}, reset_ack_{0};
  std::thread thread_;
};

}  // namespace shakearray
