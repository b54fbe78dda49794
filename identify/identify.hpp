#pragma once
// The three kinds of fit, from a checked lab record (lab_data.hpp) to a FitResult.
//
// hydraulic       one table's own model (params.hpp, paper eqs. 1-3 with the servo-valve
//                 and the sensors), from the drive to any of: acceleration, delta_p, force,
//                 displacement. The table is bare, or carries a rigid load (the fitted mass
//                 is then the table's and the load's). Every measured channel goes through
//                 the sensor G_sen (as the plant's measured outputs do, plant.hpp).
//                 Parameters, by name (`fit` chooses; the rest stay at the config's values):
//                   mass_kg                  M_T
//                   oil_stiffness_pa_per_m3  beta / V (the oil column's stiffness is 4 beta A_p^2 / V)
//                   kce_m5_per_n_s           K_ce = K_c + C_c
//                   flow_gain_m3_per_s       k_q
//                   valve_hz, valve_zeta     G_sv
//                   sensor_hz, sensor_zeta   G_sen
//                   delay_s                  a pure delay between the drive record and the valve
//                 A_p is fixed (geometry): with it, acceleration and delta_p together determine
//                 all of them; acceleration alone cannot separate M_T from beta/V (and the fit
//                 says so). The valve's and the sensors' poles multiply in every channel: the
//                 data cannot say which pair is which, and the fit keeps the order of the
//                 starting values.
//                 time domain: output error on the discretization (zoh: the record is on the
//                 controller's clock; foh: it is not); the record starts at rest.
//                 frequency domain: the H1 FRFs from the drive, each bin weighted by its
//                 coherence (residual (model/H1 - 1) over sqrt((1 - g2) / (2 n g2))); the
//                 model's FRF is the continuous one times the hold's (linear_model.hpp), the
//                 discretization's FRF but for aliasing.
// specimen_modal  from a base (table) acceleration to N specimen accelerations:
//                   a_j / a_b = 1 - sum_m r_jm s^2 / (s^2 + 2 z_m w_m s + w_m^2),
//                 the absolute acceleration of a classically damped specimen on a rigid base
//                 (r_jm = phi_jm Gamma_m, the residue or modal participation). Starts are
//                 peak-picked from the FRF magnitude (the highest local maxima of the summed
//                 |H1 - 1|), then shifted by +-5 % as further starts; a time-domain fit
//                 starts from the frequency-domain one. The H1 estimate's Hann window
//                 widens a peak narrower than a few bins: lightly damped modes need long
//                 segments (identify.segment_s) or the time domain.
// transfer        K prod(poles) e^{-s tau} from any channel to any channel: `poles` poles,
//                 complex pairs (w^2 / (s^2 + 2 z w s + w^2)) and one real pole if odd
//                 (w / (s + w)); frequency domain only. Starts: pole frequencies spread over
//                 the band around the -3 dB point of |H1|, delays from the H1 phase slope.

#include <complex>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "shakearray/core/table_params.hpp"
#include "shakearray/identify/fit.hpp"
#include "shakearray/identify/lab_data.hpp"
#include "shakearray/identify/linear_model.hpp"

namespace shakearray::identify {

enum class Domain { kTime, kFrequency };
[[nodiscard]] Domain parse_domain(const std::string& text);  // throws LabDataError
[[nodiscard]] Hold parse_hold(const std::string& text);

struct FitCommon {
  std::string input;                 // channel name
  std::vector<std::string> outputs;  // channel names
  Domain domain = Domain::kTime;
  Hold hold = Hold::kZoh;
  double band_lo_hz = 0.5, band_hi_hz = 300.0;
  double segment_s = 2.0;  // H1 segment length
  SolveOptions solver;
  /// Closed loop: the loop's reference channel. When given, the input is replaced by its
  /// part that the reference explains (project_on_reference), free of the sensor noise the
  /// loop fed back into it, before every fit and comparison: the two-stage (projection)
  /// method of Van den Hof & Schrama (1993) and Forssell & Ljung (2000).
  std::string reference;
  double projection_s = 0.2;  // the projection's FIR reaches this far each side [s]
};

/// The least-squares non-causal FIR h[-M..M] from r to u, M = taps_each_side, and u's part
/// it explains, (h * r)[k]: what of u the reference accounts for, whatever the loop's
/// controller (no model of it needed). r and u of equal length, longer than 4 M + 1.
[[nodiscard]] std::vector<double> project_on_reference(const std::vector<double>& u, const std::vector<double>& r,
                                                       int taps_each_side);

struct HydraulicSpec {
  FitCommon common;
  TableParams start;  // starting values; A_p, V, C_c and stroke fixed
  std::vector<std::string> fit{"mass_kg",  "oil_stiffness_pa_per_m3", "kce_m5_per_n_s", "flow_gain_m3_per_s",
                               "valve_hz", "valve_zeta"};
  double delay_start_s = 0.0;
};

struct ModalSpec {
  FitCommon common;
  int modes = 1;
};

struct TransferSpec {
  FitCommon common;
  int poles = 2;
  double max_delay_s = 0.05;
};

struct Mode {
  double frequency_hz = 0.0, damping_ratio = 0.0, frequency_hz_std = 0.0, damping_ratio_std = 0.0;
  std::vector<double> residues;  // per output
  bool identifiable = true;
};

struct TransferSummary {
  double gain = 0.0, gain_std = 0.0;
  struct Pole {
    double frequency_hz = 0.0, damping_ratio = 1.0;
  };
  std::vector<Pole> poles;
  double bandwidth_hz = 0.0;  // -3 dB of |G| from its DC value; 0 if it does not fall that far in 1e4 x the band
  double delay_s = 0.0, delay_s_std = 0.0;
};

/// Measured against model for one output, for the report and its figures.
struct OutputComparison {
  std::string channel, unit;
  double fit_percent = 0.0;      // time domain (MATLAB compare)
  double frf_fit_percent = 0.0;  // the complex FRF over the band, the same formula
  Whiteness whiteness;
  std::vector<double> measured, model;  // time domain, SI
  std::vector<double> f_hz, coherence;  // FRF bins in the band
  std::vector<std::complex<double>> h_measured, h_model;
};

/// One order an `order = "auto"` fit tried (choose_order).
struct OrderTried {
  int order = 0;
  std::size_t parameters = 0, residuals = 0;
  double rss = 0.0;        // the solve's sum of squared (weighted) residuals
  double criterion = 0.0;  // BIC n ln(rss / n) + k ln n, or AIC n ln(rss / n) + 2 k
  double fit_percent = 0.0;  // of the first output, time domain
  bool converged = false;
  std::string note;  // why it was not a candidate, or empty
};

struct FitResult {
  std::string kind, domain, hold;
  std::string input;
  std::string input_unit;  // the input channel's SI unit ("m", "m/s^2", ...)
  double fs_hz = 0.0;
  std::size_t samples = 0;
  double band_lo_hz = 0.0, band_hi_hz = 0.0;
  SolveOutcome solve;
  std::string started_from;              // where the reported solve started, for the report
  std::vector<FitParameter> parameters;  // the fitted ones (the rest stay at their configured values)
  std::vector<Mode> modes;               // specimen_modal, by frequency
  std::optional<TransferSummary> transfer;
  std::optional<TableParams> table;  // hydraulic: the config's table with the fitted values in
  std::vector<OutputComparison> outputs;
  std::vector<std::string> warnings;  // a fit that did not converge, a parameter not identifiable, ...
  /// specimen_modal: the configured specimen's total mass [kg] (the modal specimen of
  /// fit.toml takes its effective masses as fractions of it); 0 if none is configured.
  double specimen_total_mass_kg = 0.0;
  /// order = "auto": every order tried, and the criterion ("bic", "aic"); empty otherwise.
  std::vector<OrderTried> orders_tried;
  std::string order_criterion;
};

/// The order the data support: fit(k) for k = 1..max_order, each scored by the information
/// criterion (`criterion` "bic" or "aic") of its solve, n ln(RSS / n) + k ln n (BIC) or
/// + 2k (AIC), n the residuals and k the fitted parameters. The fit of least criterion
/// among those that converged with every parameter identifiable is returned, with the
/// table of every order tried; a fit that throws, does not converge or has a parameter the
/// data cannot pin down (fit.hpp's identifiable) is listed, with why, and not chosen. Throws LabDataError if
/// none converged.
[[nodiscard]] FitResult choose_order(const std::function<FitResult(int)>& fit, int max_order, const std::string& criterion);

[[nodiscard]] FitResult fit_hydraulic(const LabRecord& record, const HydraulicSpec& spec);
[[nodiscard]] FitResult fit_modal(const LabRecord& record, const ModalSpec& spec);
[[nodiscard]] FitResult fit_transfer(const LabRecord& record, const TransferSpec& spec);

/// The hydraulic model's measured outputs as a state space (for the time view and tests).
/// `roles` in output order; `values` in the order of kHydraulicParameters.
/// The value of the hydraulic fit's parameter `name` (one of kHydraulicParameters) for the
/// table `t` (and the delay `delay_s`): oil_stiffness_pa_per_m3 is beta / V, kce_m5_per_n_s
/// K_c + C_c. NaN for a name the fit does not have.
[[nodiscard]] double hydraulic_parameter_value(const TableParams& t, const std::string& name, double delay_s = 0.0);
inline constexpr const char* kHydraulicParameters[] = {"mass_kg",    "oil_stiffness_pa_per_m3", "kce_m5_per_n_s",
                                                       "flow_gain_m3_per_s", "valve_hz", "valve_zeta",
                                                       "sensor_hz",  "sensor_zeta",  "delay_s"};

}  // namespace shakearray::identify
