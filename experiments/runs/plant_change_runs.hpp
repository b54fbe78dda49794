#pragma once
// The online demonstrations: the plant changes partway through an El Centro run
// (Simulator::change_plant_at), and a fixed and an adaptive compensator are compared by H12
// measured over time windows, as a lab would measure it during a test:
//
//   references  table 1: El Centro (the configured record) plus seeded band-limited noise,
//               the identification signal; the other tables: El Centro alone
//   H12(t)      per window, the two-input H1 estimate (core/signal.hpp) from table 1's
//               noise to table 2's acceleration, with El Centro's reference as the second
//               input (so its share of table 2's motion is removed, not left as noise), and
//               its peak over [f_p / 2, 2 f_p]
//
// H1 windows of a few seconds cannot resolve the specimen's peak (0.54 Hz wide at 9 Hz): the
// peak values read low, by the same amount for every case, so compare cases, not the values
// with digital_frf's.

#include <string>
#include <vector>

#include "shakearray/core/config.hpp"
#include "shakearray/core/simulator.hpp"
#include "shakearray/experiments/runs/config_run.hpp"

namespace shakearray {

struct OnlineDemoOptions {
  double change_at_s = 20.0;
  std::vector<std::string> change;  // model assignments after the change, e.g. "table.bulk_modulus_pa=4.9e8"
  double window_s = 6.0, segment_s = 3.0;
  double noise_rms_m_s2 = 0.3, noise_lo_hz = 1.0, noise_hi_hz = 30.0;
  std::uint64_t seed = 20261214;
};

struct OnlineCase {
  std::string label;
  RunReport report;
  std::vector<double> window_mid_s, h12_peak_db;  // per window
  std::vector<EstimateTrack> estimates;            // the compensator's, if it has any
  RunMetrics metrics;                              // tracking of the El Centro part too
};

struct OnlineDemo {
  double change_at_s = 0.0;
  std::vector<std::string> change;
  double fp_hz = 0.0;
  std::vector<OnlineCase> cases;
  [[nodiscard]] const OnlineCase& at(const std::string& label) const;  // std::out_of_range
  /// Mean of the windowed H12 peaks of a case over windows that end before `t1` and start
  /// at or after `t0` [dB].
  [[nodiscard]] static double mean_db(const OnlineCase& c, double t0, double t1, double window_s);
};

/// One case: a label and the compensator it runs (nullptr: TVC alone).
struct OnlineCompensator {
  std::string label;
  std::unique_ptr<Compensator> compensator;
};

/// Runs every case on `base` (its record, model and options) with the change of `how`.
/// Throws std::invalid_argument for bad options (a change the config refuses, windows that
/// do not fit the run).
[[nodiscard]] OnlineDemo run_online_demo(const Config& base, const OnlineDemoOptions& how,
                                         std::vector<OnlineCompensator> cases);

}  // namespace shakearray
