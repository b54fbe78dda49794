#include "shakearray/experiments/paper/paper.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "shakearray/compensators/ffc_adaptive.hpp"
#include "shakearray/compensators/rfc_adaptive.hpp"
#include "shakearray/compensators/ffc.hpp"
#include "shakearray/compensators/rfc.hpp"
#include "shakearray/core/analytic.hpp"
#include "shakearray/core/loop.hpp"
#include "shakearray/core/validate.hpp"
#include "shakearray/experiments/runs/identify_run.hpp"
#include "shakearray/experiments/runs/plugins.hpp"
#include "shakearray/experiments/output/output.hpp"
#include "shakearray/identify/synthetic.hpp"
#include "shakearray/tune/loop_measures.hpp"

namespace shakearray::paper {

namespace {

using cd = std::complex<double>;

std::vector<double> to_db(const std::vector<cd>& h) {
  std::vector<double> out;
  out.reserve(h.size());
  for (cd x : h) out.push_back(db(x));
  return out;
}

// Refines a grid extremum with the exact response of element (i, j).
FrfExtremum refined(const ClosedLoop& loop, int i, int j, const std::vector<double>& f, FrfExtremum coarse,
                    bool maximize) {
  return refine_on_grid([&](double fr) { return db(loop.acceleration_frf(fr)(i, j)); }, f, coarse, maximize);
}

Config with(const Config& base, const std::vector<std::string>& sets) {
  Config c = base;
  for (const auto& s : sets) c.set(s);
  return c;
}

std::unique_ptr<Compensator> build(const Config& c) {
  const ModelParams p = c.model();
  return make_compensator(c, p, c.simulation_options().sample_rate_hz);
}

Curve labelled(const std::string& id, const std::string& label) {
  Curve k;
  k.id = id;
  k.label = label;
  return k;
}

Curve state_space_curve(const std::string& id, const std::string& label, const Config& c,
                        const std::vector<double>& f) {
  Curve k = labelled(id, label);
  const std::unique_ptr<Compensator> comp = build(c);
  try {
    const SweepCurve s = compute_curve(c, f, 0.0, comp ? comp->realization() : nullptr);
    k.h11 = s.h11;
    k.h12 = s.h12;
    k.features = s.features;
  } catch (const UnstableLoopError& e) {
    k.stable = false;
    k.note = e.what();
  }
  return k;
}

// The ideal (improper) FFC inverse, analytic view: no state space can hold it.
Curve ideal_ffc_curve(const std::string& id, const std::string& label, const Config& c, const std::vector<double>& f) {
  Curve k = labelled(id, label);
  const ModelParams p = c.model();
  const FfcParams fp = read_params(FfcParams::table(), c.compensator_spec().params, "compensator 'ffc'", "compensator");
  for (double fk : f) {
    const cd s(0.0, 2.0 * std::numbers::pi * fk);
    const analytic::ForceFeedbackAt ffc{ffc_inverse(p.tables[0], fp.inverse, s), fp.acceleration_error, fp.force_error};
    const Eigen::MatrixXcd H = analytic::lumped_transfer_matrix(p, s, &ffc);
    k.h11.push_back(H(0, 0));
    k.h12.push_back(H(1, 0));
  }
  k.features = grid_features(f, k.h11, k.h12, p.lumped->natural_frequency_hz);
  return k;
}

// H1 estimate of H11 and H12 from a seeded noise run on table 1 (adaptive compensators).
Curve measured_curve(const std::string& id, const std::string& label, const Config& c, const std::vector<double>& f) {
  Curve k = labelled(id, label);
  const ModelParams p = c.model();
  const SimulationOptions o = c.simulation_options();
  const FrfMeasurementOptions how;  // 200 s, the first 20 s (adaptation, start-up) left out
  const MeasuredFrf m = measure_frf(p, o, build(c), how);
  if (m.outputs.empty()) {
    k.stable = false;
    k.note = m.report.message;
    return k;
  }
  const FrfEstimate& e11 = m.outputs[0];
  const FrfEstimate& e21 = m.outputs[1];
  // Onto the report's grid by nearest estimate bin (0.125 Hz apart).
  const double df = o.sample_rate_hz / static_cast<double>(how.segment_length);
  for (double fk : f) {
    const auto b = static_cast<std::size_t>(std::llround(fk / df));
    k.h11.push_back(e11.h[std::min(b, e11.h.size() - 1)]);
    k.h12.push_back(e21.h[std::min(b, e21.h.size() - 1)]);
  }
  // Features on the estimate's own grid (the report grid repeats its bins).
  const std::vector<double> fe(e11.f_hz.begin() + 1, e11.f_hz.end());
  const std::vector<cd> h11e(e11.h.begin() + 1, e11.h.end()), h21e(e21.h.begin() + 1, e21.h.end());
  k.features = grid_features(fe, h11e, h21e, p.lumped->natural_frequency_hz);
  k.note = "H1 estimate from a " + format_number(how.duration_s, "%g") + " s noise run";
  return k;
}

// H11 and H12 of the digital loop at the configured rate (Simulator::digital_frf: hold,
// delay and the compensator's discretization exactly), features refined on it.
Curve digital_curve(const std::string& id, const std::string& label, const Config& c, std::unique_ptr<Compensator> comp,
                    const std::vector<double>& f) {
  Curve k = labelled(id, label);
  const ModelParams p = c.model();
  const Simulator sim(p, c.simulation_options(), std::move(comp));
  try {
    sim.require_digital_stable();
  } catch (const UnstableLoopError& e) {
    k.stable = false;
    k.note = e.what();
    return k;
  }
  for (double fk : f) {
    const Eigen::MatrixXcd H = sim.digital_frf(fk);
    k.h11.push_back(H(0, 0));
    k.h12.push_back(H(1, 0));
  }
  const double fp = p.lumped->natural_frequency_hz;
  const std::vector<double> m11 = to_db(k.h11), m12 = to_db(k.h12);
  const auto exact = [&](int i, const FrfExtremum& coarse, bool maximize) {
    return refine_on_grid([&](double fr) { return db(sim.digital_frf(fr)(i, 0)); }, f, coarse, maximize);
  };
  k.features.h11_peak = exact(0, highest_local_peak(f, m11, 0.5 * fp, 2.0 * fp), true);
  k.features.h11_notch = exact(0, deepest_notch(f, m11, 0.5 * fp, 2.0 * fp), false);
  k.features.h12_peak = exact(1, max_in_band(f, m12, 0.4, 50.0), true);
  k.note = "digital loop at " + format_number(c.simulation_options().sample_rate_hz, "%g") + " Hz";
  return k;
}

// |H| at f0 (nearest grid point) [dB].
double db_at(const std::vector<double>& f, const std::vector<cd>& h, double f0) {
  std::size_t best = 0;
  for (std::size_t k = 0; k < f.size(); ++k)
    if (std::abs(f[k] - f0) < std::abs(f[best] - f0)) best = k;
  return db(h[best]);
}

constexpr const char* kFitBuiltRow = "the same on the fitted model: **fit-built**";
constexpr const char* kFitBuiltGamma15Row = "fit-built, gamma = 15 %";

// The fit-built FFC on `design`, in the loop of `c`.
std::unique_ptr<Compensator> ffc_on(const ModelParams& design, const FfcParams& p, const Config& c) {
  const SimulationOptions o = c.simulation_options();
  p.validate(o.sample_rate_hz);
  return std::make_unique<ForceFeedbackCompensator>(design, p, o.sample_rate_hz, o.delay_samples);
}

// The identification and the ladder of realizations (paper.hpp, FitBuiltSection).
FitBuiltSection compute_fit_built(const Config& base, const std::vector<double>& f, ModelParams* fitted) {
  FitBuiltSection fb;
  identify::SyntheticTable st;  // 20 s of noise drive, 0.3-400 Hz, 30 dB SNR on every channel, seed 7
  st.fs_hz = base.simulation_options().sample_rate_hz;
  fb.record = format_number(st.duration_s, "%g") + " s of band-limited noise drive (" +
              format_number(st.band_lo_hz, "%g") + "-" + format_number(st.band_hi_hz, "%g") + " Hz, RMS " +
              format_number(st.drive_rms, "%g") + ") on the bare table 1 at " + format_number(st.fs_hz, "%g") +
              " Hz, open loop; drive, acceleration and delta-P recorded through the sensors with noise at " +
              format_number(st.snr_db, "%g") + " dB SNR (seed " + std::to_string(st.seed) + ")";
  fb.truth = identify::synthetic_table_truth(base);
  identify::HydraulicSpec spec;
  spec.common.input = "drive";
  spec.common.outputs = {"acceleration", "delta_p"};
  spec.start = identify::perturbed_table(fb.truth, true);
  spec.fit.insert(spec.fit.end(), {"sensor_hz", "sensor_zeta"});
  IdentifyRun run;
  run.record = identify::synthetic_table_record(base, st);
  run.fit = identify::fit_hydraulic(run.record, spec);
  if (!run.fit.solve.converged)
    throw std::runtime_error("paper: the hydraulic fit of the synthetic table record did not converge (" +
                             run.fit.solve.termination + ")");
  fb.fit = run.fit;
  fb.fit_toml = fit_toml(run);
  Config overlaid = base;
  overlaid.merge_model_text(fb.fit_toml, "the paper's fit.toml");
  *fitted = overlaid.model();
  fb.params.sensor_inverse = true;
  fb.params.lag_compensation = true;
  fb.params.model = "fit.toml";

  // From the plain realization on the configured model to the fit-built one, and what
  // moves it.
  const ModelParams configured = base.model();
  struct Step {
    std::string label;
    bool sensor, lag, on_fit;
    std::vector<std::string> sets;  // on the configuration (the loop)
    double cutoff_hz = 300.0, alpha = 0.0, gamma = 0.0;
  };
  const std::vector<Step> steps{
      {"low pass only (the realized FFC above), configured model", false, false, false, {}},
      {"+ sensor inverse", true, false, false, {}},
      {"+ lag compensation only", false, true, false, {}},
      {"+ sensor inverse + lag compensation, configured model", true, true, false, {}},
      {kFitBuiltRow, true, true, true, {}},
      {"fit-built, low pass at 500 Hz", true, true, true, {}, 500.0},
      {"fit-built, low pass at 1000 Hz", true, true, true, {}, 1000.0},
      {"fit-built, one sample of computational delay", true, true, true, {"simulate.delay_samples=1"}},
      {"fit-built, alpha = 15 %", true, true, true, {}, 300.0, 0.15, 0.0},
      {kFitBuiltGamma15Row, true, true, true, {}, 300.0, 0.0, 0.15},
  };
  const TableParams& t0 = configured.tables[0];
  const double fs = base.simulation_options().sample_rate_hz;
  const cd s1k(0.0, 2.0 * std::numbers::pi * 1000.0);
  const double plain_1k = std::abs(realized_inverse(t0, inverse_realization(FfcParams{}, 0, fs), s1k));
  for (const Step& st2 : steps) {
    FfcParams p;
    p.sensor_inverse = st2.sensor;
    p.lag_compensation = st2.lag;
    p.cutoff_hz = st2.cutoff_hz;
    p.acceleration_error = st2.alpha;
    p.force_error = st2.gamma;
    const Config c = with(base, st2.sets);
    const ModelParams& design = st2.on_fit ? *fitted : configured;
    const Curve k = digital_curve("row", st2.label, c, ffc_on(design, p, c), f);
    RealizationRow row;
    row.label = st2.label;
    row.stable = k.stable;
    row.note = k.note;
    if (k.stable) {
      const Simulator sim(c.model(), c.simulation_options(), ffc_on(design, p, c));
      row.h12_at_fp_db = db(sim.digital_frf(configured.lumped->natural_frequency_hz)(1, 0));
      row.features = k.features;
    }
    const InverseRealization how = inverse_realization(p, c.simulation_options().delay_samples, fs);
    row.gain_1khz_db = 20.0 * std::log10(std::abs(realized_inverse(design.tables[0], how, s1k)) / plain_1k);
    fb.ladder.push_back(std::move(row));
  }
  return fb;
}

}  // namespace

const Sweep& Section2::sweep(const std::string& id) const {
  for (const Sweep& s : sweeps)
    if (s.id == id) return s;
  throw std::out_of_range("Section 2 has no sweep '" + id + "'");
}

const Curve& CurveSet::at(const std::string& id) const {
  for (const Curve& c : curves)
    if (c.id == id) return c;
  throw std::out_of_range("no curve '" + id + "'");
}

std::vector<Curve> CurveSet::pick(const std::vector<std::string>& ids) const {
  std::vector<Curve> out;
  for (const auto& id : ids) out.push_back(at(id));
  return out;
}

const SimulationRun& CompensationSection::run(const std::string& name) const {
  const auto it = runs.find(name);
  if (it == runs.end()) throw std::out_of_range("no El Centro run '" + name + "'");
  return it->second;
}

double bandwidth_hz(const std::vector<double>& f, const std::vector<cd>& h11) {
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f[k] > 20.0 && db(h11[k]) < -3.0) return f[k];
  return f.back();
}

CurveFeatures grid_features(const std::vector<double>& f, const std::vector<std::complex<double>>& h11,
                            const std::vector<std::complex<double>>& h12, double fp) {
  const std::vector<double> m11 = to_db(h11), m12 = to_db(h12);
  CurveFeatures c;
  c.h11_peak = highest_local_peak(f, m11, 0.5 * fp, 2.0 * fp);
  c.h11_notch = deepest_notch(f, m11, 0.5 * fp, 2.0 * fp);
  c.h12_peak = max_in_band(f, m12, 0.4, 50.0);
  return c;
}

SweepCurve compute_curve(const Config& config, const std::vector<double>& f, double value, const StateSpace* comp) {
  const ModelParams p = config.model();
  const ClosedLoop loop = build_closed_loop(p, comp);
  require_stable(loop);
  SweepCurve c;
  c.value = value;
  for (double fk : f) {
    const Eigen::MatrixXcd H = loop.acceleration_frf(fk);
    c.h11.push_back(H(0, 0));
    c.h12.push_back(H(1, 0));  // the paper's H12: reference of table 1 to acceleration of table 2
  }
  const double fp = p.lumped->natural_frequency_hz;
  const std::vector<double> m11 = to_db(c.h11), m12 = to_db(c.h12);
  c.features.h11_peak = refined(loop, 0, 0, f, highest_local_peak(f, m11, 0.5 * fp, 2.0 * fp), true);
  c.features.h11_notch = refined(loop, 0, 0, f, deepest_notch(f, m11, 0.5 * fp, 2.0 * fp), false);
  c.features.h12_peak = refined(loop, 1, 0, f, max_in_band(f, m12, 0.4, 50.0), true);
  return c;
}

Section2 compute_section2(const Config& base) {
  Section2 s2;
  s2.f_hz = log_frequencies(0.1, 100.0, 1500);
  {
    const Config bare = base.without_specimen();
    const ClosedLoop loop = build_closed_loop(bare.model());
    require_stable(loop);
    for (double f : s2.f_hz) s2.bare_h11.push_back(loop.acceleration_frf(f)(0, 0));
  }
  struct Spec {
    Sweep sweep;
    std::vector<std::string> held;
    std::vector<double> values;
  };
  // The paper's figures do not give their curves' values in the text; these bracket the
  // held values the paper names (Section 2) and the Section 4 specimen.
  std::vector<Spec> specs{
      {{"mass", "specimen.mass_kg", "specimen mass", "M_p", "kg", "f_p = 5 Hz, ζ_p = 0.035", 3, 4, {}},
       {"specimen.natural_frequency_hz=5", "specimen.damping_ratio=0.035"},
       {4000, 8000, 12000, 16000, 20000}},
      {{"frequency",
        "specimen.natural_frequency_hz",
        "specimen natural frequency",
        "f_p",
        "Hz",
        "M_p = 12000 kg, ζ_p = 0.035",
        5,
        6,
        {}},
       {"specimen.mass_kg=12000", "specimen.damping_ratio=0.035"},
       {3, 5, 7, 9, 11}},
      {{"damping",
        "specimen.damping_ratio",
        "specimen damping ratio",
        "ζ_p",
        "",
        "M_p = 12000 kg, f_p = 5 Hz",
        7,
        8,
        {}},
       {"specimen.mass_kg=12000", "specimen.natural_frequency_hz=5"},
       {0.01, 0.035, 0.05, 0.1, 0.2}},
  };
  for (Spec& spec : specs) {
    Config held = base.without_specimen();  // the paper's specimen, its values set below
    held.set("specimen.model=lumped");
    for (const auto& h : spec.held) held.set(h);
    for (double v : spec.values) {
      Config c = held;
      c.set(spec.sweep.key + "=" + format_number(v, "%.17g"));
      spec.sweep.curves.push_back(compute_curve(c, s2.f_hz, v));
    }
    s2.sweeps.push_back(std::move(spec.sweep));
  }
  return s2;
}

ModelSummary compute_model_summary(const Config& config) {
  ModelSummary s;
  s.model = config.model();
  const Config bare = config.without_specimen();
  const ClosedLoop loop = build_closed_loop(bare.model());
  s.bare_h11_min_db = 1e9;
  s.bare_h11_max_db = -1e9;
  for (double f : log_frequencies(0.4, 50.0, 800)) {
    const double d = db(loop.acceleration_frf(f)(0, 0));
    s.bare_h11_min_db = std::min(s.bare_h11_min_db, d);
    s.bare_h11_max_db = std::max(s.bare_h11_max_db, d);
  }
  s.bare_stable = loop.stable();
  s.bare_least_damping_ratio = 1.0;
  for (const auto& z : loop.loop_poles)
    s.bare_least_damping_ratio = std::min(s.bare_least_damping_ratio, -z.real() / std::abs(z));
  s.has_section4_specimen = s.model.lumped.has_value();
  if (s.has_section4_specimen) {
    s.section4_tvc = compute_curve(config, log_frequencies(0.1, 100.0, 1500), 0.0).features;
    s.section4_least_damping_ratio = tune::least_damping(build_closed_loop(s.model).loop_poles).least_ratio;
  }
  return s;
}

void TimeSection::require_ran(const std::string& prefix) const {
  for (const SimulationRun* r : {&bare, &with_specimen})
    if (r->stopped()) throw std::runtime_error(prefix + "the El Centro run " + r->report.message);
}

TimeSection compute_time_section(const Config& base) {
  TimeSection ts;
  const Config bare = base.without_specimen();
  ts.bare = run_simulation(bare);
  ts.with_specimen = run_simulation(base);
  return ts;
}

CompensationSection compute_compensation_section(const Config& base, const TimeSection& tvc) {
  CompensationSection cs;
  const ModelParams p0 = base.model();
  if (!p0.lumped) throw std::invalid_argument("the compensation sections need the paper's lumped specimen");
  cs.fp_hz = p0.lumped->natural_frequency_hz;
  cs.ffc_cutoff_hz = FfcParams{}.cutoff_hz;
  cs.f_hz = log_frequencies(0.1, 100.0, 2000);
  const std::vector<double>& f = cs.f_hz;
  const Config ffc = with(base, {"compensator.name=ffc"});
  const Config free = with(ffc, {"compensator.inverse=free_table"});

  // Figures 11-12.
  cs.ffc.curves = {
      state_space_curve("bare", "TVC, no specimen", base.without_specimen(), f),
      state_space_curve("tvc", "TVC, with specimen", base, f),
      state_space_curve("ffc", "TVC + FFC given_motion (realized)", ffc, f),
      ideal_ffc_curve("ideal", "TVC + FFC given_motion (ideal inverse)", ffc, f),
      state_space_curve("free", "TVC + FFC free_table, eq. 13 (realized)", free, f),
      ideal_ffc_curve("freeideal", "TVC + FFC free_table, eq. 13 (ideal inverse)", free, f),
  };
  cs.ffc.curves[0].has_h12 = false;  // the bare tables do not couple

  // FFC built from an identified model, in the digital loop.
  ModelParams& fitted = cs.fitted;
  cs.fit_built = compute_fit_built(base, f, &fitted);
  cs.ffc.curves.push_back(digital_curve("fit", "TVC + FFC fit-built, sensor-aware (digital loop)", ffc,
                                        ffc_on(fitted, cs.fit_built.params, base), f));

  // Figures 17-20.
  for (double e : {0.0, 0.05, 0.10, 0.15}) {
    const std::string pct = format_number(100.0 * e, "%g"), v = format_number(e, "%g");
    cs.alpha.curves.push_back(
        state_space_curve("a" + pct, "alpha = " + pct + " %", with(ffc, {"compensator.acceleration_error=" + v}), f));
    cs.gamma.curves.push_back(
        state_space_curve("g" + pct, "gamma = " + pct + " %", with(ffc, {"compensator.force_error=" + v}), f));
  }

  // Baselines, and the robustness of each to a 15 % error in what it relies on.
  cs.baselines.curves = {
      cs.ffc.at("tvc"),
      cs.ffc.at("ffc"),
      state_space_curve("rfc", "TVC + RFC (Tang et al.)", with(base, {"compensator.name=rfc"}), f),
      state_space_curve("dob", "TVC + DOB (Iwasaki et al.)", with(base, {"compensator.name=dob"}), f),
      measured_curve("notch", "TVC + adaptive notch (Seki et al.), H1 from the time view",
                     with(base, {"compensator.name=notch"}), f),
  };
  // Every loaded plugin's compensators beside the built-in baselines, with their defaults
  // (docs/plugins.md): none is loaded for the paper itself, so its numbers stay as they are.
  for (const PluginRecord& p : loaded_plugins())
    for (const std::string& name : p.compensators) {
      const Config c = with(base, {"compensator.name=" + name});
      const ModelParams m = c.model();
      const std::string label = "TVC + " + name + " (plugin " + p.path.filename().string() + ")";
      const bool lti = [&] {
        const auto comp = make_compensator(c, m, c.simulation_options().sample_rate_hz);
        return comp && comp->realization() != nullptr;
      }();
      cs.baselines.curves.push_back(lti ? state_space_curve(name, label, c, f)
                                        : measured_curve(name, label + ", H1 from the time view", c, f));
      cs.runs.emplace(name, run_simulation(c));
    }
  cs.robustness.curves = {
      cs.gamma.at("g15"),
      state_space_curve("rfc_k15", "TVC + RFC, model stiffness 15 % high",
                        with(base, {"compensator.name=rfc", "compensator.stiffness_error=0.15"}), f),
      state_space_curve("rfc_m15", "TVC + RFC, model mass 15 % high",
                        with(base, {"compensator.name=rfc", "compensator.mass_error=0.15"}), f),
      state_space_curve("dob_m15", "TVC + DOB, nominal table mass 15 % high",
                        with(base, {"compensator.name=dob", "compensator.mass_error=0.15"}), f),
  };
  cs.robustness.curves[0].label = "TVC + FFC, gamma = 15 %";

  // El Centro with the specimen under each compensator.
  for (const char* name : {"ffc", "rfc", "dob", "notch"})
    cs.runs.emplace(name, run_simulation(with(base, {std::string("compensator.name=") + name})));
  cs.runs.emplace("ffc_fit", run_simulation(base, ffc_on(fitted, cs.fit_built.params, base)));

  // Headline numbers.
  Headline& h = cs.headline;
  const Curve& tvc_c = cs.ffc.at("tvc");
  const Curve& ffc_c = cs.ffc.at("ffc");
  h.fp_hz = cs.fp_hz;
  h.h12_tvc_at_fp_db = db_at(f, tvc_c.h12, cs.fp_hz);
  h.h12_tvc_peak = tvc_c.features.h12_peak;
  h.h12_ffc_at_fp_db = db_at(f, ffc_c.h12, cs.fp_hz);
  h.h12_ideal_at_fp_db = db_at(f, cs.ffc.at("ideal").h12, cs.fp_hz);
  h.h12_ffc_peak = ffc_c.features.h12_peak;
  h.h12_drop_5hz_db = db_at(f, tvc_c.h12, 5.0) - db_at(f, ffc_c.h12, 5.0);
  h.h12_drop_2hz_db = db_at(f, tvc_c.h12, 2.0) - db_at(f, ffc_c.h12, 2.0);
  h.h12_drop_0p1hz_db = db_at(f, tvc_c.h12, 0.1) - db_at(f, ffc_c.h12, 0.1);
  h.h12_gamma15_peak = cs.gamma.at("g15").features.h12_peak;
  for (const CurveSet* set : {&cs.alpha, &cs.gamma}) {
    double worst = 0.0;
    for (const Curve& c : set->curves) {
      if (!c.stable) continue;
      const double edge = 0.5 * bandwidth_hz(f, c.h11);
      for (std::size_t k = 0; k < f.size(); ++k)
        if (f[k] >= 0.4 && f[k] <= edge) worst = std::max(worst, std::abs(db(c.h11[k])));
    }
    (set == &cs.alpha ? h.h11_worst_alpha_db : h.h11_worst_gamma_db) = worst;
  }
  h.bandwidth_gamma0_hz = bandwidth_hz(f, cs.gamma.at("g0").h11);
  h.bandwidth_gamma15_hz = bandwidth_hz(f, cs.gamma.at("g15").h11);
  h.j2_bare_pct = tvc.bare.metrics.tables[0].acceleration.nrms_error_percent;
  h.j2_tvc_pct = tvc.with_specimen.metrics.tables[0].acceleration.nrms_error_percent;
  h.j2_ffc_pct = cs.run("ffc").metrics.tables[0].acceleration.nrms_error_percent;
  h.j2_fit_pct = cs.run("ffc_fit").metrics.tables[0].acceleration.nrms_error_percent;
  {
    const Curve& fit_c = cs.ffc.at("fit");
    for (const RealizationRow& row : cs.fit_built.ladder)
      if (row.label == kFitBuiltRow)
        h.h12_fit_at_fp_db = row.h12_at_fp_db;  // exactly at f_p
      else if (row.label == kFitBuiltGamma15Row)
        h.h12_fit_gamma15_peak_db = row.features.h12_peak.db;
    h.h11_fit_distortion_db = fit_c.features.h11_distortion_db();
    h.h11_fit_worst_db = 0.0;
    for (std::size_t k = 0; k < f.size(); ++k)
      if (f[k] >= 0.5 * cs.fp_hz && f[k] <= 2.0 * cs.fp_hz)
        h.h11_fit_worst_db = std::max(h.h11_fit_worst_db, std::abs(db(fit_c.h11[k])));
    h.fit_sample_rate_hz = base.simulation_options().sample_rate_hz;
  }
  h.free_table_stable = cs.ffc.at("free").stable;
  h.free_table_note = cs.ffc.at("free").note;
  return cs;
}

OnlineSection compute_online_section(const Config& base, const ModelParams& design) {
  OnlineSection os;
  const SimulationOptions o = base.simulation_options();
  const double fs = o.sample_rate_hz;
  const ModelParams truth = base.model();
  // The oil: 30 % softer at 20 s.
  os.beta_before_pa = truth.tables[0].bulk_modulus_pa;
  os.beta_after_pa = 0.7 * os.beta_before_pa;
  os.oil_how.change = {"table.bulk_modulus_pa=" + format_number(os.beta_after_pa, "%.9g")};
  FfcParams fp;
  fp.sensor_inverse = fp.lag_compensation = true;
  AdaptiveFfcParams ap;
  static_cast<FfcParams&>(ap) = fp;
  std::vector<OnlineCompensator> oil;
  oil.push_back({"TVC alone", nullptr});
  oil.push_back({"FFC fit-built, fixed", std::make_unique<ForceFeedbackCompensator>(design, fp, fs, o.delay_samples)});
  oil.push_back({"FFC fit-built, adaptive", std::make_unique<AdaptiveForceFeedback>(design, ap, fs, o.delay_samples)});
  os.oil = run_online_demo(base, os.oil_how, std::move(oil));
  // The specimen: 30 % less stiff at 20 s, its damping unchanged.
  const LumpedSpecimen& sp = *truth.lumped;
  os.k_before_n_per_m = sp.stiffness_n_per_m();
  os.k_after_n_per_m = 0.7 * os.k_before_n_per_m;
  os.damage_how.change = {
      "specimen.natural_frequency_hz=" + format_number(sp.natural_frequency_hz * std::sqrt(0.7), "%.9g"),
      "specimen.damping_ratio=" + format_number(sp.damping_ratio / std::sqrt(0.7), "%.9g")};
  RfcParams rp;
  rp.sensor_inverse = rp.lag_compensation = true;
  AdaptiveRfcParams arp;
  static_cast<RfcParams&>(arp) = rp;
  std::vector<OnlineCompensator> damage;
  damage.push_back({"TVC alone", nullptr});
  damage.push_back({"RFC, fixed", std::make_unique<ReactionForceCompensator>(design, rp, fs, o.delay_samples)});
  damage.push_back({"RFC, adaptive", std::make_unique<AdaptiveReactionForce>(design, arp, fs, o.delay_samples)});
  os.damage = run_online_demo(base, os.damage_how, std::move(damage));
  return os;
}

namespace {

TunedTvcRow tuned_tvc_row(const Config& c, double fp_hz) {
  TunedTvcRow r;
  r.gains = c.model().tvc;
  const std::vector<double> f = log_frequencies(0.1, 100.0, 2000);  // the compensation section's grid
  const Config ffc = with(c, {"compensator.name=ffc"});
  const Curve bare = state_space_curve("bare", "", c.without_specimen(), f);
  const Curve tvc = state_space_curve("tvc", "", c, f);
  const Curve realized = state_space_curve("ffc", "", ffc, f);
  const Curve g15 = state_space_curve("g15", "", with(ffc, {"compensator.force_error=0.15"}), f);
  for (std::size_t k = 0; k < f.size(); ++k)
    if (f[k] >= 0.4 && f[k] <= 50.0) r.bare_worst_db = std::max(r.bare_worst_db, std::abs(db(bare.h11[k])));
  r.h12_tvc_at_fp_db = db_at(f, tvc.h12, fp_hz);
  r.h12_ffc_at_fp_db = db_at(f, realized.h12, fp_hz);
  r.h12_gamma15_peak_db = g15.features.h12_peak.db;
  r.least_damping_ratio = tune::least_damping(build_closed_loop(c.model()).loop_poles).least_ratio;
  r.j2_tvc_pct = run_simulation(c).metrics.tables[0].acceleration.nrms_error_percent;
  r.j2_ffc_pct = run_simulation(ffc).metrics.tables[0].acceleration.nrms_error_percent;
  return r;
}

}  // namespace

TunedTvcSection compute_tuned_tvc_section(const Config& base) {
  TunedTvcSection ts;
  const double fp = base.model().lumped->natural_frequency_hz;
  std::optional<TuneProblem> problem;
  try {
    problem.emplace(base);
  } catch (const std::exception& e) {
    ts.failure = e.what();
    return ts;
  }
  const tune::TuneOptions& s = problem->section();
  for (std::size_t i = 0; i < s.objectives.size(); ++i)
    ts.objective += (i ? " + " : "") + check::format_value(s.weights[i]) + " " + s.objectives[i];
  ts.algorithm = s.algorithm;
  ts.parameters = problem->parameters();
  const auto t0 = std::chrono::steady_clock::now();
  const tune::OptimizerResult r = tune::minimize(
      problem->variables(),
      [&](std::span<const double> x) { return problem->evaluate(base, x, problem->runs_records()); },
      optimizer_options(s));
  ts.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ts.evaluations = r.evaluations;
  ts.stopped = r.stopped;
  ts.feasible = r.feasible();
  ts.x_initial = r.x_initial;
  ts.x = r.x;
  ts.designed = tuned_tvc_row(base, fp);
  ts.tuned = tuned_tvc_row(problem->apply(base, r.x), fp);
  return ts;
}

double LabRow::worst_j2_pct() const { return worst_acceleration_nrms_percent(metrics); }

LabSection compute_lab_section(const Config& base) {
  LabSection lab;
  const auto fail = [](const std::string& what, const IterateRun& r) {
    if (!r.failure.empty() || r.result.best_iteration < 0)
      throw std::runtime_error("paper: the drive iteration " + what +
                               " failed: " + (r.failure.empty() ? r.result.message : r.failure));
  };
  lab.tvc = run_drive_iteration(with(base, {"iterate.online=\"aic\""}));
  fail("under TVC", lab.tvc);
  lab.diagonal = run_drive_iteration(with(base, {"iterate.online=\"\"", "iterate.mode=\"diagonal\""}));
  fail("on the diagonal", lab.diagonal);
  lab.ffc = run_drive_iteration(with(base, {"iterate.online=\"\"", "compensator.name=ffc"}));
  fail("under TVC + FFC", lab.ffc);
  lab.low_level = run_drive_iteration(
      with(base, {"iterate.online=\"\"", "iterate.identification_level=0.1", "simulate.valve_flow_nonlinearity=true"}));
  fail("with the valve-flow nonlinearity", lab.low_level);
  lab.low_level_linear = run_drive_iteration(with(base, {"iterate.online=\"\"", "iterate.identification_level=0.1"}));
  fail("at a tenth of the level", lab.low_level_linear);
  auto best = [](const IterateRun& r) { return r.result.steps[static_cast<std::size_t>(r.result.best_iteration)]; };
  lab.rows.push_back({"TVC", lab.tvc.result.steps[0].metrics, 0});
  lab.rows.push_back({"TVC + FFC", lab.ffc.result.steps[0].metrics, 0});
  lab.rows.push_back(
      {"TVC + iteration, diagonal only", best(lab.diagonal).metrics, lab.diagonal.result.best_iteration});
  lab.rows.push_back({"TVC + iteration, full matrix", best(lab.tvc).metrics, lab.tvc.result.best_iteration});
  lab.rows.push_back({"TVC + FFC + iteration, full matrix", best(lab.ffc).metrics, lab.ffc.result.best_iteration});
  lab.rows.push_back({"TVC, valve-flow nonlinearity on", lab.low_level.result.steps[0].metrics, 0});
  lab.rows.push_back({"TVC + iteration, full, nonlinearity on, matrix at a tenth of the level",
                      best(lab.low_level).metrics, lab.low_level.result.best_iteration});
  if (lab.tvc.online)
    for (std::size_t p = 0; p < lab.tvc.online->passes.size(); ++p)
      if (p == 0 || p + 1 == lab.tvc.online->passes.size())
        lab.rows.push_back({"TVC + online inverse (aic), pass " + std::to_string(p + 1), lab.tvc.online->passes[p],
                            static_cast<int>(p + 1)});
  for (std::size_t i = 1; i < lab.rows.size(); ++i)
    if (lab.rows[i].worst_j2_pct() < lab.rows[lab.best].worst_j2_pct()) lab.best = i;
  return lab;
}

Config with_calibrated_tvc(const Config& base) {
  Config c = base;
  c.merge_text(builtin_calibrated_tvc_toml(), kCalibratedTvcSource);
  return c;
}

CalibratedSection compute_calibrated_section(const Config& base) {
  CalibratedSection cal;
  const Config c = with_calibrated_tvc(base);
  try {
    cal.section2 = compute_section2(c);
    cal.has_section2 = true;
  } catch (const std::exception& e) {
    cal.section2_failure = e.what();
  }
  try {
    cal.model = compute_model_summary(c);
    cal.section4 = compute_time_section(c);
    cal.section4.require_ran();
    cal.compensation = compute_compensation_section(c, cal.section4);
  } catch (const std::exception& e) {
    cal.failure = e.what();
  }
  return cal;
}

Paper compute_paper(const Config& config) {
  // Bad input fails before anything is computed.
  if (const ModelParams p = config.model(); p.n_tables() < 2)
    throw std::invalid_argument("paper reproduces a dual-table study: array.tables = " + std::to_string(p.n_tables()) +
                                " must be >= 2");
  if (config.model().specimen.empty())
    throw std::invalid_argument(
        "paper studies a specimen between the tables: specimen.model = \"none\" leaves "
        "nothing to compare with the bare tables");
  if (const auto comp = config.compensator_spec(); comp.name != "none")
    throw std::invalid_argument("paper sets its own compensators case by case: compensator.name = \"" + comp.name +
                                "\" must be \"none\" here (use simulate or freq for one of your choice)");
  if (config.plant_change())
    throw std::invalid_argument(
        "paper compares the time view with the frequency views of one plant: simulate.change_at_s must be < 0 here "
        "(its online section makes its own changes)");
  Paper paper;
  paper.model = compute_model_summary(config);
  paper.section2 = compute_section2(config);
  paper.section4 = compute_time_section(config);
  paper.section4.require_ran("paper: ");
  paper.has_compensation = paper.model.has_section4_specimen;
  if (paper.has_compensation) {
    paper.compensation = compute_compensation_section(config, paper.section4);
    paper.online = compute_online_section(config, paper.compensation.fitted);
    paper.lab = compute_lab_section(config);
    paper.tuned_tvc = compute_tuned_tvc_section(config);
    paper.calibrated = compute_calibrated_section(config);
  }
  return paper;
}

}  // namespace shakearray::paper
