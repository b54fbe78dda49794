#include "shakearray/experiments/runs/config_run.hpp"

#include "shakearray/experiments/runs/plugins.hpp"
#include "shakearray/experiments/runs/validate_run.hpp"
#include "shakearray/iterate/drive_file.hpp"

#include "shakearray/compensators/framework/chain.hpp"
#include "shakearray/compensators/framework/fallback.hpp"

#include "shakearray/core/loop.hpp"
#include "shakearray/experiments/runs/iterate_run.hpp"
#include "shakearray/experiments/output/output.hpp"

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <limits>

namespace shakearray {

CompensatorRegistry& registry() {
  static CompensatorRegistry r = builtin_registry();
  return r;
}

std::unique_ptr<Compensator> make_compensator(const Config& config, const ModelParams& model, double fs) {
  const std::vector<Config::CompensatorSpec> chain = config.compensator_chain();
  if (chain.empty()) return make_compensator(config, config.compensator_spec(), model, fs);
  // [[compensators]]: each member built as one compensator is, the chain guarded as one.
  std::vector<std::unique_ptr<Compensator>> members;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    try {
      members.push_back(build_compensator(config, chain[k], model, fs));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("compensators." + std::to_string(k + 1) + ": " + e.what());
    }
  }
  return with_fallback(config, model, fs, std::make_unique<CompensatorChain>(std::move(members), model));
}

std::unique_ptr<Compensator> make_compensator(const Config& config, const Config::CompensatorSpec& spec,
                                              const ModelParams& model, double fs) {
  if (spec.name == "none") return nullptr;
  return with_fallback(config, model, fs, build_compensator(config, spec, model, fs));
}

bool compensator_needs_interpreter(const Config& config) {
  std::vector<Config::CompensatorSpec> specs = config.compensator_chain();
  specs.push_back(config.compensator_spec());
  for (const Config::CompensatorSpec& s : specs)
    for (const CompensatorEntry& e : registry().entries())
      if (e.name == s.name && e.needs_interpreter) return true;
  return false;
}

std::unique_ptr<Compensator> build_compensator(const Config& config, const Config::CompensatorSpec& spec,
                                               const ModelParams& model, double fs) {
  CompensatorContext ctx = compensator_context(config, model, fs);
  // A model file: the compensator is designed on the configuration overlaid by it.
  ModelParams design;
  if (const auto it = spec.params.find("model"); it != spec.params.end()) {
    if (const auto* path = std::get_if<std::string>(&it->second); path && !path->empty()) {
      Config overlaid = config;
      try {
        overlaid.merge_model_file(*path);
        design = overlaid.model();
      } catch (const std::exception& e) {
        throw std::invalid_argument("compensator.model: " + std::string(e.what()));
      }
      ctx.model = &design;
    }
  }
  return registry().create(spec.name, spec.params, ctx);
}

CompensatorContext compensator_context(const Config& config, const ModelParams& model, double fs) {
  CompensatorContext ctx;
  ctx.model = &model;
  ctx.sample_rate_hz = fs;
  ctx.delay_samples = config.simulation_options().delay_samples;
  ctx.measured = config.measured_signals();
  return ctx;
}

std::unique_ptr<Compensator> with_fallback(const Config& config, const ModelParams& model, double fs,
                                           std::unique_ptr<Compensator> c) {
  // The fallback (compensators/framework/fallback.hpp) around it, on the loop's model and sensors.
  if (const SimulationOptions opt = config.simulation_options(); c && opt.safety.fallback.enabled)
    c = std::make_unique<GuardedCompensator>(std::move(c), opt.safety.fallback, guard_limits(model, opt),
                                             model.n_tables(), fs);
  return c;
}

nlohmann::json resolved_config_json(const Config& config) {
  nlohmann::json j = config.resolved_json();
  // What code made the result, beside the built-ins: every plugin loaded.
  for (const PluginRecord& p : loaded_plugins())
    j["plugins"].push_back({{"path", p.path.string()},
                            {"shakearray_version", p.shakearray_version},
                            {"sha256", p.sha256},
                            {"compensators", p.compensators}});
  const double fs = config.simulation_options().sample_rate_hz;
  const std::vector<Config::CompensatorSpec> chain = config.compensator_chain();
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const ParamMap all = registry().entry(chain[k].name).resolve(chain[k].params, fs);
    for (const auto& kv : all) std::visit([&](const auto& x) { j["compensators"][k][kv.first] = x; }, kv.second);
  }
  const Config::CompensatorSpec spec = config.compensator_spec();
  if (spec.name == "none") return j;
  const ParamMap all = registry().entry(spec.name).resolve(spec.params, fs);
  for (const auto& kv : all) std::visit([&](const auto& x) { j["compensator"][kv.first] = x; }, kv.second);
  return j;
}

std::string describe_compensators(const CompensatorRegistry& r) {
  std::string out = "compensators (config: [compensator] name = \"...\", then its parameters as keys):\n";
  for (const CompensatorEntry& e : r.entries()) {
    out += "\n" + e.name + "\n  " + e.summary + "\n";
    out += e.needs_hydraulic_model.empty()
               ? "  model: none needed (runs on a black-box table too)\n"
               : "  model: the hydraulic table (" + e.needs_hydraulic_model + ")\n";
    std::size_t w = 4;
    for (const ParamSpec& p : e.params) w = std::max(w, p.name.size());
    for (const ParamSpec& p : e.params) {
      std::string name = p.name;
      name.resize(w, ' ');
      const std::string limits = p.limits_text();
      out += "  " + name + "  default " + to_string(p.default_value) + (p.unit.empty() ? "" : " [" + p.unit + "]") +
             (limits.empty() ? "" : " (" + limits + ")") + ": " + p.help + "\n";
    }
  }
  return out;
}

void check_run_budget(std::size_t samples, int n_tables, double sample_rate_hz, bool log_in_memory) {
  // The references (3 doubles a sample), the log (kChannelsPerTable per table) if kept,
  // the resampling's spectra (about 12 doubles an output sample at 4x oversampling) and
  // the metrics' decimated spectra (2 per table, every 2nd sample at most).
  const double per_table = (log_in_memory ? kChannelsPerTable : 0.0) + 1.0;
  const double bytes = static_cast<double>(samples) * 8.0 * (3.0 + per_table * static_cast<double>(n_tables) + 12.0);
  if (bytes > kRunMemoryBudgetBytes) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "simulate: the run would need about %.3g GiB (%.4g samples at %g Hz, %.4g s, %d tables), more than "
                  "the budget of %.3g GiB; shorten the record, its padding or simulate.time_scale",
                  bytes / 1073741824.0, static_cast<double>(samples), sample_rate_hz,
                  static_cast<double>(samples) / sample_rate_hz, n_tables, kRunMemoryBudgetBytes / 1073741824.0);
    throw std::invalid_argument(buf);
  }
}

ConfiguredLoop configured_loop(const Config& config) {
  const ModelParams params = config.model();
  const std::unique_ptr<Compensator> comp =
      make_compensator(config, params, config.simulation_options().sample_rate_hz);
  if (comp && !comp->realization())
    throw std::invalid_argument("compensator '" + std::string(comp->name()) +
                                "' is adaptive and has no fixed realization: its frequency view is an H1 estimate from "
                                "the time view (`shakearray paper` reports it), not `freq`");
  ConfiguredLoop out{build_closed_loop(params, comp ? comp->realization() : nullptr),
                     comp ? std::string(comp->name()) : std::string(), params};
  require_stable(out.loop);
  return out;
}

std::unique_ptr<Simulator> stable_simulator(const ModelParams& params, const SimulationOptions& options,
                                            std::unique_ptr<Compensator> compensator) {
  require_stable(build_closed_loop(params, compensator ? compensator->realization() : nullptr));
  auto sim = std::make_unique<Simulator>(params, options, std::move(compensator));
  sim->require_digital_stable();
  return sim;
}

void RetargetSink::begin(const std::vector<std::string>& channels, double fs, int n_tables, std::size_t max_rows) {
  if (target_.size() != 1 && target_.size() != static_cast<std::size_t>(n_tables))
    throw std::invalid_argument("retarget: " + std::to_string(target_.size()) + " targets for " +
                                std::to_string(n_tables) + " tables");
  width_ = channels.size();
  row_ = 0;
  acc_col_.clear();
  disp_col_.clear();
  auto find = [&](const std::string& name) {
    const auto it = std::find(channels.begin(), channels.end(), name);
    if (it == channels.end()) throw std::invalid_argument("retarget: the run logs no " + name);
    return static_cast<std::size_t>(it - channels.begin());
  };
  for (int i = 0; i < n_tables; ++i) {
    acc_col_.push_back(find(channel_name(i, Channel::kReferenceAcceleration)));
    disp_col_.push_back(find(channel_name(i, Channel::kReferenceDisplacement)));
  }
  buf_.assign(width_ * Simulator::kBlockRows, 0.0);
  next_->begin(channels, fs, n_tables, max_rows);
}

void RetargetSink::write(const double* rows, std::size_t n_rows) {
  if (buf_.size() < n_rows * width_) buf_.resize(n_rows * width_);
  std::copy(rows, rows + n_rows * width_, buf_.begin());
  for (std::size_t r = 0; r < n_rows; ++r, ++row_)
    for (std::size_t i = 0; i < acc_col_.size(); ++i) {
      const Reference& t = target_[target_.size() == 1 ? 0 : i];
      const bool in = row_ < t.size();
      buf_[r * width_ + acc_col_[i]] = in ? t.acceleration_m_s2[row_] : 0.0;
      buf_[r * width_ + disp_col_[i]] = in ? t.displacement_m[row_] : t.displacement_m.back();
    }
  next_->write(buf_.data(), n_rows);
}

namespace {
// The reference's velocity limit: the hydraulic table's at full valve opening; a black-box
// table's is not known (its stroke still bounds the reference).
double velocity_limit(const ModelParams& params) {
  return params.lti ? std::numeric_limits<double>::infinity() : params.tables[0].max_velocity_m_s();
}

// simulate.record_format = "lab": the record's reference channel (simulate.record_column,
// an [identify.channels.NAME]) at the record's own rate (validate_run.hpp), the loop at that
// rate, the compensator built for it.
SimulationRun run_lab_simulation(const Config& given, RunSink* sink) {
  const RecordSpec spec = given.record_spec();
  if (spec.column.empty())
    throw ConfigError("simulate.record_format = \"lab\" needs simulate.record_column: the reference channel's name "
                      "in [identify.channels]");
  const identify::LabRecord rec = read_lab_record(given, spec.path, {spec.column});
  Config config = given;
  config.set_value("simulate.sample_rate_hz", rec.fs_hz);
  const ModelParams params = config.model();
  const SimulationOptions options = config.simulation_options();
  const Config::OutputOptions output = config.simulation_output();
  if (!config.drive_file().empty()) throw ConfigError("simulate.drive takes a ground-motion record, not a lab record");
  SimulationRun run;
  run.reference = lab_reference(rec, spec.column);
  run.reference_summary = summarize(run.reference);
  run.record.dt_s = 1.0 / rec.fs_hz;
  run.record.acceleration_m_s2 = run.reference.acceleration_m_s2;
  run.record.source = rec.file + " (channel " + spec.column + ")";
  run.record.format = "lab";
  if (sink)
    check_stream_budget(run.reference.size(), params.n_tables(), options.sample_rate_hz, output.log_decimation);
  else
    check_run_budget(run.reference.size(), params.n_tables(), options.sample_rate_hz, true);
  const TableParams& t = params.tables[0];
  check_table_limits(run.reference_summary, t.stroke_m, velocity_limit(params));
  const std::unique_ptr<Simulator> sim =
      stable_simulator(params, options, make_compensator(config, params, options.sample_rate_hz));
  MetricsAccumulator metrics(output.band_lo_hz, output.band_hi_hz);
  TimeHistorySink keep(&run.log);
  TeeSink all({&metrics, sink ? sink : static_cast<RunSink*>(&keep)});
  run.report = sim->run(std::span<const Reference>(&run.reference, 1), all);
  run.metrics = metrics.metrics();
  if (const Compensator* c = sim->compensator()) run.estimates = c->estimates();
  return run;
}

bool lab_record(const Config& config) { return config.record_spec().format == "lab"; }
}  // namespace

SimulationRun run_simulation(const Config& config, RunSink* sink) {
  if (lab_record(config)) return run_lab_simulation(config, sink);
  return run_simulation(config, make_compensator(config, config.model(), config.simulation_options().sample_rate_hz),
                        sink);
}

namespace {
SimulationRun run_simulation(const Config& config, std::unique_ptr<Compensator> compensator, RunSink* sink,
                             ReferenceCache* cache, const GroundMotion* given = nullptr, bool displacement_delay = true);
}  // namespace

SimulationRun run_simulation(const Config& config, std::unique_ptr<Compensator> compensator, RunSink* sink) {
  return run_simulation(config, std::move(compensator), sink, nullptr);
}

SimulationRun run_simulation(const Config& config, const GroundMotion& record, std::unique_ptr<Compensator> compensator,
                             RunSink* sink) {
  return run_simulation(config, std::move(compensator), sink, nullptr, &record);
}

SimulationRun run_simulation(const Config& config, RunSink& sink, ReferenceCache& cache, bool displacement_delay) {
  if (!config.drive_file().empty())
    throw std::invalid_argument("simulate.drive: a run with shared references takes no drive file");
  return run_simulation(config, make_compensator(config, config.model(), config.simulation_options().sample_rate_hz),
                        &sink, &cache, nullptr, displacement_delay);
}

std::shared_ptr<const ReferenceCache::Entry> ReferenceCache::get(const RecordSpec& spec,
                                                                 const MotionProcessing& processing, double fs,
                                                                 double stroke_m, double max_velocity_m_s) {
  char numbers[160];
  std::snprintf(numbers, sizeof numbers, "|%.17g|%.17g|%.17g|%.17g|%.17g|%d|%.17g", spec.dt_s,
                processing.amplitude_scale, processing.time_scale, processing.taper_s, processing.pad_s,
                processing.baseline_correction ? 1 : 0, fs);
  const std::string key = spec.path.string() + "|" + spec.format + "|" + spec.unit + "|" +
                          (spec.unit_from_user ? "1" : "0") + "|" + spec.column + numbers;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (const auto it = entries_.find(key); it != entries_.end()) return it->second;
  auto e = std::make_shared<Entry>();
  e->record = load_record(spec);
  check_record_step(e->record, processing);
  check_table_limits_early(e->record, processing, stroke_m, max_velocity_m_s);
  e->reference = prepare_reference(e->record, processing, fs);
  e->summary = summarize(e->reference);
  entries_.emplace(key, e);
  return e;
}

namespace {
SimulationRun run_simulation(const Config& config, std::unique_ptr<Compensator> compensator, RunSink* sink,
                             ReferenceCache* cache, const GroundMotion* given, bool displacement_delay) {
  const ModelParams params = config.model();
  const std::optional<Config::PlantChange> change = config.plant_change();
  const SimulationOptions options = config.simulation_options();
  const MotionProcessing processing = config.motion_processing();
  const Config::OutputOptions output = config.simulation_output();
  const std::filesystem::path drive_file = config.drive_file();
  SimulationRun run;
  std::shared_ptr<const ReferenceCache::Entry> shared;
  const double stroke_m = params.tables[0].stroke_m, max_velocity = velocity_limit(params);
  if (given) {
    run.record = *given;
    check_record_step(run.record, processing);
  } else if (cache) {
    shared = cache->get(config.record_spec(), processing, options.sample_rate_hz, stroke_m, max_velocity);
    run.record = shared->record;
  } else {
    run.record = load_record(config.record_spec());
    check_record_step(run.record, processing);
  }
  const std::size_t samples = reference_samples(run.record, processing, options.sample_rate_hz);
  // Budgets before anything is allocated or built.
  if (sink)
    check_stream_budget(samples, params.n_tables(), options.sample_rate_hz, output.log_decimation);
  else
    check_run_budget(samples, params.n_tables(), options.sample_rate_hz, true);
  // Then the table's limits, before the references are made. (A drive file is the loop's
  // input and is checked itself; the record is the target.)
  if (!shared && drive_file.empty()) check_table_limits_early(run.record, processing, stroke_m, max_velocity);
  const TableParams& t = params.tables[0];
  const std::unique_ptr<Simulator> simulator = stable_simulator(params, options, std::move(compensator));
  Simulator& sim = *simulator;  // an unstable loop is refused, as `freq` refuses it
  if (change) sim.change_plant_at(change->at_s, change->after);
  MetricsAccumulator metrics(output.band_lo_hz, output.band_hi_hz);
  metrics.set_displacement_delay(displacement_delay);
  if (!drive_file.empty()) {
    // The loop is fed the drive; the record's references are the target.
    run.reference = prepare_reference(run.record, processing, options.sample_rate_hz);
    run.reference_summary = summarize(run.reference);
    const std::vector<Reference> drive = iterate::load_drive_file(drive_file, params.n_tables(), options.sample_rate_hz);
    if (drive[0].size() != run.reference.size())
      throw std::invalid_argument("simulate.drive: " + drive_file.string() + " has " + std::to_string(drive[0].size()) +
                                  " samples, the record's references " + std::to_string(run.reference.size()) +
                                  " (the drive of another record or processing?)");
    for (std::size_t i = 0; i < drive.size(); ++i) {
      try {
        check_table_limits(drive[i], t.stroke_m, velocity_limit(params));
      } catch (const LimitError& e) {
        throw LimitError("simulate.drive: table " + std::to_string(i + 1) + "'s drive: " + e.what());
      }
    }
    TimeHistorySink keep(&run.log);
    TeeSink all({&metrics, sink ? sink : static_cast<RunSink*>(&keep)});
    RetargetSink retarget(std::span<const Reference>(&run.reference, 1), all);
    run.report = sim.run(drive, retarget);
  } else if (shared) {
    run.reference_summary = shared->summary;
    check_table_limits(run.reference_summary, t.stroke_m, velocity_limit(params));
    TeeSink all({&metrics, sink});
    run.report = sim.run(std::span<const Reference>(&shared->reference, 1), all);
  } else if (sink) {
    ReferenceStream stream(run.record, processing, options.sample_rate_hz);
    run.reference_summary = stream.summary();
    check_table_limits(run.reference_summary, t.stroke_m, velocity_limit(params));
    TeeSink all({&metrics, sink});
    ReferenceSource* source = &stream;
    run.report = sim.run(std::span<ReferenceSource* const>(&source, 1), all);
  } else {
    run.reference = prepare_reference(run.record, processing, options.sample_rate_hz);
    run.reference_summary = summarize(run.reference);
    check_table_limits(run.reference_summary, t.stroke_m, velocity_limit(params));
    TimeHistorySink keep(&run.log);
    TeeSink all({&metrics, &keep});
    run.report = sim.run(std::span<const Reference>(&run.reference, 1), all);
  }
  run.metrics = metrics.metrics();
  if (const Compensator* c = sim.compensator()) run.estimates = c->estimates();
  return run;
}
}  // namespace

void check_stream_budget(std::size_t samples, int n_tables, double sample_rate_hz, int log_decimation) {
  const double work = static_cast<double>(samples) * static_cast<double>(n_tables);
  const double rows = std::ceil(static_cast<double>(samples) / static_cast<double>(std::max(1, log_decimation)));
  const double csv = rows * 15.0 * (1.0 + kChannelsPerTable * static_cast<double>(n_tables));
  char buf[320];
  if (work > kRunWorkBudget) {
    std::snprintf(buf, sizeof buf,
                  "simulate: the run would take %.4g ticks on %d tables (%.4g s at %g Hz), more than the budget of "
                  "%.3g table-ticks (about 20 minutes); shorten the record, its padding or simulate.time_scale",
                  static_cast<double>(samples), n_tables, static_cast<double>(samples) / sample_rate_hz, sample_rate_hz,
                  kRunWorkBudget);
    throw std::invalid_argument(buf);
  }
  if (csv > kCsvBudgetBytes) {
    std::snprintf(buf, sizeof buf,
                  "simulate: time_history.csv would take about %.3g GiB (%.4g rows of %d values), more than the budget "
                  "of %.3g GiB; raise simulate.log_decimation (now %d) or shorten the record",
                  csv / 1073741824.0, rows, 1 + kChannelsPerTable * n_tables, kCsvBudgetBytes / 1073741824.0,
                  log_decimation);
    throw std::invalid_argument(buf);
  }
}

MeasuredFrf measure_frf(const ModelParams& model, const SimulationOptions& options,
                        std::unique_ptr<Compensator> compensator, const FrfMeasurementOptions& how) {
  const int N = model.n_tables();
  if (how.input_table < 0 || how.input_table >= N)
    throw std::invalid_argument("measure_frf: input table " + std::to_string(how.input_table + 1) + " of " +
                                std::to_string(N));
  const double fs = options.sample_rate_hz;
  const auto n = static_cast<std::size_t>(fs * how.duration_s);
  const auto skip = static_cast<std::size_t>(fs * how.discard_s);
  if (n < skip + how.segment_length)
    throw std::invalid_argument("measure_frf: " + std::to_string(how.duration_s) + " s leave less than one segment");
  Reference excited;
  excited.fs_hz = fs;
  excited.acceleration_m_s2 = band_limited_noise(n, fs, how.f_lo_hz, how.f_hi_hz, how.seed);
  for (double& a : excited.acceleration_m_s2) a *= how.rms_m_s2;
  integrate_periodic(excited.acceleration_m_s2, fs, &excited.velocity_m_s, &excited.displacement_m);
  const Reference rest = integrate_reference(std::vector<double>(n, 0.0), fs);
  std::vector<Reference> refs(static_cast<std::size_t>(N), rest);
  refs[static_cast<std::size_t>(how.input_table)] = excited;
  Simulator sim(model, options, std::move(compensator));
  TimeHistory log;
  MeasuredFrf out;
  out.report = sim.run(refs, &log);
  if (out.report.status == RunStatus::kDiverged || out.report.status == RunStatus::kInterlock) return out;
  const std::vector<double> u(excited.acceleration_m_s2.begin() + static_cast<std::ptrdiff_t>(skip),
                              excited.acceleration_m_s2.end());
  for (int i = 0; i < N; ++i) {
    const std::vector<double> y = log.channel(channel_name(i, Channel::kAcceleration));
    out.outputs.push_back(h1_estimate(u, std::vector<double>(y.begin() + static_cast<std::ptrdiff_t>(skip), y.end()),
                                      fs, how.segment_length));
  }
  return out;
}

}  // namespace shakearray
