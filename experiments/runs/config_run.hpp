#pragma once
// Runs built from a configuration: the compensator it names, one time-view run on its
// record, and an H1 measurement of the loop's transfer matrix from a noise run. Every
// program (the CLI, tests, examples, the Python module) calls these; none rebuilds them.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "shakearray/compensators/framework/registry.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/config.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/motion.hpp"
#include "shakearray/core/signal.hpp"
#include "shakearray/core/simulator.hpp"

namespace shakearray {

/// The registry every run uses: the built-ins, and whatever a program of a user's own adds
/// before it runs anything.
[[nodiscard]] CompensatorRegistry& registry();

/// The configured compensator (nullptr for "none"), designed on `model`, or, if its
/// parameters name a `model` file (a fit.toml), on the configuration overlaid by that file
/// (Config::merge_model_file); the loop's delay_samples goes in its context. Throws
/// std::invalid_argument for an unknown name, a bad parameter, a bad model file (the
/// message starts "compensator.model:") or a signal the loop does not measure.
[[nodiscard]] std::unique_ptr<Compensator> make_compensator(const Config& config, const ModelParams& model,
                                                            double sample_rate_hz);

/// The same for another compensator spec than the configured one (the online inverse run
/// beside a drive iteration); nullptr for "none".
[[nodiscard]] std::unique_ptr<Compensator> make_compensator(const Config& config, const Config::CompensatorSpec& spec,
                                                            const ModelParams& model, double sample_rate_hz);
/// Whether the configured compensator (or a member of its chain) steps a Python object
/// (CompensatorEntry::needs_interpreter); false for none or an unknown name.
[[nodiscard]] bool compensator_needs_interpreter(const Config& config);

/// One compensator of a spec, without the fallback's guard (a chain's member); never
/// "none".
[[nodiscard]] std::unique_ptr<Compensator> build_compensator(const Config& config, const Config::CompensatorSpec& spec,
                                                             const ModelParams& model, double sample_rate_hz);

/// What make_compensator gives a compensator's factory: `model`, the rate, the loop's
/// delay_samples and measured signals. `model` must outlive it.
[[nodiscard]] CompensatorContext compensator_context(const Config& config, const ModelParams& model,
                                                     double sample_rate_hz);
/// `c` inside the fallback (compensators/framework/fallback.hpp) when the configuration's
/// safety.fallback is on, as make_compensator wraps every compensator; else `c` itself.
[[nodiscard]] std::unique_ptr<Compensator> with_fallback(const Config& config, const ModelParams& model,
                                                         double sample_rate_hz, std::unique_ptr<Compensator> c);

/// config.resolved_json() with the compensator's parameters completed by its defaults.
[[nodiscard]] nlohmann::json resolved_config_json(const Config& config);

/// The text of `shakearray compensators`: every entry with its parameters, units,
/// defaults, limits and help.
[[nodiscard]] std::string describe_compensators(const CompensatorRegistry& r);

/// The loop's simulator, refused before it runs if unstable (UnstableLoopError, loop.hpp):
/// the continuous loop with an LTI compensator (or TVC alone under an adaptive one), then
/// the digital loop, sampled, held and delayed as it will run.
[[nodiscard]] std::unique_ptr<Simulator> stable_simulator(const ModelParams& params, const SimulationOptions& options,
                                                          std::unique_ptr<Compensator> compensator);

/// The configured loop in the frequency view, as `freq` builds it: TVC and the configured
/// compensator's continuous realization, refused if unstable (UnstableLoopError naming
/// the poles) or if the compensator is adaptive (std::invalid_argument: it has no fixed
/// realization; its frequency view is an H1 estimate from the time view).
struct ConfiguredLoop {
  ClosedLoop loop;
  std::string compensator;  // its name, empty for none
  ModelParams model;
};
[[nodiscard]] ConfiguredLoop configured_loop(const Config& config);

/// Passes a run's rows on with each table's reference columns (reference_acceleration,
/// reference_displacement) replaced by the target's: for a loop fed a drive other than
/// its target (a drive iteration's), so that the metrics and the log compare the motion
/// with the target.
class RetargetSink final : public RunSink {
 public:
  /// One target per table, or one for all; it must outlive the sink.
  RetargetSink(std::span<const Reference> target, RunSink& next) : target_(target), next_(&next) {}
  void begin(const std::vector<std::string>& channels, double fs_hz, int n_tables, std::size_t max_rows) override;
  void write(const double* rows, std::size_t n_rows) override;
  void end() override { next_->end(); }

 private:
  std::span<const Reference> target_;
  RunSink* next_;
  std::vector<std::size_t> acc_col_, disp_col_;
  std::size_t width_ = 0, row_ = 0;
  std::vector<double> buf_;
};

/// One time-view run: the record, its references, the run's report, log and metrics.
struct SimulationRun {
  GroundMotion record;
  Reference reference;  // empty when the run streamed its rows to a sink
  ReferenceSummary reference_summary;
  RunReport report;
  TimeHistory log;
  RunMetrics metrics;
  std::vector<EstimateTrack> estimates;  // an adaptive compensator's online estimates (Compensator::estimates)
  /// Diverged or interlock tripped (the log then ends there).
  [[nodiscard]] bool stopped() const noexcept {
    return report.status == RunStatus::kDiverged || report.status == RunStatus::kInterlock;
  }
};

/// Memory a time-view run may take before it is refused at once [bytes] (8 GiB: the
/// machine this runs on in CI has 24 GiB).
inline constexpr double kRunMemoryBudgetBytes = 8.0 * 1073741824.0;
/// Throws std::invalid_argument, saying how much it would need, if a run of `samples`
/// ticks on `n_tables` tables would take more memory than kRunMemoryBudgetBytes; the log
/// counts only if it is kept in memory.
void check_run_budget(std::size_t samples, int n_tables, double sample_rate_hz, bool log_in_memory = true);

/// What a streamed run (run_simulation with a sink) may take: the work, ticks times
/// tables, at most kRunWorkBudget (about 20 minutes on this project's machine), and the
/// time-history CSV at most kCsvBudgetBytes (at about 15 bytes a value). Throws
/// std::invalid_argument saying how much it would take.
inline constexpr double kRunWorkBudget = 5e9, kCsvBudgetBytes = 16.0 * 1073741824.0;
void check_stream_budget(std::size_t samples, int n_tables, double sample_rate_hz, int log_decimation);

/// Records prepared once and shared by the runs of one process that use them (a suite's
/// runs on a few records): the loaded record and its references (prepare_reference), keyed
/// by the record, its processing and the rate. Thread-safe; an entry is prepared once, by
/// the first run that asks for it, while the others wait.
class ReferenceCache {
 public:
  struct Entry {
    GroundMotion record;
    Reference reference;
    ReferenceSummary summary;
  };
  /// The record's entry, made once; a record beyond the table's stroke or velocity limit is
  /// refused before its references are made (check_table_limits_early).
  [[nodiscard]] std::shared_ptr<const Entry> get(const RecordSpec& spec, const MotionProcessing& processing,
                                                 double sample_rate_hz, double stroke_m, double max_velocity_m_s);

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const Entry>> entries_;
};

/// Loads and prepares the record, checks it against the table's stroke and velocity
/// (LimitError), refuses a run beyond the memory budget before allocating it, refuses an
/// unstable loop (continuous, then digital), runs the loop with the configured compensator
/// and computes the metrics as the rows come (MetricsAccumulator). The rows go to `sink`
/// if one is given: then the reference is computed as the run reads it (ReferenceStream)
/// and run.log and run.reference stay empty, so nothing of the run is held in memory.
/// Else the reference and the rows are kept, in run.reference and run.log. With a drive file
/// (simulate.drive, iterate_run.hpp's load_drive_file), the loop is fed the drive and the
/// record's references stay the target of the metrics and the log (RetargetSink); the
/// drive is checked against the table's limits too. Throws for bad input only; a run that
/// diverges returns with report.status saying so.
[[nodiscard]] SimulationRun run_simulation(const Config& config, RunSink* sink = nullptr);
/// The same run with `compensator` (may be nullptr) in place of the configured one: one
/// built on a model the configuration does not hold (the paper's fit-built FFC).
[[nodiscard]] SimulationRun run_simulation(const Config& config, std::unique_ptr<Compensator> compensator,
                                           RunSink* sink = nullptr);
/// The same run on `record` in place of the configuration's simulate.record (a record a
/// program holds in memory: the Python module's arrays); the configuration's processing,
/// drive file and compensator apply as to the configured record.
[[nodiscard]] SimulationRun run_simulation(const Config& config, const GroundMotion& record,
                                           std::unique_ptr<Compensator> compensator, RunSink* sink = nullptr);
/// The run to a sink with the record and its references from `cache` (prepared there once
/// for every run that shares them) rather than streamed: for many runs on a few records.
/// No drive file (simulate.drive) is taken here. Without `displacement_delay` the metrics'
/// displacement.time_delay_ms is NaN, not computed (MetricsAccumulator).
[[nodiscard]] SimulationRun run_simulation(const Config& config, RunSink& sink, ReferenceCache& cache,
                                           bool displacement_delay = true);

/// How measure_frf excites the loop.
struct FrfMeasurementOptions {
  int input_table = 0;  // 0-based: this table gets the noise, the others rest
  double duration_s = 200.0;
  double discard_s = 20.0;                // start-up and adaptation, left out of the estimate
  double f_lo_hz = 0.1, f_hi_hz = 150.0;  // band of the noise
  double rms_m_s2 = 0.3;                  // acceleration RMS of the reference
  std::size_t segment_length = 32768;     // Welch segments (0.125 Hz at 4096 Hz)
  std::uint64_t seed = 20261213;
};

/// The H1 estimate of column `input_table` of the loop's transfer matrix, as a lab
/// measures it: seeded band-limited noise as the reference acceleration of one table, the
/// others at rest, and h1_estimate (core/signal.hpp) from that reference to each table's
/// true acceleration.
struct MeasuredFrf {
  std::vector<FrfEstimate> outputs;  // one per table i: H_{i, input_table}
  RunReport report;                  // of the noise run; a stopped run leaves outputs empty
};
[[nodiscard]] MeasuredFrf measure_frf(const ModelParams& model, const SimulationOptions& options,
                                      std::unique_ptr<Compensator> compensator, const FrfMeasurementOptions& how = {});

}  // namespace shakearray
