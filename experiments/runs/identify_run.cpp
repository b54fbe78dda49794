#include "shakearray/experiments/runs/identify_run.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/identify/kinds.hpp"
#include "shakearray/experiments/output/output.hpp"

namespace shakearray {
namespace {

using identify::FitParameter;

identify::FitCommon common_of(const identify::IdentifyOptions& s) {
  identify::FitCommon c;
  c.input = s.input;
  c.outputs = s.outputs;
  c.domain = identify::parse_domain(s.domain);
  c.hold = identify::parse_hold(s.hold);
  c.band_lo_hz = s.band_lo_hz;
  c.band_hi_hz = s.band_hi_hz;
  c.segment_s = s.segment_s;
  c.solver.max_iterations = s.max_iterations;
  c.reference = s.reference;
  c.projection_s = s.projection_s;
  return c;
}

std::string g(double v, int digits = 6) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

}  // namespace

IdentifyRun run_identify(const Config& config) {
  const identify::IdentifyOptions s = identify::read_identify_options(config);
  IdentifyRun run;
  run.data.file = s.data;
  run.data.format = s.format;
  run.data.time_column = s.time;
  run.data.sample_rate_hz = s.sample_rate_hz;
  for (const identify::ChannelOptions& c : s.channels) {
    run.data.channels.push_back(identify::channel_spec(c));
  }
  // Only the channels the fit uses are read (a record may hold many more).
  std::vector<std::string> used{s.input};
  used.insert(used.end(), s.outputs.begin(), s.outputs.end());
  for (std::size_t i = 1; i < used.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (used[i] == used[j])
        throw ConfigError(j == 0 ? "identify.input '" + used[i] + "' is also in identify.outputs: a fit's output is not its input"
                                 : "identify.outputs lists '" + used[i] + "' twice");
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
  // The kind is looked up before the file is read, so that a typo costs nothing.
  const identify::IdentifyKind* kind = nullptr;
  try {
    kind = &identify::kinds().at(s.kind);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
  // A sub-table of [identify] is the channels' or the chosen kind's options.
  const std::vector<std::string> kinds = identify::kinds().names();
  for (const std::string& table : config.subsection_names("identify")) {
    if (table == "channels" || table == s.kind) continue;
    if (std::find(kinds.begin(), kinds.end(), table) != kinds.end())
      throw ConfigError("[identify." + table + "] is set but identify.kind = \"" + s.kind + "\"");
    throw ConfigError("[identify." + table + "] is neither [identify.channels.NAME] nor the options of a kind (" +
                      "identify.kind = \"" + s.kind + "\"; [identify." + s.kind + "])");
  }
  const ModelParams model = config.model();
  identify::FitContext ctx;
  ctx.options = &s;
  ctx.common = common_of(s);
  ctx.model = &model;
  ctx.own = config.section("identify." + s.kind);
  run.record = identify::read_lab_data(run.data);
  // A band the user gave is within the record's, whichever kind fits (the built-in kinds
  // check their own; a kind of one's own that takes no band is not held to the default).
  if (!config.origin("identify.band_hz").starts_with("built-in default") && ctx.common.band_hi_hz >= 0.5 * run.record.fs_hz)
    throw identify::LabDataError("identify.band_hz reaches " + g(ctx.common.band_hi_hz) +
                                 " Hz, at or above the record's Nyquist frequency " + g(0.5 * run.record.fs_hz) +
                                 " Hz (half its " + g(run.record.fs_hz) + " Hz)");
  run.fit = kind->fit(run.record, ctx);
  run.fit.kind = s.kind;  // fit.json and fit.toml name the kind as it is registered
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
  j["robust_block"] = f.solve.robust_block;
  nlohmann::json params = nlohmann::json::array();
  for (const FitParameter& p : f.parameters) {
    nlohmann::json e = {{"name", p.name}, {"value", p.value}, {"unit", p.unit}, {"identifiable", p.identifiable}};
    e["std"] = std::isfinite(p.std) ? nlohmann::json(p.std) : nlohmann::json(nullptr);
    e["std_robust"] = std::isfinite(p.std_robust) ? nlohmann::json(p.std_robust) : nlohmann::json(nullptr);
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
  if (!f.orders_tried.empty()) {
    nlohmann::json orders = nlohmann::json::array();
    for (const identify::OrderTried& t : f.orders_tried)
      orders.push_back({{"order", t.order},
                        {"parameters", t.parameters},
                        {"residuals", t.residuals},
                        {"rss", t.rss},
                        {f.order_criterion, std::isfinite(t.criterion) ? nlohmann::json(t.criterion) : nlohmann::json()},
                        {"fit_percent", t.fit_percent},
                        {"converged", t.converged},
                        {"note", t.note}});
    j["orders_tried"] = orders;
    j["order_criterion"] = f.order_criterion;
  }
  nlohmann::json channels = nlohmann::json::array();
  for (const identify::LabChannel& c : run.record.channels)
    channels.push_back({{"name", c.name},
                        {"column", c.column},
                        {"role", identify::to_string(c.role)},
                        {"unit", c.unit},
                        {"detrend", identify::to_string(c.detrend)},
                        {"offset_si", c.offset},
                        {"slope_si_per_s", c.slope_per_s},
                        {"si_unit", identify::si_unit(c.quantity)}});
  j["data"] = {{"file", run.record.file},
               {"format", run.record.format},
               {"channels", channels},
               {"input", f.input},
               {"sample_rate_hz", run.record.fs_hz},
               {"samples", run.record.samples},
               {"duration_s", static_cast<double>(run.record.samples) / run.record.fs_hz},
               {"jitter_rms", run.record.jitter_rms},
               {"jitter_worst", run.record.jitter_worst},
               {"time_source", run.record.time_source},
               {"notes", run.record.notes},
               {"band_hz", {f.band_lo_hz, f.band_hi_hz}}};
  return j;
}

std::string fit_toml(const IdentifyRun& run) {
  const identify::FitResult& f = run.fit;
  std::ostringstream o;
  o << "# ShakeArray identify: " << f.kind << " fit (" << f.domain << " domain) of " << run.record.file << "\n";
  if (!f.solve.converged) o << "# WARNING: the fit did not converge (" << f.solve.termination << "); do not use these values.\n";
  const identify::IdentifyKind& kind = identify::kinds().at(f.kind);
  if (kind.model_fragment) o << kind.model_fragment(f);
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
    << " %; timed by " << run.record.time_source << "). Input `" << f.input << "`; band " << g(f.band_lo_hz) << "-" << g(f.band_hi_hz) << " Hz; " << f.domain
    << " domain, " << f.hold << " hold. Ceres: " << f.solve.iterations << " iterations from " << f.started_from << " ("
    << f.solve.starts << " start(s) in the reported solve); " << f.solve.termination << "\n\n";
  for (const std::string& note : run.record.notes) r << "- " << note << "\n";
  if (!run.record.notes.empty()) r << "\n";
  r << "| channel | column | role | unit | removed before the fit |\n|---|---|---|---|---|\n";
  for (const identify::LabChannel& c : run.record.channels) {
    r << "| " << c.name << " | " << c.column << " | " << identify::to_string(c.role) << " | " << c.unit << " | ";
    const char* si = identify::si_unit(c.quantity);
    if (c.detrend == identify::Detrend::kNone)
      r << "nothing";
    else if (c.detrend == identify::Detrend::kMean)
      r << "the mean, " << g(c.offset, 4) << " " << si;
    else
      r << "a line, " << g(c.offset, 4) << " " << si << " at the start and " << g(c.slope_per_s, 4) << " " << si << "/s";
    r << " |\n";
  }
  r << "\n";
  if (!f.orders_tried.empty()) {
    std::size_t chosen = f.orders_tried.size();
    double best = 0.0;
    for (std::size_t i = 0; i < f.orders_tried.size(); ++i)
      if (f.orders_tried[i].note.empty() && (chosen == f.orders_tried.size() || f.orders_tried[i].criterion < best)) {
        chosen = i;
        best = f.orders_tried[i].criterion;
      }
    std::string upper = f.order_criterion;
    for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    r << "## Order\n\n`identify.order = \"auto\"`: each order fitted, scored by " << upper
      << (f.order_criterion == "bic" ? " = n ln(RSS/n) + k ln n" : " = n ln(RSS/n) + 2k")
      << " (n residuals, k parameters); the least among those that converged is kept.\n\n"
      << "| order | parameters | RSS | " << upper << " | fit [%] | |\n|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < f.orders_tried.size(); ++i) {
      const identify::OrderTried& t = f.orders_tried[i];
      r << "| " << t.order << " | " << t.parameters << " | " << g(t.rss, 5) << " | "
        << (std::isfinite(t.criterion) ? g(t.criterion, 8) : std::string("-")) << " | " << g(t.fit_percent, 4) << " | "
        << (i == chosen ? "**chosen**" : t.note) << " |\n";
    }
    r << "\n";
  }
  if (!f.warnings.empty()) {
    r << "## Warnings\n\n";
    for (const std::string& w : f.warnings) r << "- " << w << "\n";
    r << "\n";
  }
  r << "## Estimates\n\nStandard errors: `std` from `ceres::Covariance`, scaled by the residual variance ("
    << g(f.solve.residual_variance, 4)
    << "), which holds for white residuals; `std (robust)` the sandwich over blocks of " << f.solve.robust_block
    << " samples (bins) of the scores, which allows for residuals that are not white (identify/fit.hpp).\n\n"
       "| parameter | value | std | std (robust) | unit | identifiable |\n|---|---|---|---|---|---|\n";
  for (const FitParameter& p : f.parameters)
    r << "| " << p.name << " | " << g(p.value) << " | " << (std::isfinite(p.std) ? g(p.std, 3) : "-") << " | "
      << (std::isfinite(p.std_robust) ? g(p.std_robust, 3) : "-") << " | " << p.unit << " | "
      << (p.identifiable ? "yes" : "**no**: " + p.note) << " |\n";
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
