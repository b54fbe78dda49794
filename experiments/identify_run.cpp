#include "shakearray/experiments/identify_run.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "shakearray/experiments/figures.hpp"
#include "shakearray/experiments/output.hpp"

namespace shakearray {
namespace {

using identify::FitParameter;

identify::FitCommon common_of(const Config::IdentifySection& s) {
  identify::FitCommon c;
  c.input = s.input;
  c.outputs = s.outputs;
  c.domain = identify::parse_domain(s.domain);
  c.hold = identify::parse_hold(s.hold);
  c.band_lo_hz = s.band_lo_hz;
  c.band_hi_hz = s.band_hi_hz;
  c.segment_s = s.segment_s;
  c.solver.max_iterations = s.max_iterations;
  return c;
}

std::string g(double v, int digits = 6) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

// A TOML value: a double with enough digits to read back the same.
std::string toml_number(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  std::string s = o.str();
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

const FitParameter* find_parameter(const identify::FitResult& f, const std::string& name) {
  for (const FitParameter& p : f.parameters)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace

IdentifyRun run_identify(const Config& config) {
  const Config::IdentifySection s = config.identify_section();
  IdentifyRun run;
  run.data.file = s.data;
  run.data.format = s.format;
  run.data.time_column = s.time_column;
  run.data.sample_rate_hz = s.sample_rate_hz;
  for (const Config::IdentifySection::Channel& c : s.channels) {
    identify::ChannelSpec ch;
    ch.name = c.name;
    ch.column = c.column;
    try {
      ch.role = identify::parse_role(c.role);
    } catch (const identify::LabDataError& e) {
      throw identify::LabDataError("identify.channels." + c.name + ".role: " + e.what());
    }
    ch.unit = c.unit;
    ch.scale = c.scale;
    run.data.channels.push_back(ch);
  }
  // Only the channels the fit uses are read (a record may hold many more).
  std::vector<std::string> used{s.input};
  used.insert(used.end(), s.outputs.begin(), s.outputs.end());
  std::vector<identify::ChannelSpec> needed;
  for (const std::string& name : used) {
    auto it = std::find_if(run.data.channels.begin(), run.data.channels.end(),
                           [&](const identify::ChannelSpec& c) { return c.name == name; });
    if (it == run.data.channels.end()) {
      std::string have;
      for (const auto& c : run.data.channels) have += (have.empty() ? "" : ", ") + c.name;
      throw identify::LabDataError("identify: channel '" + name + "' is used but not described in [identify.channels." +
                                   name + "] (described: " + (have.empty() ? "none" : have) + ")");
    }
    if (std::none_of(needed.begin(), needed.end(), [&](const auto& c) { return c.name == name; })) needed.push_back(*it);
  }
  run.data.channels = needed;
  // The kind is checked before the file is read, so that a typo costs nothing.
  if (s.kind != "hydraulic" && s.kind != "specimen_modal" && s.kind != "transfer")
    throw ConfigError("identify.kind '" + s.kind + "' is not one of hydraulic, specimen_modal, transfer");
  run.record = identify::read_lab_data(run.data);
  const identify::FitCommon common = common_of(s);
  if (s.kind == "hydraulic") {
    identify::HydraulicSpec h;
    h.common = common;
    h.start = config.model().tables.at(0);
    h.fit = s.fit;
    h.delay_start_s = s.delay_s;
    run.fit = identify::fit_hydraulic(run.record, h);
  } else if (s.kind == "specimen_modal") {
    identify::ModalSpec m;
    m.common = common;
    m.modes = s.modes;
    run.fit = identify::fit_modal(run.record, m);
  } else {
    identify::TransferSpec t;
    t.common = common;
    t.poles = s.poles;
    t.max_delay_s = s.max_delay_s;
    run.fit = identify::fit_transfer(run.record, t);
  }
  return run;
}

nlohmann::json fit_json(const IdentifyRun& run) {
  const identify::FitResult& f = run.fit;
  nlohmann::json j;
  j["kind"] = f.kind;
  j["domain"] = f.domain;
  j["hold"] = f.hold;
  j["converged"] = f.solve.converged;
  j["status"] = !f.solve.converged ? "not_converged" : f.warnings.empty() ? "ok" : "warnings";
  j["termination"] = f.solve.termination;
  j["iterations"] = f.solve.iterations;
  j["starts"] = f.solve.starts;
  j["started_from"] = f.started_from;
  j["residuals"] = f.solve.residuals;
  j["residual_variance"] = f.solve.residual_variance;
  j["rank_deficient"] = f.solve.rank_deficient;
  nlohmann::json params = nlohmann::json::array();
  for (const FitParameter& p : f.parameters) {
    nlohmann::json e = {{"name", p.name}, {"value", p.value}, {"unit", p.unit}, {"identifiable", p.identifiable}};
    e["std"] = std::isfinite(p.std) ? nlohmann::json(p.std) : nlohmann::json(nullptr);
    if (!p.note.empty()) e["note"] = p.note;
    params.push_back(e);
  }
  j["parameters"] = params;
  if (f.kind == "specimen_modal") {
    nlohmann::json modes = nlohmann::json::array();
    for (const identify::Mode& m : f.modes)
      modes.push_back({{"frequency_hz", m.frequency_hz},
                       {"damping_ratio", m.damping_ratio},
                       {"frequency_hz_std", m.frequency_hz_std},
                       {"damping_ratio_std", m.damping_ratio_std},
                       {"residues", m.residues},
                       {"identifiable", m.identifiable}});
    j["modes"] = modes;
  }
  if (f.transfer) {
    const identify::TransferSummary& t = *f.transfer;
    j["gain"] = t.gain;
    j["gain_std"] = t.gain_std;
    nlohmann::json poles = nlohmann::json::array();
    for (const auto& p : t.poles) poles.push_back({{"frequency_hz", p.frequency_hz}, {"damping_ratio", p.damping_ratio}});
    j["poles"] = poles;
    j["bandwidth_hz"] = t.bandwidth_hz;
    j["delay_s"] = t.delay_s;
    j["delay_s_std"] = t.delay_s_std;
  }
  nlohmann::json fp = nlohmann::json::object(), ffp = nlohmann::json::object(), white = nlohmann::json::object();
  for (const identify::OutputComparison& o : f.outputs) {
    fp[o.channel] = o.fit_percent;
    ffp[o.channel] = o.frf_fit_percent;
    white[o.channel] = {{"white", o.whiteness.white},
                        {"lags", o.whiteness.lags},
                        {"outside_99_percent_band", o.whiteness.outside},
                        {"band", o.whiteness.band},
                        {"worst", o.whiteness.worst}};
  }
  j["fit_percent"] = fp;
  j["frf_fit_percent"] = ffp;
  j["whiteness"] = white;
  j["warnings"] = f.warnings;
  nlohmann::json channels = nlohmann::json::array();
  for (const identify::LabChannel& c : run.record.channels)
    channels.push_back({{"name", c.name}, {"column", c.column}, {"role", identify::to_string(c.role)}, {"unit", c.unit}});
  j["data"] = {{"file", run.record.file},
               {"format", run.record.format},
               {"channels", channels},
               {"input", f.input},
               {"sample_rate_hz", run.record.fs_hz},
               {"samples", run.record.samples},
               {"duration_s", static_cast<double>(run.record.samples) / run.record.fs_hz},
               {"jitter_rms", run.record.jitter_rms},
               {"jitter_worst", run.record.jitter_worst},
               {"band_hz", {f.band_lo_hz, f.band_hi_hz}}};
  return j;
}

std::string fit_toml(const IdentifyRun& run) {
  const identify::FitResult& f = run.fit;
  std::ostringstream o;
  o << "# ShakeArray identify: " << f.kind << " fit (" << f.domain << " domain) of " << run.record.file << "\n";
  if (!f.solve.converged) o << "# WARNING: the fit did not converge (" << f.solve.termination << "); do not use these values.\n";
  if (f.kind == "hydraulic" && f.table) {
    const TableParams& t = *f.table;
    // A key per fitted parameter; one the data could not pin down stays a comment.
    auto line = [&](const char* parameter, const std::string& key, double value, const std::string& note) {
      const FitParameter* p = find_parameter(f, parameter);
      if (!p) return std::string();
      std::string text = key + " = " + toml_number(value);
      if (!note.empty()) text += "  # " + note;
      if (!p->identifiable) return "# " + text + "   (not identifiable: " + p->note + ")\n";
      return text + "\n";
    };
    std::string table = line("mass_kg", "mass_kg", t.mass_kg, "") +
                        line("oil_stiffness_pa_per_m3", "bulk_modulus_pa", t.bulk_modulus_pa,
                             "beta/V fitted, times oil_volume_m3 = " + toml_number(t.oil_volume_m3)) +
                        line("kce_m5_per_n_s", "flow_pressure_coefficient_m5_per_n_s", t.flow_pressure_coefficient_m5_per_n_s,
                             "K_ce fitted, less leakage_coefficient_m5_per_n_s") +
                        line("kce_m5_per_n_s", "leakage_coefficient_m5_per_n_s", t.leakage_coefficient_m5_per_n_s, "") +
                        line("flow_gain_m3_per_s", "flow_gain_m3_per_s", t.flow_gain_m3_per_s, "");
    std::string valve = line("valve_hz", "natural_frequency_hz", t.valve.natural_frequency_hz, "") +
                        line("valve_zeta", "damping_ratio", t.valve.damping_ratio, "");
    std::string sensor = line("sensor_hz", "natural_frequency_hz", t.sensor.natural_frequency_hz, "") +
                         line("sensor_zeta", "damping_ratio", t.sensor.damping_ratio, "");
    o << "# Every table of the array takes these values.\n";
    if (!table.empty()) o << "\n[table]\n" << table;
    if (!valve.empty()) o << "\n[valve]\n" << valve;
    if (!sensor.empty()) o << "\n[sensor]\n" << sensor;
    if (const FitParameter* d = find_parameter(f, "delay_s"))
      o << "\n# delay_s = " << toml_number(d->value)
        << " s between the drive record and the valve: not a configuration key (simulate.delay_samples counts the loop's "
           "own whole samples)\n";
  } else if (f.kind == "specimen_modal" && !f.modes.empty()) {
    const identify::Mode& m = f.modes.front();
    o << "# The lowest mode as the lumped specimen's (its mass stays as configured).\n";
    const std::string prefix = m.identifiable ? "" : "# ";
    if (!m.identifiable) o << "# The lowest mode is not identifiable from these data: not applied.\n";
    o << "\n" << prefix << "[specimen]\n"
      << prefix << "natural_frequency_hz = " << toml_number(m.frequency_hz) << "\n"
      << prefix << "damping_ratio = " << toml_number(m.damping_ratio) << "\n";
    for (std::size_t i = 1; i < f.modes.size(); ++i)
      o << "# mode " << i + 1 << ": " << g(f.modes[i].frequency_hz) << " Hz, damping ratio " << g(f.modes[i].damping_ratio)
        << "\n";
  } else if (f.transfer) {
    const identify::TransferSummary& t = *f.transfer;
    o << "# No configuration key holds a transfer function; the fit, for reference:\n"
      << "# gain = " << g(t.gain) << ", bandwidth (-3 dB) = " << g(t.bandwidth_hz) << " Hz, delay = " << g(t.delay_s) << " s\n";
    for (const auto& p : t.poles) o << "# pole: " << g(p.frequency_hz) << " Hz, damping ratio " << g(p.damping_ratio) << "\n";
  }
  return o.str();
}

void write_identify_report(const IdentifyRun& run, const std::filesystem::path& dir, bool plots) {
  const identify::FitResult& f = run.fit;
  std::ostringstream r;
  r << "# Identification: " << f.kind << "\n\n";
  if (!f.solve.converged)
    r << "> **The fit did not converge** (" << f.solve.termination << "). Do not use these values.\n\n";
  r << "Record `" << run.record.file << "` (" << run.record.format << "), " << run.record.samples << " samples at "
    << g(run.record.fs_hz) << " Hz (" << g(static_cast<double>(run.record.samples) / run.record.fs_hz, 4)
    << " s; time-step jitter RMS " << g(100.0 * run.record.jitter_rms, 3) << " %, worst " << g(100.0 * run.record.jitter_worst, 3)
    << " %). Input `" << f.input << "`; band " << g(f.band_lo_hz) << "-" << g(f.band_hi_hz) << " Hz; " << f.domain
    << " domain, " << f.hold << " hold. Ceres: " << f.solve.iterations << " iterations from " << f.started_from << " ("
    << f.solve.starts << " start(s) in the reported solve); " << f.solve.termination << "\n\n";
  r << "| channel | column | role | unit |\n|---|---|---|---|\n";
  for (const identify::LabChannel& c : run.record.channels)
    r << "| " << c.name << " | " << c.column << " | " << identify::to_string(c.role) << " | " << c.unit << " |\n";
  r << "\n";
  if (!f.warnings.empty()) {
    r << "## Warnings\n\n";
    for (const std::string& w : f.warnings) r << "- " << w << "\n";
    r << "\n";
  }
  r << "## Estimates\n\nStandard errors from `ceres::Covariance`, scaled by the residual variance ("
    << g(f.solve.residual_variance, 4) << ").\n\n| parameter | value | std | unit | identifiable |\n|---|---|---|---|---|\n";
  for (const FitParameter& p : f.parameters)
    r << "| " << p.name << " | " << g(p.value) << " | " << (std::isfinite(p.std) ? g(p.std, 3) : "-") << " | " << p.unit
      << " | " << (p.identifiable ? "yes" : "**no**: " + p.note) << " |\n";
  if (!f.modes.empty()) {
    r << "\n## Modes\n\n| mode | frequency [Hz] | std | damping ratio | std |\n|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < f.modes.size(); ++i)
      r << "| " << i + 1 << " | " << g(f.modes[i].frequency_hz) << " | " << g(f.modes[i].frequency_hz_std, 3) << " | "
        << g(f.modes[i].damping_ratio, 4) << " | " << g(f.modes[i].damping_ratio_std, 3) << " |\n";
  }
  if (f.transfer) {
    const identify::TransferSummary& t = *f.transfer;
    r << "\n## Transfer function\n\nGain " << g(t.gain) << " (std " << g(t.gain_std, 3) << "), bandwidth (-3 dB) "
      << g(t.bandwidth_hz, 4) << " Hz, delay " << g(1e3 * t.delay_s, 4) << " ms (std " << g(1e3 * t.delay_s_std, 3)
      << " ms). Poles:";
    for (const auto& p : t.poles) r << " " << g(p.frequency_hz, 4) << " Hz (damping " << g(p.damping_ratio, 3) << ");";
    r << "\n";
  }
  r << "\n## Fit\n\nFit percent as MATLAB's `compare`, 100 (1 - |y - yhat| / |y - mean y|), of the fitted model simulated "
       "on the record (time) and of the complex FRF over the band (frequency; the H1 estimate's window flattens "
       "peaks narrower than a few bins, which lowers it for lightly damped modes: the time fit is the direct one). "
       "Whiteness: the residual's autocorrelation at lags 1-20 against the 99 % band.\n\n| output | time fit [%] | FRF fit [%] | residual white |\n"
       "|---|---|---|---|\n";
  for (const identify::OutputComparison& o : f.outputs)
    r << "| " << o.channel << " | " << g(o.fit_percent, 4) << " | " << g(o.frf_fit_percent, 4) << " | "
      << (o.whiteness.white ? "yes" : "no") << " (" << o.whiteness.outside << " of " << o.whiteness.lags << " lags outside) |\n";

  if (plots && !f.outputs.empty()) {
    const std::size_t N = f.outputs[0].measured.size();
    const double fs = run.record.fs_hz;
    // Time: a 2 s window in the middle of the record, measured and model.
    const auto win = std::min<std::size_t>(N, static_cast<std::size_t>(2.0 * fs));
    const std::size_t from = (N - win) / 2;
    std::vector<std::string> names{"t_s"};
    std::vector<std::vector<double>> cols(1);
    for (std::size_t k = from; k < from + win; ++k) cols[0].push_back(static_cast<double>(k) / fs);
    LineFigure time;
    time.csv = dir / "fit_time.csv";
    time.png = dir / "time.png";
    time.x_column = "t_s";
    time.x_label = "time [s]";
    time.title = f.kind + " fit: measured and model (2 s from the middle of the record)";
    LineFigure resid = time;
    resid.csv = dir / "fit_residual.csv";
    resid.png = dir / "residuals.png";
    resid.title = f.kind + " fit: residual, measured - model, whole record";
    std::vector<std::string> rnames{"t_s"};
    std::vector<std::vector<double>> rcols(1);
    const std::size_t step = std::max<std::size_t>(1, N / 20000);
    for (std::size_t k = 0; k < N; k += step) rcols[0].push_back(static_cast<double>(k) / fs);
    for (std::size_t j = 0; j < f.outputs.size(); ++j) {
      const identify::OutputComparison& o = f.outputs[j];
      names.push_back(o.channel + "_measured");
      names.push_back(o.channel + "_model");
      cols.emplace_back(o.measured.begin() + static_cast<long>(from), o.measured.begin() + static_cast<long>(from + win));
      cols.emplace_back(o.model.begin() + static_cast<long>(from), o.model.begin() + static_cast<long>(from + win));
      time.series.push_back({static_cast<int>(j), o.channel + "_measured", "measured"});
      time.series.push_back({static_cast<int>(j), o.channel + "_model", "model"});
      time.panel_labels.push_back(o.channel + " [" + o.unit + "]");
      rnames.push_back(o.channel + "_residual");
      std::vector<double> res;
      for (std::size_t k = 0; k < N; k += step) res.push_back(o.measured[k] - o.model[k]);
      rcols.push_back(std::move(res));
      resid.series.push_back({static_cast<int>(j), o.channel + "_residual", "residual"});
      resid.panel_labels.push_back(o.channel + " [" + o.unit + "]");
    }
    write_real_csv(time.csv, names, cols);
    write_real_csv(resid.csv, rnames, rcols);
    draw_lines(time);
    draw_lines(resid);
    r << "\n## Figures\n\n![measured and model in time](time.png)\n\n![residuals](residuals.png)\n\n";
    // Frequency: each output's H1 and model, and the coherence.
    std::vector<ComplexColumn> frf;
    LineFigure coh;
    coh.csv = dir / "fit_coherence.csv";
    coh.png = dir / "coherence.png";
    coh.x_column = "f_hz";
    coh.x_label = "frequency [Hz]";
    coh.title = f.kind + " fit: coherence of the H1 estimates";
    coh.log_x = true;
    std::vector<std::string> cnames{"f_hz"};
    std::vector<std::vector<double>> ccols{f.outputs[0].f_hz};
    for (std::size_t j = 0; j < f.outputs.size(); ++j) {
      const identify::OutputComparison& o = f.outputs[j];
      frf.push_back({o.channel + "_h1", o.h_measured});
      frf.push_back({o.channel + "_model", o.h_model});
      cnames.push_back(o.channel);
      ccols.push_back(o.coherence);
      coh.series.push_back({0, o.channel, o.channel});
    }
    coh.panel_labels.push_back("coherence [1]");
    write_complex_csv(dir / "fit_frf.csv", f.outputs[0].f_hz, frf);
    write_real_csv(coh.csv, cnames, ccols);
    for (const identify::OutputComparison& o : f.outputs) {
      BodeFigure b;
      b.csv = dir / "fit_frf.csv";
      b.png = dir / ("frf_" + o.channel + ".png");
      b.title = f.kind + " fit: " + o.channel + " per " + f.input + ", H1 and model";
      b.curves = {{o.channel + "_h1", "measured (H1)"}, {o.channel + "_model", "model"}};
      b.f_min_hz = f.band_lo_hz;
      b.f_max_hz = f.band_hi_hz;
      draw_bode(b);
      r << "![" << o.channel << " FRF](frf_" << o.channel << ".png)\n\n";
    }
    draw_lines(coh);
    r << "![coherence](coherence.png)\n";
  }
  write_text(dir / "report.md", r.str());
}

}  // namespace shakearray
