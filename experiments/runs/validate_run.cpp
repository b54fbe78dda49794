#include "shakearray/experiments/runs/validate_run.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "shakearray/core/fft.hpp"
#include "shakearray/core/metrics.hpp"
#include "shakearray/core/resources.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/output/figures.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/identify/fit.hpp"
#include "shakearray/identify/options.hpp"

namespace shakearray {

const ParamTable<ValidateOptions>& ValidateOptions::table() {
  using O = ValidateOptions;
  static const ParamTable<O> t{
      words("records", &O::records, "held-out lab record files, each read as [identify] reads its data"),
      text("reference", &O::reference, "the channel ([identify.channels.NAME]) fed to the tables as their reference"),
      words("compare", &O::compare, "the channels compared with the run's prediction"),
      number("min_fit_percent", &O::min_fit_percent, "%", Range::any(),
             "validate exits 3 when a channel's fit percent is below it"),
  };
  return t;
}

void ValidateOptions::validate() const {
  if (!std::isfinite(min_fit_percent) || min_fit_percent > 100.0)
    throw std::invalid_argument("validate.min_fit_percent = " + check::format_value(min_fit_percent) +
                                " must be at most 100");
}

identify::LabRecord read_lab_record(const Config& config, const std::filesystem::path& file,
                                    const std::vector<std::string>& channels) {
  const identify::IdentifyOptions s = identify::read_identify_options(config);
  identify::LabDataSpec spec;
  spec.file = data_path(file.string());
  spec.format = s.format;
  spec.time_column = s.time;
  spec.sample_rate_hz = s.sample_rate_hz;
  for (const std::string& name : channels) {
    const auto it = std::find_if(s.channels.begin(), s.channels.end(),
                                 [&](const identify::ChannelOptions& c) { return c.name == name; });
    if (it == s.channels.end()) {
      std::string have;
      for (const auto& c : s.channels) have += (have.empty() ? "" : ", ") + c.name;
      throw ConfigError("channel '" + name + "' is used but not described in [identify.channels." + name +
                        "] (described: " + (have.empty() ? "none" : have) + ")");
    }
    if (std::any_of(spec.channels.begin(), spec.channels.end(), [&](const auto& c) { return c.name == name; }))
      continue;
    spec.channels.push_back(identify::channel_spec(*it));
  }
  return identify::read_lab_data(spec);
}

Reference lab_reference(const identify::LabRecord& rec, const std::string& name) {
  const identify::LabChannel& c = rec.channel(name);
  const std::vector<double>& y = c.si;
  const std::size_t n = y.size();
  const double T = 1.0 / rec.fs_hz;
  Reference r;
  r.fs_hz = rec.fs_hz;
  if (n < 3) throw std::invalid_argument("the reference channel '" + name + "' has fewer than 3 samples");
  if (c.quantity == identify::Quantity::kLength) {
    r.displacement_m = y;
    r.velocity_m_s.resize(n);
    r.acceleration_m_s2.resize(n);
    for (std::size_t k = 1; k + 1 < n; ++k) {
      r.velocity_m_s[k] = (y[k + 1] - y[k - 1]) / (2.0 * T);
      r.acceleration_m_s2[k] = (y[k + 1] - 2.0 * y[k] + y[k - 1]) / (T * T);
    }
    r.velocity_m_s[0] = (y[1] - y[0]) / T;
    r.velocity_m_s[n - 1] = (y[n - 1] - y[n - 2]) / T;
    r.acceleration_m_s2[0] = r.acceleration_m_s2[1];
    r.acceleration_m_s2[n - 1] = r.acceleration_m_s2[n - 2];
  } else if (c.quantity == identify::Quantity::kAcceleration) {
    r.acceleration_m_s2 = y;
    r.velocity_m_s.assign(n, 0.0);
    r.displacement_m.assign(n, 0.0);
    for (std::size_t k = 1; k < n; ++k) {
      r.velocity_m_s[k] = r.velocity_m_s[k - 1] + 0.5 * T * (y[k] + y[k - 1]);
      r.displacement_m[k] = r.displacement_m[k - 1] + 0.5 * T * (r.velocity_m_s[k] + r.velocity_m_s[k - 1]);
    }
  } else {
    throw std::invalid_argument("the reference channel '" + name + "' is a " +
                                identify::to_string(c.quantity) + ", not a displacement or an acceleration");
  }
  return r;
}

std::string predicted_channel(const identify::LabChannel& c, const ModelParams& model) {
  const auto& points = model.specimen.output_names;
  switch (c.quantity) {
    case identify::Quantity::kLength:
      return channel_name(0, Channel::kDisplacement);
    case identify::Quantity::kAcceleration:
      if (std::find(points.begin(), points.end(), c.name) != points.end())
        return "specimen." + c.name + ".acceleration_m_s2";
      return channel_name(0, Channel::kMeasuredAcceleration);
    case identify::Quantity::kForce:
      return channel_name(0, Channel::kActuatorForce);
    default:
      break;
  }
  throw std::invalid_argument("channel '" + c.name + "' (" + identify::to_string(c.quantity) +
                              ") has no counterpart in the run: compare displacements, accelerations or forces");
}

double ValidationRun::worst_fit_percent() const {
  double worst = 100.0;
  for (const ValidationRecord& r : records)
    for (const ValidationChannel& c : r.channels) worst = std::min(worst, c.fit_percent);
  return worst;
}

ValidationRun run_validation(const Config& config) {
  const ValidateOptions v = read_section<ValidateOptions>(config, "validate");
  if (v.records.empty()) throw ConfigError("validate.records lists no record (held-out lab records to replay)");
  if (v.reference.empty()) throw ConfigError("validate.reference names no channel (the tables' reference)");
  if (v.compare.empty()) throw ConfigError("validate.compare names no channel to compare with the prediction");
  const ModelParams model = config.model();
  ValidationRun out;
  out.min_fit_percent = v.min_fit_percent;
  std::vector<std::string> wanted{v.reference};
  wanted.insert(wanted.end(), v.compare.begin(), v.compare.end());
  for (const std::string& file : v.records) {
    const identify::LabRecord rec = read_lab_record(config, file, wanted);
    const Reference ref = lab_reference(rec, v.reference);
    SimulationOptions o = config.simulation_options();
    o.sample_rate_hz = rec.fs_hz;
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      throw ConfigError("record '" + file + "' at " + check::format_value(rec.fs_hz) + " Hz: " + e.what());
    }
    const std::unique_ptr<Simulator> sim =
        stable_simulator(model, o, make_compensator(config, model, o.sample_rate_hz));
    TimeHistory log;
    const Reference refs[1] = {ref};
    const RunReport rep = sim->run(refs, &log);
    ValidationRecord r;
    r.file = rec.file;
    r.fs_hz = rec.fs_hz;
    r.samples = rep.samples;
    r.status = to_string(rep.status);
    if (rep.status == RunStatus::kDiverged || rep.status == RunStatus::kInterlock)
      throw std::runtime_error("validate: the replay of '" + file + "' stopped: " + rep.message);
    for (const std::string& name : v.compare) {
      const identify::LabChannel& c = rec.channel(name);
      ValidationChannel vc;
      vc.channel = name;
      vc.unit = identify::si_unit(c.quantity);
      vc.predicted = predicted_channel(c, model);
      // Both with the channel's offset (or trend) removed, as every fit percent is (lab_data.hpp).
      std::vector<double> yhat = log.channel(vc.predicted);
      std::vector<double> y(c.si.begin(), c.si.begin() + static_cast<std::ptrdiff_t>(yhat.size()));
      identify::remove_trend(yhat.data(), yhat.size(), c.detrend);
      identify::remove_trend(y.data(), y.size(), c.detrend);
      double e2 = 0.0, y2 = 0.0;
      for (std::size_t k = 0; k < y.size(); ++k) {
        e2 += (y[k] - yhat[k]) * (y[k] - yhat[k]);
        y2 += y[k] * y[k];
      }
      vc.nrmse_percent = y2 > 0.0 ? 100.0 * std::sqrt(e2 / y2) : 0.0;
      vc.fit_percent = identify::fit_percent(y, yhat);
      const SignalTracking t = tracking(yhat, y, rec.fs_hz);
      vc.j1_delay_ms = t.time_delay_ms;
      vc.j2_nrms_percent = t.nrms_error_percent;
      vc.j3_peak_percent = t.normalized_peak_error_percent;
      r.channels.push_back(vc);
      r.measured.push_back(y);
      r.predicted.push_back(yhat);
    }
    out.records.push_back(std::move(r));
  }
  return out;
}

nlohmann::json validation_json(const ValidationRun& run) {
  nlohmann::json j;
  j["definitions"] =
      "experiments/runs/validate_run.hpp: NRMSE 100 ||y - yhat|| / ||y||; fit percent 100 (1 - ||y - yhat|| / "
      "||y - mean(y)||) (MATLAB compare); J1 delay of the prediction behind the measurement by cross-correlation, J2 "
      "normalized RMS, J3 normalized peak error (core/metrics.hpp)";
  j["min_fit_percent"] = run.min_fit_percent;
  j["worst_fit_percent"] = run.worst_fit_percent();
  j["passed"] = run.passed();
  j["records"] = nlohmann::json::array();
  for (const ValidationRecord& r : run.records) {
    nlohmann::json rj = {{"file", r.file}, {"sample_rate_hz", r.fs_hz}, {"samples", r.samples}, {"status", r.status}};
    rj["channels"] = nlohmann::json::array();
    for (const ValidationChannel& c : r.channels)
      rj["channels"].push_back({{"channel", c.channel},
                                {"predicted", c.predicted},
                                {"unit", c.unit},
                                {"nrmse_percent", c.nrmse_percent},
                                {"fit_percent", c.fit_percent},
                                {"j1_delay_ms", c.j1_delay_ms},
                                {"j2_nrms_percent", c.j2_nrms_percent},
                                {"j3_peak_percent", c.j3_peak_percent}});
    j["records"].push_back(rj);
  }
  return j;
}

namespace {
std::string g(double v, int digits = 4) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}
}  // namespace

void write_validation(const ValidationRun& run, const std::filesystem::path& dir, bool plots) {
  write_text(dir / "validate.json", validation_json(run).dump(2) + "\n");
  std::ostringstream md;
  md << "# Validation: held-out records through the configuration\n\n"
     << "Each record's reference drove the configured plant at the record's rate; each compared channel is set "
        "beside the run's prediction (experiments/runs/validate_run.hpp gives the definitions). "
     << (run.passed() ? "Every" : "**Not every**") << " channel fits at or above validate.min_fit_percent = "
     << g(run.min_fit_percent) << " % (worst " << g(run.worst_fit_percent()) << " %).\n\n"
     << "| record | channel | predicted by | NRMSE [%] | fit [%] | J1 [ms] | J2 [%] | J3 [%] |\n"
     << "|---|---|---|---|---|---|---|---|\n";
  for (const ValidationRecord& r : run.records)
    for (const ValidationChannel& c : r.channels)
      md << "| " << std::filesystem::path(r.file).filename().string() << " | " << c.channel << " [" << c.unit << "] | "
         << c.predicted << " | " << g(c.nrmse_percent) << " | " << g(c.fit_percent) << " | " << g(c.j1_delay_ms)
         << " | " << g(c.j2_nrms_percent) << " | " << g(c.j3_peak_percent) << " |\n";
  if (plots) md << "\nFigures: `overlay_R_CHANNEL.png` (measured, predicted and their error against time) and "
                   "`error_spectrum_R_CHANNEL.png` (the amplitude spectra of the error and of the measured signal), "
                   "R the record's number.\n";
  write_text(dir / "report.md", md.str());
  if (!plots) return;
  for (std::size_t ri = 0; ri < run.records.size(); ++ri) {
    const ValidationRecord& r = run.records[ri];
    for (std::size_t ci = 0; ci < r.channels.size(); ++ci) {
      const ValidationChannel& c = r.channels[ci];
      const std::string tag = std::to_string(ri + 1) + "_" + c.channel;
      const std::vector<double>& y = r.measured[ci];
      const std::vector<double>& yh = r.predicted[ci];
      std::vector<double> t(y.size()), e(y.size());
      for (std::size_t k = 0; k < y.size(); ++k) {
        t[k] = static_cast<double>(k) / r.fs_hz;
        e[k] = yh[k] - y[k];
      }
      const std::filesystem::path csv = dir / ("overlay_" + tag + ".csv");
      write_real_csv(csv, {"t_s", "measured", "predicted", "error"}, {t, y, yh, e});
      LineFigure fig;
      fig.csv = csv;
      fig.png = dir / ("overlay_" + tag + ".png");
      fig.x_column = "t_s";
      fig.x_label = "time [s]";
      fig.title = std::filesystem::path(r.file).filename().string() + ": " + c.channel + ", fit " + g(c.fit_percent) +
                  " %, NRMSE " + g(c.nrmse_percent) + " %";
      fig.series = {{0, "measured", "measured"}, {0, "predicted", "predicted (" + c.predicted + ")"}, {1, "error", "predicted - measured"}};
      fig.panel_labels = {c.channel + " [" + c.unit + "]", "error [" + c.unit + "]"};
      draw_lines(fig);
      remove_after_figures(csv);
      // Amplitude spectra of the error and of the measurement (one FFT of the whole record).
      Fft fft;
      std::vector<std::complex<double>> E, Y;
      fft.forward_real(e, E);
      fft.forward_real(y, Y);
      const std::size_t half = y.size() / 2;
      std::vector<double> f, me, my;
      for (std::size_t k = 1; k < half; ++k) {
        f.push_back(static_cast<double>(k) * r.fs_hz / static_cast<double>(y.size()));
        me.push_back(2.0 * std::abs(E[k]) / static_cast<double>(y.size()));
        my.push_back(2.0 * std::abs(Y[k]) / static_cast<double>(y.size()));
      }
      const std::filesystem::path scsv = dir / ("error_spectrum_" + tag + ".csv");
      write_real_csv(scsv, {"f_hz", "measured", "error"}, {f, my, me});
      LineFigure sf;
      sf.csv = scsv;
      sf.png = dir / ("error_spectrum_" + tag + ".png");
      sf.x_column = "f_hz";
      sf.x_label = "frequency [Hz]";
      sf.title = c.channel + ": amplitude spectrum of the error beside the measured signal's";
      sf.series = {{0, "measured", "measured"}, {0, "error", "predicted - measured"}};
      sf.panel_labels = {"amplitude [" + c.unit + "]"};
      sf.log_x = true;
      sf.log_y = true;
      sf.x_min = f.empty() ? 0.0 : f.front();
      sf.x_max = 0.5 * r.fs_hz;
      draw_lines(sf);
      remove_after_figures(scsv);
    }
  }
}

}  // namespace shakearray
