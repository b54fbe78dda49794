#include "shakearray/experiments/runs/tune_report.hpp"

#include <cmath>
#include <numbers>

#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/output/output.hpp"

namespace shakearray {

namespace fs = std::filesystem;

namespace {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string num(double v, const char* fmt = "%.4g") {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return format_number(v, fmt);
}

bool enforced(const TuneRun& run, const std::string& name) {
  return run.records_in_search || (name != "peak_drive" && name != "stroke_fraction");
}

// A constraint of the frequency view, which an adaptive compensator is not in.
bool frequency_view_constraint(const std::string& name) {
  return name == "least_damping_ratio" || name == "bare_deviation_db" || name == "gain_margin_db" ||
         name == "phase_margin_deg";
}

std::string enforced_text(const TuneRun& run, const std::string& name) {
  if (run.compensator_outside_frequency_view && frequency_view_constraint(name))
    return "on TVC's loop alone: the compensator has no realization (adaptive), so the frequency view does not "
           "hold it";
  return enforced(run, name) ? "yes" : "no (the objective runs no records; checked here)";
}

nlohmann::json extremum_json(const FrfExtremum& e) {
  return e.found() ? nlohmann::json{{"db", number(e.db)}, {"f_hz", number(e.f_hz)}} : nlohmann::json(nullptr);
}

nlohmann::json measures_json(const TuneMeasures& m, const tune::TuneOptions& s) {
  nlohmann::json j;
  j["objective"] = number(m.objective);
  j["flat"] = {{"rms_db", number(m.flat.rms_db)},
               {"worst_db", number(m.flat.worst_db)},
               {"worst_f_hz", number(m.flat.worst_f_hz)},
               {"term", number(m.flat_term)}};
  j["interaction"] = {{"h11_deviation_db", number(m.interaction.h11_deviation_db)},
                      {"h11_deviation_f_hz", number(m.interaction.h11_deviation_f_hz)},
                      {"h12_peak_db", number(m.interaction.h12_peak_db)},
                      {"h12_peak_f_hz", number(m.interaction.h12_peak_f_hz)},
                      {"term", number(m.interaction_term)}};
  if (m.has_features) {
    nlohmann::json targets = nlohmann::json::array();
    for (std::size_t i = 0; i < s.match_features.size(); ++i)
      targets.push_back({{"feature", s.match_features[i]},
                         {"value_db", number(m.match_values[i])},
                         {"target_db", s.match_targets[i]}});
    j["match"] = {{"targets", targets},
                  {"term", number(m.match_term)},
                  {"h11_peak", extremum_json(m.features.h11_peak)},
                  {"h11_notch", extremum_json(m.features.h11_notch)},
                  {"h12_peak", extremum_json(m.features.h12_peak)},
                  {"h11_at_fp_db", number(m.features.h11_at_fp_db)},
                  {"h12_at_fp_db", number(m.features.h12_at_fp_db)}};
  }
  j["least_damping_ratio"] = number(m.damping.least_ratio);
  j["least_damped_pole_hz"] = number(std::abs(m.damping.pole) / (2.0 * std::numbers::pi));
  j["gain_margin_db"] = number(m.margins.gain_margin_db);
  j["gain_margin_f_hz"] = number(m.margins.gain_margin_f_hz);
  j["phase_margin_deg"] = number(m.margins.phase_margin_deg);
  j["phase_margin_f_hz"] = number(m.margins.phase_margin_f_hz);
  j["tracking_term"] = m.ran ? number(m.tracking_term) : nlohmann::json(nullptr);
  j["records"] = nlohmann::json::array();
  for (const TuneMeasures::RecordResult& r : m.records)
    j["records"].push_back({{"record", r.name},
                            {"j1_ms", number(r.j1_ms)},
                            {"j2_pct", number(r.j2_pct)},
                            {"j3_pct", number(r.j3_pct)},
                            {"peak_drive", number(r.peak_drive)},
                            {"stroke_fraction", number(r.stroke_fraction)}});
  if (!m.failure.empty()) j["failure"] = m.failure;
  return j;
}

}  // namespace

nlohmann::json tune_json(const TuneRun& run) {
  nlohmann::json j;
  j["algorithm"] = run.section.algorithm;
  if (run.section.algorithm.rfind("AUGLAG", 0) == 0) j["local_algorithm"] = run.section.local_algorithm;
  j["constraints_as"] = run.result.constrained ? "inequality constraints" : "penalty";
  j["evaluations"] = run.result.evaluations;
  j["objective_initial"] = number(run.initial.objective);
  j["objective_final"] = number(run.tuned.objective);
  j["stopped"] = run.result.stopped;
  j["feasible"] = run.ok();
  j["seconds"] = run.seconds;
  j["objectives"] = nlohmann::json::array();
  for (std::size_t i = 0; i < run.section.objectives.size(); ++i)
    j["objectives"].push_back({{"name", run.section.objectives[i]}, {"weight", run.section.weights[i]}});
  j["constraints"] = nlohmann::json::array();
  for (const tune::ConstraintValue& c : run.tuned_checked.constraints)
    j["constraints"].push_back({{"name", c.name},
                                {"value", number(c.value)},
                                {"limit", c.limit},
                                {"bound", c.upper ? "max" : "min"},
                                {"satisfied", c.satisfied()},
                                {"enforced", enforced(run, c.name)},
                                {"loop", run.compensator_outside_frequency_view && frequency_view_constraint(c.name)
                                             ? "tvc_without_compensator"
                                             : "configured"}});
  j["parameters"] = nlohmann::json::array();
  for (std::size_t i = 0; i < run.parameters.size(); ++i) {
    const TuneParameter& p = run.parameters[i];
    j["parameters"].push_back({{"name", p.name},
                               {"unit", p.unit},
                               {"initial", run.result.x_initial[i]},
                               {"final", run.result.x[i]},
                               {"lower", p.lower},
                               {"upper", p.upper},
                               {"log_scale", p.log_scale}});
  }
  j["trajectory"] = nlohmann::json::array();
  for (const tune::TrajectoryPoint& t : run.result.trajectory)
    j["trajectory"].push_back({{"evaluation", t.evaluation},
                               {"objective", number(t.objective)},
                               {"best", number(t.best)},
                               {"feasible", t.feasible}});
  j["initial"] = measures_json(run.initial, run.section);
  j["tuned"] = measures_json(run.tuned, run.section);
  j["validation"] = nlohmann::json::array();
  for (const TuneValidationCase& v : run.validation) {
    nlohmann::json c = {{"case", v.name},
                        {"kind", v.kind},
                        {"objective_initial", number(v.objective_initial)},
                        {"objective_tuned", number(v.objective_tuned)},
                        {"j2_initial_pct", number(v.j2_initial_pct)},
                        {"j2_tuned_pct", number(v.j2_tuned_pct)},
                        {"overfit", v.overfit}};
    if (!v.failure.empty()) c["failure"] = v.failure;
    j["validation"].push_back(c);
  }
  return j;
}

void write_tune_outputs(const TuneRun& run, const fs::path& dir, bool plots) {
  write_text(dir / "tune.json", tune_json(run).dump(2) + "\n");
  write_text(dir / "tuned.toml", run.tuned_toml);
  {
    std::vector<double> ev, obj, best;
    for (const tune::TrajectoryPoint& t : run.result.trajectory) {
      ev.push_back(t.evaluation);
      obj.push_back(t.objective);
      best.push_back(t.best);
    }
    write_real_csv(dir / "trajectory.csv", {"evaluation", "objective", "best"}, {ev, obj, best});
  }
  const tune::TuneOptions& s = run.section;
  std::string md = "# Tuning\n\n";
  std::string objective;
  for (std::size_t i = 0; i < s.objectives.size(); ++i)
    objective += (i ? " + " : "") + num(s.weights[i], "%g") + " " + s.objectives[i];
  md += "Objective **" + objective + "** (tune/loop_measures.hpp, experiments/runs/tune_run.hpp), band " +
        num(s.band_lo_hz, "%g") + "-" + num(s.band_hi_hz, "%g") + " Hz. NLopt **" + s.algorithm +
        (s.algorithm.rfind("AUGLAG", 0) == 0 ? " (" + s.local_algorithm + ")" : std::string()) + "**, constraints as " +
        (run.result.constrained ? "inequality constraints" : "a penalty (the algorithm takes none)") + ", " +
        std::to_string(run.result.evaluations) + " evaluations in " + num(run.seconds, "%.2f") +
        " s (the report's runs included); stopped: " + run.result.stopped + ".\n\n";
  md += run.ok() ? "The optimum satisfies every enforced constraint.\n\n"
                 : "**Infeasible:** no point evaluated satisfies every constraint; the one closest to feasible is "
                   "reported. Violated at it: ";
  if (!run.ok()) {
    std::string v;
    for (const tune::ConstraintValue& c : run.result.optimum.constraints)
      if (!c.satisfied())
        v += (v.empty() ? "" : ", ") + c.name + " = " + num(c.value) + " (limit " + (c.upper ? "<= " : ">= ") +
             num(c.limit) + ")";
    if (!run.result.optimum.failure.empty()) v += (v.empty() ? "" : "; ") + run.result.optimum.failure;
    md += v + ".\n\n";
  }
  md += "| parameter | unit | lower | upper | start | tuned |\n|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < run.parameters.size(); ++i) {
    const TuneParameter& p = run.parameters[i];
    md += "| " + p.name + (p.log_scale ? " (log)" : "") + " | " + p.unit + " | " + num(p.lower) + " | " + num(p.upper) +
          " | " + num(run.result.x_initial[i], "%.5g") + " | " + num(run.result.x[i], "%.5g") + " |\n";
  }
  const TuneMeasures &a = run.initial, &b = run.tuned;
  md += "\n| measure | start | tuned |\n|---|---|---|\n";
  md += "| objective | " + num(a.objective) + " | " + num(b.objective) + " |\n";
  md += "| bare \\|H11\\|, RMS deviation [dB] | " + num(a.flat.rms_db, "%.3f") + " | " + num(b.flat.rms_db, "%.3f") +
        " |\n";
  md += "| bare \\|H11\\|, worst deviation [dB] | " + num(a.flat.worst_db, "%.3f") + " | " +
        num(b.flat.worst_db, "%.3f") + " |\n";
  md += "| \\|H11\\| with the specimen, worst deviation from the bare table [dB] | " +
        num(a.interaction.h11_deviation_db, "%.2f") + " | " + num(b.interaction.h11_deviation_db, "%.2f") + " |\n";
  md += "| H12 peak on the band's grid (the interaction objective's, unrefined) [dB] | " +
        num(a.interaction.h12_peak_db, "%.2f") + " | " + num(b.interaction.h12_peak_db, "%.2f") + " |\n";
  for (std::size_t i = 0; a.has_features && b.has_features && i < s.match_features.size(); ++i)
    md += "| match: " + s.match_features[i] + " (target " + num(s.match_targets[i], "%g") + ") | " +
          num(a.match_values[i], "%.2f") + " | " + num(b.match_values[i], "%.2f") + " |\n";
  md += "| least damping ratio | " + num(a.damping.least_ratio, "%.3f") + " | " + num(b.damping.least_ratio, "%.3f") +
        " |\n";
  md += "| gain margin [dB] | " + num(a.margins.gain_margin_db, "%.2f") + " | " +
        num(b.margins.gain_margin_db, "%.2f") + " |\n";
  md += "| phase margin [deg] | " + num(a.margins.phase_margin_deg, "%.1f") + " | " +
        num(b.margins.phase_margin_deg, "%.1f") + " |\n";
  md += "| mean worst-table J2 on the training records [%] | " + num(a.mean_j2_pct(), "%.2f") + " | " +
        num(b.mean_j2_pct(), "%.2f") + " |\n";
  md +=
      "\nConstraints at the optimum:\n\n| constraint | value | limit | satisfied | enforced in the search |\n"
      "|---|---|---|---|---|\n";
  for (const tune::ConstraintValue& c : run.tuned_checked.constraints)
    md += "| " + c.name + " | " + num(c.value) + " | " + (c.upper ? "<= " : ">= ") + num(c.limit) + " | " +
          (c.satisfied() ? "yes" : "**no**") + " | " +
          enforced_text(run, c.name) + " |\n";
  md +=
      "\n## Validation\n\nThe start and the tuned design on the training setup and on cases held out of the "
      "tuning: a held-out record replaces the training records, a held-out specimen changes the specimen. "
      "*Overfit* marks a case that got worse while the training objective improved.\n\n"
      "| case | objective start | objective tuned | J2 start [%] | J2 tuned [%] | |\n|---|---|---|---|---|---|\n";
  for (const TuneValidationCase& v : run.validation)
    md += "| " + v.name + " | " + num(v.objective_initial) + " | " + num(v.objective_tuned) + " | " +
          num(v.j2_initial_pct, "%.2f") + " | " + num(v.j2_tuned_pct, "%.2f") + " | " +
          (v.overfit ? "**overfit**" : "") + (v.failure.empty() ? "" : " " + v.failure) + " |\n";
  if (plots) {
    LineFigure conv;
    conv.csv = dir / "trajectory.csv";
    conv.png = dir / "fig_tune_convergence.png";
    conv.x_column = "evaluation";
    conv.x_label = "evaluation";
    conv.title = "Convergence: objective against evaluation (" + s.algorithm + ")";
    conv.series = {{0, "objective", "evaluated"}, {0, "best", "best feasible so far"}};
    conv.panel_labels = {"objective"};
    draw_lines(conv);
    const TuneCurves& c = run.curves;
    write_complex_csv(dir / "fig_tune_bode.csv", c.f_hz,
                      {{"bare_start", c.bare_initial},
                       {"bare_tuned", c.bare_tuned},
                       {"h11_start", c.h11_initial},
                       {"h11_tuned", c.h11_tuned},
                       {"h12_start", c.h12_initial},
                       {"h12_tuned", c.h12_tuned}});
    BodeFigure h11 = paper_bode(dir / "fig_tune_bode.csv", dir / "fig_tune_h11.png",
                                "H11 before and after tuning: bare table and with the specimen", true, -60.0);
    h11.curves = {{"bare_start", "bare, start"},
                  {"bare_tuned", "bare, tuned"},
                  {"h11_start", "with specimen, start"},
                  {"h11_tuned", "with specimen, tuned"}};
    draw_bode(h11);
    BodeFigure h12 = paper_bode(dir / "fig_tune_bode.csv", dir / "fig_tune_h12.png",
                                "H12 before and after tuning (with the specimen)", false, -60.0);
    h12.curves = {{"h12_start", "start"}, {"h12_tuned", "tuned"}};
    draw_bode(h12);
    md +=
        "\n## "
        "Figures\n\n![convergence](fig_tune_convergence.png)\n\n![H11](fig_tune_h11.png)\n\n![H12](fig_tune_h12.png)\n";
    if (!c.error_initial.empty()) {
      write_real_csv(dir / "fig_tune_tracking.csv", {"t_s", "error_start", "error_tuned"},
                     {c.t_s, c.error_initial, c.error_tuned});
      LineFigure tr;
      tr.csv = dir / "fig_tune_tracking.csv";
      tr.png = dir / "fig_tune_tracking.png";
      tr.x_column = "t_s";
      tr.x_label = "time [s]";
      tr.title = "Table 1 acceleration error on the first training record, before and after tuning";
      tr.series = {{0, "error_start", "start"}, {1, "error_tuned", "tuned"}};
      tr.panel_labels = {"error [m/s^2]", "error [m/s^2]"};
      draw_lines(tr);
      md += "\n![tracking error](fig_tune_tracking.png)\n";
    }
  }
  write_text(dir / "report.md", md);
}

}  // namespace shakearray
