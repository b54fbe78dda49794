#include "shakearray/experiments/runs/iterate_report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/iterate/drive_file.hpp"

namespace shakearray {

namespace fs = std::filesystem;

double table_sync_percent(const RunMetrics& m, int table) {
  double worst = 0.0;
  for (const SyncMetrics& s : m.sync)
    if (s.table_a == table || s.table_b == table) worst = std::max(worst, s.acceleration_percent);
  return worst;
}

namespace {

std::string pct(double v) { return format_number(v, "%.2f"); }

void append_exact(std::string& out, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

std::string mode_name(const IterateRun& run) { return run.settings.diagonal() ? "diagonal" : "full"; }

void write_iterations_csv(const fs::path& path, const IterateRun& run) {
  std::string text =
      "iteration,table,nrms_error_pct,peak_error_pct,delay_ms,sync_error_pct,peak_drive,fas_error_pct,"
      "displacement_nrms_pct,measured_band_nrms_pct,status\n";
  char buf[320];
  for (const iterate::IterationStep& s : run.result.steps) {
    if (s.metrics.tables.empty()) {  // a run refused before it ran (a drive beyond the table's limits)
      for (int i = 0; i < run.matrix.n(); ++i) {
        std::snprintf(buf, sizeof buf, "%d,%d,nan,nan,nan,nan,nan,nan,nan,nan,failed\n", s.iteration, i + 1);
        text += buf;
      }
      continue;
    }
    const std::size_t N = s.metrics.tables.size();
    for (std::size_t i = 0; i < N; ++i) {
      const TableMetrics& t = s.metrics.tables[i];
      std::snprintf(buf, sizeof buf, "%d,%zu,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%s\n", s.iteration, i + 1,
                    t.acceleration.nrms_error_percent, t.acceleration.normalized_peak_error_percent,
                    t.acceleration.time_delay_ms, table_sync_percent(s.metrics, static_cast<int>(i)), t.peak_drive,
                    t.fas_error_percent, t.displacement.nrms_error_percent,
                    i < s.measured_nrms_pct.size() ? s.measured_nrms_pct[i] : NAN, s.problem.empty() ? "ok" : "failed");
      text += buf;
    }
  }
  write_text(path, text);
}

// The bins of the matrix within the identification noise's band (above it nothing was excited).
std::size_t excited_bins(const IterateRun& run) {
  std::size_t top = 0;
  while (top < run.matrix.f_hz.size() && run.matrix.f_hz[top] <= run.settings.identification_hi_hz) ++top;
  return top;
}

void write_matrix_csv(const fs::path& path, const iterate::TransferMatrix& m, std::size_t top) {
  const int N = m.n();
  std::string text = "f_hz";
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      const std::string p = "H" + std::to_string(i + 1) + std::to_string(j + 1);
      text += "," + p + "_re," + p + "_im";
    }
  for (int i = 0; i < N; ++i) text += ",coherence" + std::to_string(i + 1);
  text += "\n";
  char buf[40];
  for (std::size_t k = 1; k < top; ++k) {
    std::snprintf(buf, sizeof buf, "%.7g", m.f_hz[k]);
    text += buf;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        const std::complex<double> h = m.h[k](i, j);
        std::snprintf(buf, sizeof buf, ",%.9e,%.9e", h.real(), h.imag());
        text += buf;
      }
    for (int i = 0; i < N; ++i) {
      std::snprintf(buf, sizeof buf, ",%.6f", m.coherence[k](i));
      text += buf;
    }
    text += "\n";
  }
  write_text(path, text);
}

}  // namespace

void write_drive_csv(const fs::path& path, const iterate::Drive& drive, double fs_hz) {
  const std::vector<std::string> cols = iterate::drive_columns(static_cast<int>(drive.a.size()));
  std::string text = "t_s";
  for (const std::string& c : cols) text += "," + c;
  text += "\n";
  const std::size_t n = drive.a.empty() ? 0 : drive.a[0].size();
  char buf[40];
  for (std::size_t k = 0; k < n; ++k) {
    std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(k) / fs_hz);
    text += buf;
    for (std::size_t i = 0; i < drive.a.size(); ++i)
      for (const auto* x : {&drive.a[i], &drive.v[i], &drive.d[i]}) {
        text += ',';
        append_exact(text, (*x)[k]);
      }
    text += '\n';
  }
  write_text(path, text);
}

nlohmann::json iterate_json(const IterateRun& run) {
  nlohmann::json j;
  const iterate::IterateOptions& s = run.settings;
  j["mode"] = mode_name(run);
  j["beta"] = s.beta;
  j["band_hz"] = {s.band_lo_hz, s.band_hi_hz};
  j["identification"] = {{"level", s.identification_level},  {"rms_m_s2", run.identification_rms_m_s2},
                         {"duration_s", s.identification_s}, {"segments", run.matrix.segments},
                         {"sensor_noise", s.sensor_noise},   {"status", to_string(run.identification_report.status)}};
  j["conditioning"] = {{"worst", run.conditioning.worst},
                       {"at_hz", run.conditioning.at_hz},
                       {"truncated_bins", run.conditioning.truncated_bins},
                       {"band_bins", run.conditioning.band_bins}};
  j["target_rms_m_s2"] = run.target_rms_m_s2;
  if (!run.failure.empty()) {
    j["stopped"] = "matrix_refused";
    j["message"] = run.failure;
    return j;
  }
  j["stopped"] = iterate::to_string(run.result.stop);
  j["message"] = run.result.message;
  j["best_iteration"] = run.result.best_iteration;
  nlohmann::json runs = nlohmann::json::array();
  for (const iterate::IterationStep& st : run.result.steps) {
    nlohmann::json r;
    r["iteration"] = st.iteration;
    r["status"] = st.problem.empty() ? "ok" : "failed";
    if (!st.problem.empty()) r["problem"] = st.problem;
    r["measured_band_nrms_pct"] = st.measured_nrms_pct;
    std::vector<double> j2;
    for (const TableMetrics& t : st.metrics.tables) j2.push_back(t.acceleration.nrms_error_percent);
    r["nrms_error_pct"] = j2;
    runs.push_back(r);
  }
  j["runs"] = runs;
  if (run.noisy_replay) {
    std::vector<double> j2;
    for (const TableMetrics& t : run.noisy_replay->tables) j2.push_back(t.acceleration.nrms_error_percent);
    j["noisy_replay_nrms_error_pct"] = j2;
  }
  if (run.online) {
    nlohmann::json passes = nlohmann::json::array();
    for (std::size_t p = 0; p < run.online->passes.size(); ++p) {
      std::vector<double> j2;
      for (const TableMetrics& t : run.online->passes[p].tables) j2.push_back(t.acceleration.nrms_error_percent);
      passes.push_back({{"pass", p + 1}, {"status", to_string(run.online->reports[p].status)}, {"nrms_error_pct", j2}});
    }
    j["online"] = {{"compensator", run.online->compensator}, {"passes", passes}};
  }
  return j;
}

void write_iterate_outputs(const IterateRun& run, const fs::path& dir, bool plots) {
  write_text(dir / "iterate.json", iterate_json(run).dump(2) + "\n");
  if (!run.matrix.h.empty()) write_matrix_csv(dir / "matrix.csv", run.matrix, excited_bins(run));
  const int N = run.matrix.n();
  const int shown = std::min(N, kMaxFigureTables);
  std::string md = "# Drive iteration\n\n";
  const iterate::IterateOptions& s = run.settings;
  md += "Mode **" + mode_name(run) + "** (" +
        (s.diagonal() ? std::string("each table on its own H_ii, the classic per-table iteration")
                    : std::string("the full N x N matrix, its off-diagonal interaction included")) +
        "), beta = " + format_number(s.beta, "%g") + ", band " + format_number(s.band_lo_hz, "%g") + "-" +
        format_number(s.band_hi_hz, "%g") + " Hz, Tikhonov " + format_number(s.regularization, "%g") +
        ", coherence threshold " + format_number(s.coherence_min, "%g") + ".\n\n";
  md += "The matrix was measured from a noise run of " + format_number(s.identification_s, "%g") +
        " s, every table driven by its own seeded noise (" + format_number(s.identification_lo_hz, "%g") + "-" +
        format_number(s.identification_hi_hz, "%g") + " Hz) at " + format_number(run.identification_rms_m_s2, "%.3g") +
        " m/s^2 RMS (" + format_number(s.identification_level, "%g") + " x the target's " +
        format_number(run.target_rms_m_s2, "%.3g") + " m/s^2), sensor noise " + (s.sensor_noise ? "on" : "off") + ", " +
        std::to_string(run.matrix.segments) + " Welch segments of " + format_number(s.segment_s, "%g") +
        " s. Worst condition number in the band: " + format_number(run.conditioning.worst, "%.3g") + " at " +
        format_number(run.conditioning.at_hz, "%.3g") + " Hz; " + std::to_string(run.conditioning.truncated_bins) +
        " of " + std::to_string(run.conditioning.band_bins) + " band bins below the coherence threshold.\n\n";
  if (!run.failure.empty()) {
    md += "**Refused:** " + run.failure + "\n";
    write_text(dir / "report.md", md);
    return;
  }
  write_iterations_csv(dir / "iterations.csv", run);
  md += "**Stopped:** " + run.result.message + "." +
        (run.result.best_iteration >= 0
             ? " The drive in `drive.csv` is run " + std::to_string(run.result.best_iteration) + "'s."
             : std::string()) +
        "\n\n";
  md +=
      "J2 is the NRMS acceleration error of the true table motion against the target (the record's reference), "
      "J3 the peak error, J1 the delay; *measured* is the in-band error of the sensor signal, the one the iteration "
      "decides on.\n\n| run |";
  for (int i = 0; i < shown; ++i) md += " J2 table " + std::to_string(i + 1) + " [%] |";
  md += " worst J3 [%] | sync [%] | peak drive (limit " + format_number(run.drive_limit, "%g") +
        ") | measured worst [%] |\n|---|";
  for (int i = 0; i < shown; ++i) md += "---|";
  md += "---|---|---|---|\n";
  for (const iterate::IterationStep& st : run.result.steps) {
    md += "| " + std::to_string(st.iteration) + (st.iteration == run.result.best_iteration ? " (best)" : "") + " |";
    double j3 = 0.0, sync = 0.0, drive = 0.0;
    for (std::size_t i = 0; i < st.metrics.tables.size(); ++i) {
      const TableMetrics& t = st.metrics.tables[i];
      if (static_cast<int>(i) < shown) md += " " + pct(t.acceleration.nrms_error_percent) + " |";
      j3 = std::max(j3, t.acceleration.normalized_peak_error_percent);
      sync = std::max(sync, table_sync_percent(st.metrics, static_cast<int>(i)));
      drive = std::max(drive, t.peak_drive);
    }
    if (st.metrics.tables.empty())
      for (int i = 0; i < shown; ++i) md += " - |";
    md += " " + pct(j3) + " | " + pct(sync) + " | " + format_number(drive, "%.3f") + " | " +
          (st.problem.empty() ? pct(st.worst_measured_nrms_pct) : "failed: " + st.problem) + " |\n";
  }
  if (run.noisy_replay) {
    md +=
        "\nThe test runs above have no sensor noise (simulate.sensor_noise = false, as every other run of "
        "ShakeArray's); the best drive played again with it: J2";
    for (std::size_t i = 0; i < run.noisy_replay->tables.size() && static_cast<int>(i) < shown; ++i)
      md += (i ? ", " : " ") + pct(run.noisy_replay->tables[i].acceleration.nrms_error_percent) + " %";
    md += " (the table's own response to the noise fed back through TVC adds to the error; no drive removes it).\n";
  }
  if (run.online) {
    md += "\n**Online inverse** (`" + run.online->compensator +
          "` with its defaults, in place of the configured compensator, adapted during each run of the record; "
          "each pass starts from the weights the last one left):\n\n| pass |";
    for (int i = 0; i < shown; ++i) md += " J2 table " + std::to_string(i + 1) + " [%] |";
    md += " status |\n|---|";
    for (int i = 0; i < shown; ++i) md += "---|";
    md += "---|\n";
    for (std::size_t p = 0; p < run.online->passes.size(); ++p) {
      md += "| " + std::to_string(p + 1) + " |";
      for (std::size_t i = 0; i < run.online->passes[p].tables.size() && static_cast<int>(i) < shown; ++i)
        md += " " + pct(run.online->passes[p].tables[i].acceleration.nrms_error_percent) + " |";
      md += " " + std::string(to_string(run.online->reports[p].status)) + " |\n";
    }
  }
  if (plots) {
    // Error against iteration.
    std::vector<std::string> names{"iteration"};
    std::vector<std::vector<double>> cols(1);
    for (const auto& st : run.result.steps)
      if (st.problem.empty()) cols[0].push_back(st.iteration);
    for (int i = 0; i < shown; ++i) {
      names.push_back("j2_table" + std::to_string(i + 1));
      names.push_back("measured_table" + std::to_string(i + 1));
      cols.emplace_back();
      cols.emplace_back();
      for (const auto& st : run.result.steps) {
        if (!st.problem.empty()) continue;
        cols[cols.size() - 2].push_back(st.metrics.tables[static_cast<std::size_t>(i)].acceleration.nrms_error_percent);
        cols.back().push_back(st.measured_nrms_pct[static_cast<std::size_t>(i)]);
      }
    }
    write_real_csv(dir / "fig_iterate_error.csv", names, cols);
    LineFigure err;
    err.csv = dir / "fig_iterate_error.csv";
    err.png = dir / "fig_iterate_error.png";
    err.x_column = "iteration";
    err.x_label = "run (0: the loop as it is)";
    err.title = "Tracking error against iteration (" + mode_name(run) + " matrix)";
    err.log_y = true;
    for (int i = 0; i < shown; ++i) {
      err.series.push_back(
          {0, "j2_table" + std::to_string(i + 1), "J2 table " + std::to_string(i + 1) + " (true motion)"});
      err.series.push_back(
          {0, "measured_table" + std::to_string(i + 1), "measured, in band, table " + std::to_string(i + 1)});
    }
    err.panel_labels = {"NRMS error [%]"};
    draw_lines(err);
    // Drive and response per run, table 1, the first 20 s.
    if (!run.traces.empty()) {
      const IterationTrace& t0 = run.traces.front();
      std::vector<std::string> tn{"t_s", "target"};
      std::vector<std::vector<double>> tc(2);
      const std::size_t dec = static_cast<std::size_t>(std::llround(t0.dt_s * run.fs_hz));
      for (std::size_t k = 0; k < t0.drive[0].size(); ++k) {
        tc[0].push_back(static_cast<double>(k) * t0.dt_s);
        tc[1].push_back(run.target.acceleration_m_s2[std::min(k * dec, run.target.size() - 1)]);
      }
      LineFigure runs;
      runs.csv = dir / "fig_iterate_runs.csv";
      runs.png = dir / "fig_iterate_runs.png";
      runs.x_column = "t_s";
      runs.x_label = "time [s]";
      runs.title = "Table 1: drive and response per run";
      runs.x_max = std::min(20.0, tc[0].back());
      runs.x_min = 0.0;
      runs.series.push_back({0, "target", "target"});
      for (const IterationTrace& t : run.traces) {
        if (t.acceleration.empty()) continue;
        const std::string k = std::to_string(t.iteration);
        tn.push_back("acc_run" + k);
        tc.push_back(t.acceleration[0]);
        tn.push_back("err_run" + k);
        tc.emplace_back(t.acceleration[0].size());
        for (std::size_t m = 0; m < tc.back().size(); ++m) tc.back()[m] = tc[1][m] - t.acceleration[0][m];
        tn.push_back("drive_run" + k);
        tc.push_back(t.drive[0]);
        for (std::size_t m = 0; m < std::min(tc.back().size(), tc[1].size()); ++m) tc.back()[m] -= tc[1][m];
        runs.series.push_back({0, "acc_run" + k, "run " + k});
        runs.series.push_back({1, "err_run" + k, "run " + k});
        if (t.iteration > 0) runs.series.push_back({2, "drive_run" + k, "run " + k});
      }
      std::size_t rows = tc[0].size();  // a run that stopped early is shorter
      for (const auto& c : tc) rows = std::min(rows, c.size());
      for (auto& c : tc) c.resize(rows);
      runs.panel_labels = {"acceleration [m/s^2]", "target - achieved [m/s^2]", "drive - target [m/s^2]"};
      write_real_csv(runs.csv, tn, tc);
      draw_lines(runs);
    }
    // The matrix.
    LineFigure mag;
    mag.csv = dir / "fig_iterate_matrix.csv";
    mag.png = dir / "fig_iterate_matrix.png";
    mag.x_column = "f_hz";
    mag.x_label = "frequency [Hz]";
    mag.title = "Measured transfer matrix, drive to measured acceleration";
    mag.log_x = true;
    mag.x_min = std::max(0.1, s.identification_lo_hz);
    mag.x_max = s.identification_hi_hz;
    std::vector<std::string> mn{"f_hz"};
    std::vector<std::vector<double>> mc(1);
    const std::size_t top = excited_bins(run);
    for (std::size_t k = 1; k < top; ++k) mc[0].push_back(run.matrix.f_hz[k]);
    for (int i = 0; i < shown; ++i)
      for (int j = 0; j < shown; ++j) {
        const std::string p = "H" + std::to_string(i + 1) + std::to_string(j + 1);
        mn.push_back(p + "_db");
        mc.emplace_back();
        for (std::size_t k = 1; k < top; ++k) mc.back().push_back(db(run.matrix.h[k](i, j)));
        mag.series.push_back({0, p + "_db", "|" + p + "|"});
      }
    for (int i = 0; i < shown; ++i) {
      mn.push_back("coherence" + std::to_string(i + 1));
      mc.emplace_back();
      for (std::size_t k = 1; k < top; ++k) mc.back().push_back(run.matrix.coherence[k](i));
      mag.series.push_back({1, "coherence" + std::to_string(i + 1), "table " + std::to_string(i + 1)});
    }
    mag.panel_labels = {"magnitude [dB]", "multiple coherence"};
    write_real_csv(mag.csv, mn, mc);
    draw_lines(mag);
    md +=
        "\n![error against iteration](fig_iterate_error.png)\n\n![drive and response per run](fig_iterate_runs.png)\n\n"
        "![the measured matrix](fig_iterate_matrix.png)\n";
  }
  write_text(dir / "report.md", md);
}

}  // namespace shakearray
