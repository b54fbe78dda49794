#pragma once
// The seed paper's computations, as values: each section is computed into a struct here
// and written elsewhere (paper_report.hpp: CSV, Markdown, figures).
//
//   ModelSummary         the model, the TVC gains and the bare loop (report "The model")
//   Section2             Figures 3-8: the specimen's mass, frequency and damping against H11, H12
//   TimeSection          Section 4 under TVC, Figures 10, 13, 15: El Centro without and with the specimen
//   CompensationSection  Sections 3-5, Figures 11, 12, 14, 16-20: FFC, the sensor errors alpha
//                        and gamma, the headline numbers, and the three baselines
//
// Features of each curve (magnitudes in dB, frequencies in Hz; on a state space, grid
// extrema refined by golden-section search on the exact response):
//   H11 peak  = highest local maximum of |H11| in [f_p/2, 2 f_p]
//   H11 notch = deepest local minimum of |H11| in [f_p/2, 2 f_p]
//   H11 distortion = peak - notch (the size of the peak-notch distortion)
//   H12 peak  = largest |H12| in the paper's frequency range, 0.4-50 Hz
// where f_p is the specimen's natural frequency with the tables held still. H11 is the
// acceleration of table 1 per reference acceleration of table 1 (the paper's command
// signal u_x1), H12 the acceleration of table 2 per reference of table 1 (the paper's
// wording: "H12 is the transfer function from u_x1 to s^2 x_2").
//
// Results are picked by name: CurveSet::at("ffc"), CompensationSection::run("notch").

#include <complex>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "shakearray/compensators/ffc.hpp"
#include "shakearray/core/config.hpp"
#include "shakearray/core/frf_features.hpp"
#include "shakearray/core/state_space.hpp"
#include "shakearray/experiments/runs/iterate_run.hpp"
#include "shakearray/experiments/runs/plant_change_runs.hpp"
#include "shakearray/experiments/runs/config_run.hpp"
#include "shakearray/experiments/runs/tune_run.hpp"
#include "shakearray/identify/identify.hpp"

namespace shakearray::paper {

struct CurveFeatures {
  FrfExtremum h11_peak, h11_notch, h12_peak;
  [[nodiscard]] double h11_distortion_db() const noexcept { return h11_peak.db - h11_notch.db; }
};

struct ModelSummary {
  ModelParams model;
  double bare_h11_min_db = 0.0, bare_h11_max_db = 0.0;  // |H11| of the bare table, 0.4-50 Hz
  bool bare_stable = false;
  double bare_least_damping_ratio = 0.0;
  double section4_least_damping_ratio = 0.0;  // the loop with the specimen (tune::least_damping), if lumped
  bool has_section4_specimen = false;         // a lumped specimen: its H11, H12 under TVC below
  CurveFeatures section4_tvc;
};

struct SweepCurve {
  double value = 0.0;  // of the swept quantity, in its unit
  std::vector<std::complex<double>> h11, h12;
  CurveFeatures features;
};

struct Sweep {
  std::string id;        // "mass", "frequency", "damping"
  std::string key;       // config key varied, e.g. "specimen.mass_kg"
  std::string quantity;  // "specimen mass"
  std::string symbol;    // "M_p"
  std::string unit;      // "kg" ("" if dimensionless)
  std::string fixed;     // what is held, as the paper states it
  int figure_h11 = 0, figure_h12 = 0;
  std::vector<SweepCurve> curves;
};

struct Section2 {
  std::vector<double> f_hz;
  std::vector<std::complex<double>> bare_h11;  // no specimen, for reference
  std::vector<Sweep> sweeps;                   // mass, frequency, damping
  [[nodiscard]] const Sweep& sweep(const std::string& id) const;
};

struct TimeSection {
  SimulationRun bare, with_specimen;
  /// Throws std::runtime_error (`prefix` + "the El Centro run ...") if either run stopped.
  void require_ran(const std::string& prefix = "") const;
};

/// One labelled curve pair of the compensation sections.
struct Curve {
  std::string id, label;
  std::vector<std::complex<double>> h11, h12;
  CurveFeatures features;
  bool stable = true;
  bool has_h12 = true;  // false for the bare table (no coupling)
  std::string note;     // why unstable, or how it was measured
};

/// Curves picked by id, kept in the order they were added (the order of a figure's legend).
struct CurveSet {
  std::vector<Curve> curves;
  [[nodiscard]] const Curve& at(const std::string& id) const;  // std::out_of_range naming the id
  /// The curves with these ids, in this order.
  [[nodiscard]] std::vector<Curve> pick(const std::vector<std::string>& ids) const;
};

/// The paper's headline claims and our numbers for them.
struct Headline {
  double fp_hz = 0.0;
  double h12_tvc_at_fp_db = 0.0;
  FrfExtremum h12_tvc_peak;
  double h12_ffc_at_fp_db = 0.0, h12_ideal_at_fp_db = 0.0;  // FFC realized, ideal inverse
  FrfExtremum h12_ffc_peak;
  double h12_drop_5hz_db = 0.0, h12_drop_2hz_db = 0.0, h12_drop_0p1hz_db = 0.0;  // TVC minus FFC
  FrfExtremum h12_gamma15_peak;
  double h11_worst_alpha_db = 0.0, h11_worst_gamma_db = 0.0;  // 0.4 Hz to half the -3 dB edge, up to 15 %
  double bandwidth_gamma0_hz = 0.0, bandwidth_gamma15_hz = 0.0;
  [[nodiscard]] double bandwidth_lost_per_5pct_hz() const noexcept {
    return (bandwidth_gamma0_hz - bandwidth_gamma15_hz) / 3.0;
  }
  double h12_fit_at_fp_db = 0.0;                               // FFC fit-built, digital loop at the configured rate
  double h12_fit_gamma15_peak_db = 0.0;                        // the same at gamma = 15 %
  double h11_fit_distortion_db = 0.0, h11_fit_worst_db = 0.0;  // its H11 peak - notch; max |H11| in [f_p/2, 2 f_p]
  double fit_sample_rate_hz = 0.0;
  double j2_bare_pct = 0.0, j2_tvc_pct = 0.0, j2_ffc_pct = 0.0, j2_fit_pct = 0.0;  // El Centro, table 1
  bool free_table_stable = false;
  std::string free_table_note;
};

/// One realization of FFC's inverse in the digital loop: what it leaves of H12 at f_p.
struct RealizationRow {
  std::string label;
  bool stable = true;
  double h12_at_fp_db = 0.0;
  CurveFeatures features;     // of the digital loop's H11 and H12
  double gain_1khz_db = 0.0;  // |realized inverse| at 1 kHz over the plain realization's: its noise gain
  std::string note;
};

/// FFC built from an identified model: a synthetic lab record of the bare table (the
/// configured table, identify/synthetic.hpp), the hydraulic fit with the sensors, and the
/// sensor-aware realization (compensators/ffc.hpp) on the fitted model.
struct FitBuiltSection {
  std::string record;  // how the record was made
  TableParams truth;   // the table the record simulates
  identify::FitResult fit;
  std::string fit_toml;                // what `shakearray identify` writes for it
  FfcParams params;                    // the fit-built FFC's parameters (model = the fit)
  std::vector<RealizationRow> ladder;  // from the plain realization to the fit-built one, and its limits
};

struct CompensationSection {
  std::vector<double> f_hz;
  double fp_hz = 0.0;
  double ffc_cutoff_hz = 0.0;
  CurveSet ffc;         // bare, tvc, ffc, ideal, free, freeideal, fit  (Figures 11-12)
  CurveSet alpha;       // a0, a5, a10, a15                             (Figures 17-18)
  CurveSet gamma;       // g0, g5, g10, g15                             (Figures 19-20)
  CurveSet baselines;   // tvc, ffc, rfc, dob, notch
  CurveSet robustness;  // g15, rfc_k15, rfc_m15, dob_m15
  FitBuiltSection fit_built;
  ModelParams fitted;  // the configuration overlaid by the fit's fit.toml
  /// El Centro with the specimen, by name: ffc, ffc_fit, rfc, dob, notch (TVC's are in TimeSection).
  std::map<std::string, SimulationRun> runs;
  Headline headline;
  [[nodiscard]] const SimulationRun& run(const std::string& name) const;
};

/// H11 and H12 of table 1's reference, and their features, for one configuration, with an
/// LTI compensator's realization if given. Throws UnstableLoopError.
[[nodiscard]] SweepCurve compute_curve(const Config& config, const std::vector<double>& f, double value,
                                       const StateSpace* compensator = nullptr);

/// The same features from given H11 and H12 curves (no refinement: for responses that are
/// not a state space, such as an ideal inverse or an H1 estimate).
[[nodiscard]] CurveFeatures grid_features(const std::vector<double>& f, const std::vector<std::complex<double>>& h11,
                                          const std::vector<std::complex<double>>& h12, double fp_hz);

/// Upper -3 dB edge of H11: the first frequency above 20 Hz (clear of the specimen's
/// peak-notch) where |H11| < -3 dB; the last frequency if none.
[[nodiscard]] double bandwidth_hz(const std::vector<double>& f, const std::vector<std::complex<double>>& h11);

[[nodiscard]] ModelSummary compute_model_summary(const Config& config);

/// Computes the three sweeps on top of `base` (normally the user's resolved config).
/// Throws UnstableLoopError if a swept configuration is unstable.
[[nodiscard]] Section2 compute_section2(const Config& base);

/// Runs both cases on top of `base` (the specimen of `base` for the second).
[[nodiscard]] TimeSection compute_time_section(const Config& base);

/// Sections 3-5 on top of `base` (a lumped specimen); `tvc` supplies the TVC runs.
[[nodiscard]] CompensationSection compute_compensation_section(const Config& base, const TimeSection& tvc);

/// The two online demonstrations (experiments/runs/plant_change_runs.hpp), both on the fit-built model of
/// the tables: the oil's bulk modulus falls 30 % (FFC fit-built, fixed and adaptive), the
/// specimen's stiffness falls 30 % with its damping unchanged (RFC, fixed and adaptive).
struct OnlineSection {
  OnlineDemoOptions oil_how, damage_how;
  OnlineDemo oil, damage;
  double beta_before_pa = 0.0, beta_after_pa = 0.0, k_before_n_per_m = 0.0, k_after_n_per_m = 0.0;
};

/// Runs both demonstrations on top of `base`, the compensators designed on `design`.
[[nodiscard]] OnlineSection compute_online_section(const Config& base, const ModelParams& design);

/// "What a lab would do next": the paper's specimen and El Centro run under TVC, TVC + FFC
/// (the paper's, as configured by default), TVC + drive iteration (the full matrix and the
/// diagonal only) and TVC + FFC + iteration (experiments/runs/iterate_run.hpp, the matrix
/// measured from a noise run with sensor noise), and the online inverse (aic) beside them;
/// and the full iteration with the valve-flow nonlinearity on, its matrix measured at a
/// tenth of the test's level.
struct LabRow {
  std::string label;
  RunMetrics metrics;
  int run = 0;  // the iteration's run (0: none), or the online inverse's pass
  [[nodiscard]] double worst_j2_pct() const;
};
struct LabSection {
  IterateRun tvc, diagonal,
      ffc;                      // TVC + iteration (full; the online inverse beside it), diagonal, TVC + FFC + iteration
  IterateRun low_level;         // full, the matrix measured at a tenth of the level, valve-flow nonlinearity on
  IterateRun low_level_linear;  // the same with the linear valve: what the level alone does
  std::vector<LabRow> rows;
  std::size_t best = 0;  // the row with the least worst J2
};
[[nodiscard]] LabSection compute_lab_section(const Config& base);

/// What a tuned TVC would change in the headline table: `shakearray tune`'s search with
/// the configuration's [tune] section (by default the flat objective over design_tvc's
/// three targets), without its validation runs, then the headline's numbers (same grid and
/// definitions as Headline) and El Centro J2 at the designed and at the tuned TVC. The
/// designed TVC stays the report's default.
struct TunedTvcRow {
  TvcGains gains;
  double bare_worst_db = 0.0;  // max |20 log10 |H11|| of the bare table, 0.4-50 Hz
  double h12_tvc_at_fp_db = 0.0, h12_ffc_at_fp_db = 0.0, h12_gamma15_peak_db = 0.0;
  double least_damping_ratio = 0.0;
  double j2_tvc_pct = 0.0, j2_ffc_pct = 0.0;  // El Centro, table 1
};
struct TunedTvcSection {
  std::string failure;  // the [tune] section could not be tuned: why (the rows are then empty)
  std::string algorithm, stopped, objective;
  int evaluations = 0;
  double seconds = 0.0;
  bool feasible = false;
  std::vector<TuneParameter> parameters;
  std::vector<double> x_initial, x;
  TunedTvcRow designed, tuned;
};
[[nodiscard]] TunedTvcSection compute_tuned_tvc_section(const Config& base);

/// The text of configs/paper_calibrated.toml: the calibrated TVC's [tvc] gains.
[[nodiscard]] std::string_view builtin_calibrated_tvc_toml() noexcept;

/// The paper at its own interaction level: the model summary, Section 2, Section 4 and
/// Sections 3-5 again, on the configuration with the calibrated TVC's gains
/// (configs/paper_calibrated.toml) in place of its own. A part that cannot be computed on
/// it (a swept specimen the calibrated loop does not hold stable, a run that stops) leaves
/// its failure, and the rest of the report stands.
inline constexpr const char* kCalibratedTvcSource = "configs/paper_calibrated.toml";
struct CalibratedSection {
  std::string source = kCalibratedTvcSource;
  std::string failure;  // the model summary, Section 4 or Sections 3-5 could not be computed
  ModelSummary model;
  bool has_section2 = false;
  std::string section2_failure;
  Section2 section2;
  TimeSection section4;
  CompensationSection compensation;
};
/// The configuration with the calibrated gains.
[[nodiscard]] Config with_calibrated_tvc(const Config& base);
[[nodiscard]] CalibratedSection compute_calibrated_section(const Config& base);

/// Everything `shakearray paper` reports.
struct Paper {
  ModelSummary model;
  Section2 section2;
  TimeSection section4;
  bool has_compensation = false;  // needs a lumped specimen
  CompensationSection compensation;
  OnlineSection online;          // with the compensation sections
  LabSection lab;                // with the compensation sections
  TunedTvcSection tuned_tvc;     // with the compensation sections
  CalibratedSection calibrated;  // with the compensation sections
};

/// Refuses (std::invalid_argument) fewer than two tables, a preset compensator or a plant
/// change (simulate.change_at_s >= 0), then
/// computes every section. Throws std::runtime_error if an El Centro run under TVC stops.
[[nodiscard]] Paper compute_paper(const Config& config);

}  // namespace shakearray::paper
