#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>
#include <vector>

#include "shakearray/experiments/cli/commands.hpp"
#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/output/mat_file.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace shakearray::app {

void draw_run_figures(const StagedOutput& out, const std::string& csv, int n_tables, const std::string& title) {
  LineFigure acc;
  acc.csv = out.file(csv);
  acc.png = out.file("acceleration.png");
  acc.x_column = "t_s";
  acc.x_label = "time [s]";
  acc.title = title + ": table acceleration, reference and achieved";
  for (int i = 0; i < n_tables; ++i) {
    const std::string t = "table" + std::to_string(i + 1);
    acc.series.push_back({i, t + ".reference_acceleration_m_s2", "reference"});
    acc.series.push_back({i, t + ".acceleration_m_s2", t + " achieved"});
    acc.panel_labels.push_back(t + " [m/s^2]");
  }
  draw_lines(acc);
  LineFigure disp = acc;
  disp.png = out.file("displacement.png");
  disp.title = title + ": table displacement, reference and achieved";
  disp.series.clear();
  disp.panel_labels.clear();
  for (int i = 0; i < n_tables; ++i) {
    const std::string t = "table" + std::to_string(i + 1);
    disp.series.push_back({i, t + ".reference_displacement_m", "reference"});
    disp.series.push_back({i, t + ".displacement_m", t + " achieved"});
    disp.panel_labels.push_back(t + " [m]");
  }
  draw_lines(disp);
}

int run_simulate(const CommandLine& cl) {
  const Config config = load_config(cl);
  const Config::OutputOptions output = config.simulation_output();
  // A run that diverges or trips the interlock writes DIR.failed, never over DIR (an
  // earlier good result stays).
  const std::filesystem::path failed = failed_target(cl.out);
  check_output_target(cl.out);
  check_output_target(failed);
  // The rows go to the CSV and to the figures' data as the run goes: nothing of the run
  // is held in memory, however long.
  StagedOutput out(cl.out);
  // Written as it goes, handed to the system every second of simulated time with a
  // progress file saying where the data ends: a killed run keeps its data in
  // DIR.interrupted-PID (output.hpp).
  CsvHistorySink csv(out.file("time_history.csv"), output.log_decimation, out.file(kProgressFile));
  std::vector<std::string> plotted;
  const int N = config.model().n_tables(), shown = std::min(N, kMaxFigureTables);
  for (int i = 0; i < shown; ++i)
    for (Channel c : {Channel::kReferenceAcceleration, Channel::kAcceleration, Channel::kReferenceDisplacement,
                      Channel::kDisplacement})
      plotted.push_back(channel_name(i, c));
  FigureDataSink figure_data(out.file("figure_data.csv"), plotted);
  std::vector<RunSink*> sinks{&csv};
  if (cl.plots) sinks.push_back(&figure_data);
  // --format mat: simulate.mat, the time history as it comes, then the metrics and the
  // configuration (mat_file.hpp)
  std::optional<MatFile> mat;
  std::optional<MatHistorySink> mat_history;
  if (cl.mat) {
    mat.emplace(out.file("simulate.mat"));
    mat_history.emplace(*mat, output.log_decimation);
    sinks.push_back(&*mat_history);
  }
  TeeSink sink(sinks);
  const SimulationRun run = run_simulation(config, &sink);
  const bool stopped = run.report.status == RunStatus::kDiverged || run.report.status == RunStatus::kInterlock;
  const nlohmann::json metrics = metrics_json(run), resolved = resolved_config_json(config);
  write_text(out.file("metrics.json"), metrics.dump(2) + "\n");
  write_estimates_csv(out.file("estimates.csv"), run.estimates);
  write_text(out.file("config.json"), resolved.dump(2) + "\n");
  if (mat) {
    mat->json("metrics", metrics);
    mat->json("config", resolved);
    mat->close();
  }
  if (cl.plots) {
    draw_run_figures(out, "figure_data.csv", shown,
                     shown < N ? "simulate (tables 1-" + std::to_string(shown) + " of " + std::to_string(N) + ")"
                               : std::string("simulate"));
    remove_after_figures(out.file("figure_data.csv"));
  }
  if (stopped) out.retarget(failed);
  out.commit();
  if (stopped) {
    std::fprintf(stderr, "shakearray: error: simulation %s; the %zu samples up to then are in %s\n",
                 run.report.message.c_str(), run.report.samples, out.target().string().c_str());
    return 3;
  }
  for (const SafetyEvent& e : run.report.events) std::printf("simulate: %s\n", e.describe().c_str());
  const TableMetrics& m = run.metrics.tables[0];
  std::printf(
      "simulate: %s, %zu samples at %g Hz (%.2f s); table 1 acceleration NRMS error %.2f %%, delay %.2f ms -> %s\n",
      to_string(run.report.status), run.report.samples, run.reference_summary.fs_hz,
      static_cast<double>(run.report.samples) / run.reference_summary.fs_hz, m.acceleration.nrms_error_percent,
      m.acceleration.time_delay_ms, out.target().string().c_str());
  return 0;
}

}  // namespace shakearray::app
