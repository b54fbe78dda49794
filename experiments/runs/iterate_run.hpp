#pragma once
// `shakearray iterate`: offline drive iteration (iterate/drive_iteration.hpp) on the loop a
// configuration describes, with the matrix measured from a noise run as a lab does, and
// the online inverse (a registry compensator, `iterate.online`) run beside it.
//
// The workflow, every run a full time-view run of the loop with its compensator:
//   1. identification: every table driven by its own noise at identification_level times
//      the target's acceleration RMS, iterate.identification_s long; the H1 matrix from
//      the drives to the measured accelerations (sensor noise on unless
//      iterate.sensor_noise = false; the test runs follow simulate.sensor_noise). With
//      iterate.sensor_correction, every measured acceleration (of the noise run and of
//      the test runs) has the model's sensor dynamics divided out offline first;
//   2. its regularized inverse (refused, naming the frequency, if ill-conditioned in the
//      band);
//   3. run 0 with the record's references, then the corrected drives; each run's metrics
//      are of the true table motion against the record's references (the target), not
//      against the drive the loop was fed. Run k's sensor noise has seed simulate.seed + k.
// A run whose drive needs more stroke or velocity than the table has, whose valve drive
// goes beyond simulate.drive_limit, or that diverges or trips an interlock, stops the
// iteration; the best run so far is the result.

#include <optional>
#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/iterate/drive_iteration.hpp"
#include "shakearray/iterate/options.hpp"

namespace shakearray {

/// One run of the iteration, decimated for figures: per table its drive (the acceleration
/// command), the true table acceleration and the target.
struct IterationTrace {
  int iteration = 0;
  double dt_s = 0.0;
  std::vector<std::vector<double>> drive, acceleration;  // per table
};

/// The online inverse's runs on the same record (its compensator, with its defaults, in
/// place of the configured one): iterate.online_passes passes, an aic starting each from
/// the weights the last one left (another compensator runs once).
struct OnlineInverseRun {
  std::string compensator;
  std::vector<RunReport> reports;
  std::vector<RunMetrics> passes;
};

struct IterateRun {
  iterate::IterateOptions settings;
  double fs_hz = 0.0;
  double drive_limit = 1.0;  // simulate.drive_limit, which a run's valve drive must stay within
  double target_rms_m_s2 = 0.0, identification_rms_m_s2 = 0.0;
  RunReport identification_report;
  iterate::TransferMatrix matrix;
  iterate::Conditioning conditioning;
  std::string failure;  // set when the matrix was refused: then no iteration ran
  iterate::IterationResult result;
  Reference target;                    // the record's references (every table's)
  std::vector<IterationTrace> traces;  // one per run
  std::optional<OnlineInverseRun> online;
  /// The best drive played again with sensor noise on (when the test runs had none): what
  /// the noise's own motion adds to the error.
  std::optional<RunMetrics> noisy_replay;
  /// Finished with the target reached or the iterations used up.
  [[nodiscard]] bool ok() const noexcept {
    return failure.empty() &&
           (result.stop == iterate::StopReason::kTarget || result.stop == iterate::StopReason::kMaxIterations);
  }
};

/// Steps 1-3 above. Throws for bad input found before any run (a bad key, an unstable
/// loop, a record beyond the table's limits); an ill-conditioned matrix or a failed
/// iteration is reported in the result (failure, result.stop), with what was done.
[[nodiscard]] IterateRun run_drive_iteration(const Config& config);

/// The measured matrix's identification run alone (step 1), for a loop and a target RMS.
struct MeasuredMatrix {
  iterate::TransferMatrix matrix;
  RunReport report;
  double rms_m_s2 = 0.0;
};
[[nodiscard]] MeasuredMatrix measure_transfer_matrix(const Config& config, double target_rms_m_s2);

/// Per-table references from a drive (a, v, d each per table) at fs.
[[nodiscard]] std::vector<Reference> drive_references(const iterate::Drive& drive, double fs_hz);


}  // namespace shakearray
