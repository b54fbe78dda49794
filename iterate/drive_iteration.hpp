#pragma once
// Offline drive iteration (time waveform replication) on the measured transfer matrix:
//
//   run 0:      d_0 = r                                (the loop as it is, for reference)
//   run 1:      d_1 = r + (H^+ - I) r                  (= H^+ r in the band, r outside)
//   run k + 1:  d_k+1 = d_k + beta H^+ (r - y_k)       (k >= 1)
//
// per frequency, H^+ the regularized inverse of transfer_matrix.hpp (zero outside the
// band, so the band limits every correction), r the target acceleration of every table,
// y_k the measured (sensor) accelerations of run k: what a lab has. The drive is the
// acceleration command fed to TVC with its velocity and displacement; each correction is
// made to end at rest and integrated as the simulator's references are
// (at_rest_reference), so the drive stays consistent and starts and ends at rest.
//
// After each run, the measured error in the band, e_k = 100 % |P (r - y_k)| / |r| per
// table (P the band's projection, by Parseval on the FFT; the sensor noise outside the band
// stays out of the decision), decides:
//   - target:     every table's e_k <= target_nrms_pct: stop;
//   - diverged:   the worst table's e_k > (1 + divergence_growth) times the best run's:
//                 stop, and the best run's drive is the result;
//   - run failed: the run stopped or was refused (diverged, interlock, a drive beyond
//                 saturation or stroke): stop, the best so far is the result;
//   - else the next run, up to max_iterations corrected runs.
// The caller runs the loop (a full time-view run with its compensator; experiments/
// iterate_run.hpp) and computes the metrics of the true motion, kept with each step.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "shakearray/core/metrics.hpp"
#include "shakearray/iterate/transfer_matrix.hpp"

namespace shakearray::iterate {

struct IterationOptions {
  double beta = 0.8;               // gain of the update, in (0, 2)
  int max_iterations = 5;          // corrected runs after run 0
  double target_nrms_pct = 1.0;    // measured in-band error to stop at
  double divergence_growth = 0.1;  // diverged above (1 + this) x the best error
  void validate() const;           // std::invalid_argument naming the field
};

/// Acceleration, velocity and displacement commands per table.
using Drive = RegularizedInverse::Filtered;

/// What one run of the loop gives the iteration.
struct LoopRun {
  std::vector<std::vector<double>> measured;  // per table, the drive's length: measured acceleration
  RunMetrics metrics;                         // of the true motion against the target
  std::string problem;                        // "" if the run is usable, else why not (one line)
};

enum class StopReason { kTarget, kMaxIterations, kDiverged, kRunFailed };
[[nodiscard]] const char* to_string(StopReason s) noexcept;

struct IterationStep {
  int iteration = 0;
  std::vector<double> measured_nrms_pct;  // e_k per table
  double worst_measured_nrms_pct = 0.0;
  RunMetrics metrics;
  std::string problem;  // of a failed run (then the step has no error)
};

struct IterationResult {
  std::vector<IterationStep> steps;  // run 0 first; a failed run's step last
  Drive best_drive;                  // of the run with the least worst error
  int best_iteration = -1;           // -1: no run succeeded (run 0 failed), best_drive empty
  StopReason stop = StopReason::kMaxIterations;
  std::string message;  // one line: why it stopped
};

/// The loop for one drive; `iteration` is the run's number.
using RunLoop = std::function<LoopRun(int iteration, const Drive& drive)>;

/// 100 % |P (r - y)| / |r|, P the band [f_lo, f_hi] (a Parseval sum on the FFT).
[[nodiscard]] double band_nrms_percent(const std::vector<double>& r, const std::vector<double>& y, double fs_hz,
                                       double f_lo_hz, double f_hi_hz);

/// The iteration above from `target` (the references of every table). Throws
/// std::invalid_argument for bad options or a target that does not match the inverse; a
/// run that fails is a stop, not an exception.
[[nodiscard]] IterationResult iterate_drive(const Drive& target, const RegularizedInverse& inverse, double fs_hz,
                                            const IterationOptions& options, const RunLoop& run);

}  // namespace shakearray::iterate
